"""The scene node's frames (issue 10, "Pictures"): a frame of step n is drawn from the response and
every vehicle's state of step n only, whatever order DDS delivers them in; a frame whose states do
not come within its bounds (frame_wait_steps, max_pending, end_wait) is dropped and counted, never
drawn with other steps' states. And the scene node as a managed node: its lifecycle transitions.

The frame logic is driven here by calling the node's callbacks in chosen orders (no timing); the
transitions through its lifecycle services, the node in a process of its own.
"""
import contextlib
import os
import signal
import subprocess
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from bridge_sim.case import Case
from bridge_sim.ros import launcher, messages
from bridge_sim.ros.launcher import DomainLease
from ros_helpers import context_fixture, params
from test_ros_ops import _call, _client_node

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "test" / "fixtures" / "warren_5ms.yaml"
SPEED = "60 mph"
LEASE = DomainLease()                              # a DDS domain no concurrent run uses (flock)
ctx = context_fixture(LEASE.domain_id)


@pytest.fixture(scope="module")
def case():
    return Case(str(SCENARIO), SPEED, "bounce_roll")


def _model(case):
    s = case.setup
    m = messages.bridge_model_msg(s.model, s.fleet, s.dt, case.n_steps, "bridge", s.layout)
    return m


def _response(model, n, nj, nm):
    """A BridgeResponse of step n whose values encode n (the frame's lines then say which step drew them)."""
    from bridge_sim_msgs.msg import BridgeResponse
    r = BridgeResponse(step=n, model_hash=model.model_hash, joint_deflection=[1e-5 * n] * nj,
                       joint_displacement_x=[0.0] * nj, member_force=[float(n)] * nm, member_stress=[float(n)] * nm)
    r.header.stamp.sec, r.header.stamp.nanosec = divmod(int(round(n * model.dt * 1e9)), 1_000_000_000)
    return r


def _state(model, v, n):
    """VehicleState of vehicle v at step n: its wheels at 3 v + n / 100 m (so the box says the step)."""
    from bridge_sim_msgs.msg import VehicleState
    k = int(model.wheel_counts[v])
    x = 3.0 * v + n / 100.0 + np.arange(k)
    return VehicleState(step=n, vehicle_id=model.vehicle_ids[v], displacement=[1e-4 * n, 0.0, 0.0],
                        wheel_position=x.tolist())


def _scene(ctx, **kw):
    """A scene node of this process whose frames are kept (step, {vehicle: state step}, markers), not sent."""
    from bridge_sim.ros.scene_node import SceneNode

    class Capture(SceneNode):
        def __init__(self, **kwargs):
            self.drawn = []
            super().__init__(**kwargs)

        def publish(self, response, states):
            markers, poses = self.frame(response, states)
            self.drawn.append((int(response.step), {v: int(s.step) for v, s in states.items()}, markers))
            self.frames += 1

    return Capture(node_name=f"scene_{time.monotonic_ns() % 10**9}", context=ctx, parameter_overrides=params(**kw))


@pytest.fixture
def make_scene(ctx):
    """_scene(ctx, **parameters); every node made is destroyed at the end of the test."""
    made = []

    def make(**kw):
        made.append(_scene(ctx, **kw))
        return made[-1]
    yield make
    for node in made:
        node.destroy_node()


class Feed:
    """Feeds a scene node the run of `case` as DDS delivers it (raw CDR): responses and states of
    steps 0..N in step order, but for the (vehicle, step) states in `late` (delayed: a vehicle's
    states come in order, so a state under repair holds back the later ones of that vehicle; given
    by :meth:`give`) and in `never` (lost, or the vehicle is gone)."""

    def __init__(self, node, model, late=(), never=()):
        self.node, self.model = node, model
        self.late, self.never = set(late), set(never)
        self.nj, self.nm = len(model.joint_ids), len(model.member_ids)
        self.held = 0                              # most states the node held at once
        node._on_model(model)

    def steps(self, lo, hi):
        for n in range(lo, hi + 1):
            for v in range(len(self.model.vehicle_ids)):
                if (v, n) not in self.late and (v, n) not in self.never:
                    self.node._on_state(serialize_message(_state(self.model, v, n)))
            self.node._on_response(serialize_message(_response(self.model, n, self.nj, self.nm)))
            self.held = max(self.held, sum(len(h) for h in self.node.states.values()))

    def give(self, v):
        """The late states of vehicle v, in step order."""
        for n in sorted(n for w, n in self.late if w == v):
            self.node._on_state(serialize_message(_state(self.model, v, n)))
        self.late = {(w, n) for w, n in self.late if w != v}


def _frame_steps(model, rate=10.0):
    """Step 0, the first step of each 1/rate s, the final step (computed here from dt)."""
    N = int(model.n_steps)
    per = round(1.0 / rate / model.dt)
    return sorted(set(range(0, N, per)) | {N})


def _assert_own_states(node, model):
    """Every frame drawn: its lines and its boxes from its own step's response and states."""
    pos = {j: i for i, j in enumerate(model.joint_ids)}
    a = [pos[j] for j in model.member_start]
    for n, used, markers in node.drawn:
        assert used == {v: n for v in range(len(model.vehicle_ids))}, (n, used)
        lines = markers.markers[0]
        z = np.array([p.z for p in lines.points[::2]])
        np.testing.assert_allclose(z, np.asarray(model.joint_y)[a] - 100.0 * 1e-5 * n, rtol=0, atol=1e-12)
        boxes = {m.id: m for m in markers.markers if m.ns == "vehicles"}
        assert sorted(boxes) == list(range(len(model.vehicle_ids)))
        for v, box in boxes.items():
            k = int(model.wheel_counts[v])
            assert box.pose.position.x == pytest.approx(3.0 * v + n / 100.0 + (k - 1) / 2, abs=1e-12)
            assert _ns(box.header.stamp) == round(n * model.dt * 1e9)


def _ns(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


def test_a_late_state_holds_its_frame_and_the_later_ones(make_scene, case):
    node = make_scene()
    model = _model(case)
    frames = _frame_steps(model)
    assert frames[:4] == [0, 20, 40, 60] and frames[-2:] == [440, 455]
    # car_2's state of step 40 is under repair: its states 40..300 come after the responses of 300
    feed = Feed(node, model, late={(1, n) for n in range(40, 301)})
    feed.steps(0, 300)
    # frame 40 waits for car_2's state of step 40; the frames after it wait behind it, in order
    assert [d[0] for d in node.drawn] == [0, 20]
    assert list(node.waiting) == [k for k in frames if 40 <= k <= 300]
    feed.give(1)                               # 260 steps late
    assert [d[0] for d in node.drawn] == [k for k in frames if k <= 300]
    feed.steps(301, int(model.n_steps))
    assert [d[0] for d in node.drawn] == frames
    assert node.dropped == 0 and node.done
    _assert_own_states(node, model)
    # only the states of frame steps are held: those of the 14 waiting frames, car_1's alone
    assert feed.held == 14


def test_a_lost_state_drops_its_frame_when_a_later_state_comes(make_scene, case):
    node = make_scene()
    model = _model(case)
    feed = Feed(node, model, never={(1, 60)})       # the input's history overflowed: never delivered
    feed.steps(0, 60)
    assert [d[0] for d in node.drawn] == [0, 20, 40] and list(node.waiting) == [60]
    feed.steps(61, 61)                         # car_2's state of step 61: that of 60 will not come
    assert node.dropped == 1 and not node.waiting
    assert node.last_drop.startswith("frame of step 60 dropped") and "lost" in node.last_drop
    assert "car_2" in node.last_drop and "car_1" not in node.last_drop
    feed.steps(62, int(model.n_steps))
    assert [d[0] for d in node.drawn] == [k for k in _frame_steps(model) if k != 60]
    _assert_own_states(node, model)


def test_a_silent_vehicle_drops_the_frames_after_frame_wait_steps_and_end_wait(make_scene, case):
    node = make_scene(frame_wait_steps=100, end_wait=0.3)
    model = _model(case)
    N = int(model.n_steps)
    frames = _frame_steps(model)
    feed = Feed(node, model, never={(1, n) for n in range(60, N + 1)})     # car_2 gone at step 60
    feed.steps(0, 160)
    assert [d[0] for d in node.drawn] == [0, 20, 40] and node.dropped == 0
    feed.steps(161, 161)                       # the responses are now 101 steps past frame 60
    assert node.dropped == 1 and "frame_wait_steps" in node.last_drop and "step 60" in node.last_drop
    assert list(node.waiting)[0] == 80
    feed.steps(162, N)
    # every frame more than 100 steps before the final one is dropped; the rest wait for end_wait
    assert node.dropped == len([k for k in frames if 60 <= k < N - 100])
    assert list(node.waiting) == [k for k in frames if k >= N - 100] and not node.done
    node.tick()
    assert not node.done                       # not yet end_wait after the final response
    time.sleep(0.4)
    node.tick()
    assert node.done and node.frames == 3 and node.dropped == len(frames) - 3
    assert "end_wait" in node.last_drop and "car_2" in node.last_drop and "car_1" not in node.last_drop
    _assert_own_states(node, model)


def test_max_pending_bounds_the_frames_that_wait(make_scene, case):
    node = make_scene(max_pending=3)
    model = _model(case)
    feed = Feed(node, model, late={(0, n) for n in range(60, 200)})
    feed.steps(0, 119)
    assert [d[0] for d in node.drawn] == [0, 20, 40] and list(node.waiting) == [60, 80, 100]
    feed.steps(120, 120)                       # a fourth frame would wait: the oldest is dropped
    assert node.dropped == 1 and "max_pending" in node.last_drop and "car_1" in node.last_drop
    assert list(node.waiting) == [80, 100, 120]
    feed.steps(121, 199)
    assert node.dropped == 4 and list(node.waiting) == [140, 160, 180]
    feed.give(0)                               # car_1's states of 60..199 at last
    feed.steps(200, int(model.n_steps))
    assert [d[0] for d in node.drawn] == [k for k in _frame_steps(model) if not 60 <= k <= 120]
    _assert_own_states(node, model)
    assert feed.held <= 2 * 3 and node.dropped == 4


def test_a_lost_response_is_a_dropped_frame(make_scene, case):
    node = make_scene()
    model = _model(case)
    feed = Feed(node, model)
    feed.steps(0, 55)
    node._on_response(serialize_message(_response(model, 61, feed.nj, feed.nm)))     # 56..60 never came
    assert node.dropped == 1 and "step 60" in node.last_drop and "response never came" in node.last_drop
    feed.steps(62, int(model.n_steps))
    assert 60 not in [d[0] for d in node.drawn] and node.drawn[-1][0] == int(model.n_steps)
    _assert_own_states(node, model)


# ---------------------------------------------------------------- lifecycle
@contextlib.contextmanager
def _scene_process(tmp_path, *extra):
    """A scene_node process with autostart:=false on a domain of its own, and a client node there;
    yields (process, client node, lifecycle calls); the process is stopped (SIGINT, then SIGKILL)
    and everything closed at the end."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    lease = DomainLease()
    argv = [launcher.executable("scene_node"), "--ros-args", "-p", "autostart:=false", *extra]
    proc = subprocess.Popen(argv, env=launcher.ros_env(lease.domain_id), cwd=str(tmp_path), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True, text=True)
    cctx, node = _client_node(lease.domain_id)
    calls = SimpleNamespace(
        state=lambda: _call(node, GetState, "/scene/get_state", GetState.Request()).current_state.id,
        change=lambda tid: _call(node, ChangeState, "/scene/change_state",
                                 ChangeState.Request(transition=Transition(id=tid))).success)
    try:
        yield proc, node, calls
    finally:
        for sig in (signal.SIGINT, signal.SIGKILL):
            if proc.poll() is None:
                os.killpg(proc.pid, sig)
                try:
                    proc.wait(10)
                except subprocess.TimeoutExpired:
                    pass
        node.destroy_node()
        cctx.shutdown()
        lease.close()


def _spin(node, until, timeout=20.0):
    from rclpy.executors import SingleThreadedExecutor
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    end = time.monotonic() + timeout
    while not until() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    ex.remove_node(node)
    return until()


def test_scene_as_a_managed_node_configure_cleanup_activate_deactivate(case, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from lifecycle_msgs.msg import State, Transition
    from rcl_interfaces.srv import ListParameters
    from visualization_msgs.msg import MarkerArray
    from bridge_sim_msgs.msg import BridgeModel, BridgeResponse, VehicleState
    from bridge_sim.ros import topics

    got, diag = [], []
    with _scene_process(tmp_path) as (proc, node, calls):
        state, change = calls.state, calls.change
        node.create_subscription(MarkerArray, topics.MARKERS, lambda m: got.append(_ns(m.markers[0].header.stamp)),
                                 topics.lockstep_qos())
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda m: diag.extend(m.status),
                                 topics.diagnostics_qos())
        pub_model = node.create_publisher(BridgeModel, topics.BRIDGE_MODEL, topics.latched_qos())
        pub_resp = node.create_publisher(BridgeResponse, topics.BRIDGE_RESPONSE, topics.lockstep_qos())
        pub_state = node.create_publisher(VehicleState, topics.VEHICLE_STATE, topics.lockstep_qos())

        def names():
            return set(_call(node, ListParameters, "/scene/list_parameters", ListParameters.Request()).result.names)
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert node.count_publishers(topics.MARKERS) == 0
        assert "autostart" in names() and "rate" not in names()          # nothing declared before configure
        assert change(Transition.TRANSITION_CONFIGURE) and state() == State.PRIMARY_STATE_INACTIVE
        assert {"rate", "colour_by", "frame_wait_steps", "max_pending", "end_wait"} <= names()
        assert change(Transition.TRANSITION_CLEANUP) and state() == State.PRIMARY_STATE_UNCONFIGURED
        assert _spin(node, lambda: node.count_publishers(topics.MARKERS) == 0)      # cleanup destroyed it
        assert change(Transition.TRANSITION_CONFIGURE) and state() == State.PRIMARY_STATE_INACTIVE
        model = _model(case)
        N, V = int(model.n_steps), len(model.vehicle_ids)
        nj, nm = len(model.joint_ids), len(model.member_ids)
        pub_model.publish(model)
        assert _spin(node, lambda: pub_resp.get_subscription_count() == 1 and pub_state.get_subscription_count() == 1
                     and node.count_publishers(topics.MARKERS) == 1)

        frames = set(_frame_steps(model))

        def feed(lo, hi, drawn=False):
            """Steps lo..hi; with `drawn`, wait at each frame step for its frame (the node's inputs
            keep the last `depth` messages: a burst faster than it draws could overflow them)."""
            for n in range(lo, hi + 1):
                for v in range(V):
                    pub_state.publish(_state(model, v, n))
                pub_resp.publish(_response(model, n, nj, nm))
                t = round(n * model.dt * 1e9)
                if drawn and n in frames and n < N:
                    assert _spin(node, lambda: t in got), (n, got)
            assert pub_resp.wait_for_all_acked() and pub_state.wait_for_all_acked()
        feed(0, 100)                                           # inactive: taken and ignored
        assert not _spin(node, lambda: got, timeout=2.0)
        assert change(Transition.TRANSITION_ACTIVATE) and state() == State.PRIMARY_STATE_ACTIVE
        feed(101, 200, drawn=True)
        want = [round(k * model.dt * 1e9) for k in sorted(frames)]
        assert got == [t for t in want if 120 * 5e6 <= t <= 200 * 5e6]
        assert change(Transition.TRANSITION_DEACTIVATE) and state() == State.PRIMARY_STATE_INACTIVE
        feed(201, 300)                                         # deactivated: no frame
        assert not _spin(node, lambda: len(got) > 5, timeout=2.0)
        assert change(Transition.TRANSITION_ACTIVATE)
        feed(301, N, drawn=True)
        out, _ = proc.communicate(timeout=60)                  # ends by itself after the final step
        assert proc.returncode == 0, out[-3000:]
        _spin(node, lambda: any("frames published" in s.message for s in diag), timeout=10.0)
        assert got == [t for t in want if 120 * 5e6 <= t <= 200 * 5e6 or t >= 320 * 5e6]
        end = [s for s in diag if "frames published" in s.message]
        assert end and end[-1].message == f"{len(got)} frames published, 0 dropped" and end[-1].level == b"\x00"
        assert end[-1].hardware_id == "/scene" and end[-1].name == "bridge_sim: scene"


def test_scene_configure_refuses_a_bad_parameter(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from lifecycle_msgs.msg import State, Transition
    from bridge_sim.ros import topics
    diag = []
    with _scene_process(tmp_path, "-p", "colour_by:=speed") as (proc, node, calls):
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda m: diag.extend(m.status),
                                 topics.diagnostics_qos())
        assert calls.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert not calls.change(Transition.TRANSITION_CONFIGURE)
        assert calls.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert _spin(node, lambda: diag)
        assert diag[0].level == b"\x02" and "colour_by" in diag[0].message and "'speed'" in diag[0].message


def test_scene_refuses_a_bad_parameter_at_autostart_in_one_line(tmp_path):
    env = launcher.ros_env(LEASE.domain_id)
    r = subprocess.run([launcher.executable("scene_node"), "--ros-args", "-p", "max_pending:=0"], env=env,
                       cwd=str(tmp_path), capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == "scene_node: error: <parameter>: max_pending: must be > 0, got 0"
