"""Operating the node system: warm kernels, no orphans, refusals on diagnostics, parameter and
lifecycle services, publish failures, parent death, ROS_DOMAIN_ID, partial monitor output, the
exchange's force bound (issue 10 "Starting and stopping", "Parameters and lifecycle"; issue 12
"ROS faults")."""
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from bridge_sim.ros import launcher, mcap_io, supervisor
from test_ros_system import (PREFIX, RUN_TIMEOUT, SCENARIO_TEXT, SPEED, _cwds, _procs_in,  # noqa: F401
                             no_leftover_nodes, scenario)

REPO = Path(__file__).resolve().parents[1]


def _exited(system):
    """Exit codes the nodes reached by themselves (before the supervisor stopped anyone)."""
    return getattr(system, "exited", {})


def _assert_peers_ended_by_themselves(system, tmp_path, why):
    ex = _exited(system)
    assert ex.get("monitor") == 1 and ex.get("recorder") == 1, ex
    assert why in system.log_text("monitor") and why in system.log_text("recorder")
    # The bag was finished: summary, footer and metadata.yaml (readers that refuse unfinished files open it).
    bag = tmp_path / launcher.RECORDING
    assert (bag / "metadata.yaml").is_file()
    return mcap_io.read_messages(bag, ["/bridge_response"])


# ---------------------------------------------------------------- orphans (three cases)
def _kill_when(system, name, at_step, done):
    """The collector's step hook: kill `name` as the response of `at_step` arrives (done: a dict)."""
    def hook(step):
        if "step" not in done and step >= at_step:
            done["step"] = step
            system.kill(name, signal.SIGKILL)
    return hook


def test_killed_vehicle_ends_monitor_and_recorder(scenario, tmp_path):
    system = launcher.RosSystem(scenario, SPEED, "bounce_roll", tmp_path, step_timeout=2.0)
    killed = {}
    try:
        system._init_local()
        system.collector.on_step = _kill_when(system, "vehicle_1", 100, killed)
        with pytest.raises(launcher.RosRunError) as err:
            system.run(RUN_TIMEOUT)
    finally:
        system.close()
    assert "sent no contact forces" in str(err.value)
    recs = _assert_peers_ended_by_themselves(system, tmp_path, "the bridge failed")
    steps = [r.message.step for r in recs]
    assert steps and steps == list(range(len(steps))) and killed["step"] <= steps[-1] < 455
    text = (tmp_path / "impact.csv").read_text().splitlines()
    assert text[0].startswith("# partial: the bridge failed") and f"of 455" in text[0], text[0]
    assert len(text) > 2                                   # the partial envelopes are written


def test_vehicle_never_started_ends_monitor_and_recorder(scenario, tmp_path):
    system = launcher.RosSystem(scenario, SPEED, "none", tmp_path, match_timeout=3.0)
    try:
        with pytest.raises(launcher.RosRunError) as err:
            system.run(RUN_TIMEOUT, skip=("vehicle_1",))
    finally:
        system.close()
    assert "not matched within 3 s" in str(err.value)
    recs = _assert_peers_ended_by_themselves(system, tmp_path, "the bridge failed")
    assert [r.message.step for r in recs] == []             # nothing ran; the bag is empty but whole


def test_vehicle_refusing_its_scenario_stops_the_bridge_at_once(scenario, tmp_path):
    bad = tmp_path / "other.yaml"
    bad.write_text(SCENARIO_TEXT.replace("trains: [", "trainz: ["))      # a scenario this vehicle refuses
    system = launcher.RosSystem(scenario, SPEED, "none", tmp_path, match_timeout=120.0)
    argv = system.commands["vehicle_1"]
    k = next(i for i, a in enumerate(argv) if a.startswith("scenario:="))
    argv[k] = f"scenario:='{bad}'"
    try:
        with pytest.raises(launcher.RosRunError) as err:
            system.run(RUN_TIMEOUT)
    finally:
        system.close()
    msg = str(err.value)
    # The bridge names the vehicle and its reason, from the vehicle's diagnostics (not a match timeout).
    assert "vehicle car_2 (index 1, node vehicle_1) failed:" in msg and "other.yaml" in msg, msg
    assert "not matched" not in msg
    assert _exited(system)["vehicle_1"] == 2 and _exited(system)["bridge"] == 1
    _assert_peers_ended_by_themselves(system, tmp_path, "the bridge failed")


# ---------------------------------------------------------------- warm kernels
WARM_SCRIPT = """
import os, sys
cache = os.environ["NUMBA_CACHE_DIR"]
assert not os.listdir(cache)
from bridge_sim.ros import lockstep, launcher
from bridge_sim import contact, coupling, exchange, integrators, vehicles
from bridge_sim.ros import messages

def kernels():
    out = {}
    for mod in (messages, exchange, coupling, integrators, vehicles, contact):
        for name, obj in vars(mod).items():
            if hasattr(obj, "signatures") and hasattr(obj, "py_func"):
                out[f"{mod.__name__}.{name}"] = len(obj.signatures)
    return out

ready = {}
real = lockstep.wait_for_graph
def wait_for_graph(*a, **k):
    if not ready:                      # every node built and configured: the bridge is about to match
        ready.update(kernels())
    return real(*a, **k)
lockstep.wait_for_graph = wait_for_graph
from bridge_sim.ros.bridge_node import BridgeNode
after = {}
real_finish = BridgeNode.finish
def finish(self, *a, **k):             # the lockstep is over: what compiled since the nodes were ready?
    after.update(kernels())
    return real_finish(self, *a, **k)
BridgeNode.finish = finish
run = launcher.run_system(sys.argv[1], sys.argv[2], "bounce_roll", sys.argv[3], composed=True, timeout=600,
                          step_timeout=60.0)
grown = {k: (ready.get(k, 0), v) for k, v in after.items() if v != ready.get(k, 0)}
print("READY", sorted(k for k, v in ready.items() if v))
print("GROWN", grown)
print("CACHE", len(os.listdir(cache)))
"""


def test_every_kernel_is_compiled_before_the_nodes_are_ready(scenario, tmp_path):
    """On an empty numba cache, no kernel compiles after the nodes are configured (inside a step)."""
    cache = tmp_path / "numba_cache"
    cache.mkdir()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    r = subprocess.run([sys.executable, "-c", WARM_SCRIPT, scenario, SPEED, str(tmp_path / "out")], env=env,
                       capture_output=True, text=True, timeout=900, cwd=str(REPO))
    assert r.returncode == 0, r.stderr[-3000:]
    lines = {ln.split(" ", 1)[0]: ln.split(" ", 1)[1] for ln in r.stdout.splitlines() if " " in ln}
    assert lines["GROWN"] == "{}", lines["GROWN"]
    for k in ("bridge_sim.ros.messages._read_fixed", "bridge_sim.exchange.all_finite", "bridge_sim.exchange.within"):
        assert k in lines["READY"], lines["READY"]
    assert int(lines["CACHE"]) > 0                        # they were compiled here, into the empty cache


# ---------------------------------------------------------------- the exchange's force bound
def test_forces_beyond_the_static_load_bound_are_refused(scenario):
    from bridge_sim.case import Case
    from bridge_sim.exchange import FORCE_BOUND, OUT_OF_RANGE, Refused
    case = Case(scenario, SPEED, "none")
    ex = case.exchange()
    static = case.setup.fleet.static_force
    w1 = case.wheels[1]
    ok = static[w1][None, :] * 3.0                       # a large but physical dynamic load
    rogue = ok.copy()
    rogue[0, 2] = 1e30
    for bad in (rogue, -rogue, np.full_like(ok, np.nan)):
        with pytest.raises(Refused) as e:
            ex.put(1, 0, bad)
        assert e.value.kind == OUT_OF_RANGE
    just_over = ok.copy()
    just_over[0, 0] = static[w1][0] * FORCE_BOUND * 1.0001
    with pytest.raises(Refused):
        ex.put(1, 0, just_over)
    assert ex.due == [0, 1]                              # nothing was taken from vehicle 1
    assert ex.put(1, 0, ok) == 1 and ex.due == [0]


# ---------------------------------------------------------------- publish failures
def test_a_failed_publish_inside_the_loop_is_a_clean_lockstep_error():
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from std_msgs.msg import Empty

    from bridge_sim.ros import lockstep
    ctx = Context()
    rclpy.init(context=ctx, domain_id=launcher.DomainLease().domain_id)
    try:
        node = Node("pub_fail", context=ctx)
        pub = node.create_publisher(Empty, "tick", 10)

        def failing(msg):
            raise lockstep.RCLError("Failed to publish: rcl_publish failed, at ./src/rcl/publisher.c:284")
        node.create_subscription(Empty, "tick", failing, 10)
        loop = lockstep.Loop(ctx, [node])
        end = time.monotonic() + 20
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            time.sleep(0.02)
        pub.publish(Empty())
        with pytest.raises(lockstep.PublishError) as e:
            loop.spin_until(lambda: False, timeout=20)
        assert "Failed to publish" in str(e.value) and "went away" in str(e.value)
        node.destroy_node()
    finally:
        ctx.shutdown()


# ---------------------------------------------------------------- lifecycle
def _client_node(domain):
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    ctx = Context()
    with supervisor._discovery_env():
        rclpy.init(context=ctx, domain_id=domain)
    return ctx, Node("lifecycle_test_client", context=ctx)


# Services that only read: asking one again is harmless.
QUERIES = ("get_state", "get_available_transitions", "list_parameters", "get_parameters", "describe_parameters",
           "get_parameter_types")


def _call(node, srv_type, name, request, timeout=30.0):
    """One service call: its answer. One client per service and node, kept: rmw_fastrtps sends a
    response only once the server has matched the client's response reader, and waits at most
    100 ms for that, so on a loaded machine the first answer to a new client can be lost (a
    known rmw limit, not the node's). A query is then asked again, up to three times within
    ``timeout``; a change_state is asked once."""
    from rclpy.executors import SingleThreadedExecutor
    clients = node.__dict__.setdefault("_test_clients", {})
    if name not in clients:
        clients[name] = node.create_client(srv_type, name)
    cli = clients[name]
    assert cli.wait_for_service(timeout_sec=timeout), f"{name} not available"
    attempts = 3 if name.rsplit("/", 1)[-1] in QUERIES else 1
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    try:
        for _ in range(attempts):
            fut = cli.call_async(request)
            ex.spin_until_future_complete(fut, timeout_sec=timeout / attempts)
            if fut.done():
                break
            cli.remove_pending_request(fut)
    finally:
        ex.remove_node(node)
    assert fut.done(), f"{name}: no answer within {timeout} s ({attempts} request(s))"
    return fut.result()


def test_bridge_as_a_managed_node_configure_cleanup_activate(scenario, tmp_path):
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    from rcl_interfaces.srv import GetParameters, ListParameters
    from bridge_sim_msgs.msg import BridgeResponse
    from bridge_sim.ros import topics

    lease = launcher.DomainLease()
    env = launcher.ros_env(lease.domain_id)
    argv = [launcher.executable("bridge_node"), "--ros-args", "-p", f"scenario:={scenario}", "-p", f"speed:='{SPEED}'",
            "-p", "initial_condition:=none", "-p", "autostart:=false", "-p", "expected_vehicles:=[none]",
            "-p", "wait_for_monitor:=false", "-p", "wait_for_recorder:=false", "-p", "state_subscribers:=0"]
    proc = subprocess.Popen(argv, env=env, cwd=str(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    ctx, node = _client_node(lease.domain_id)
    got = []
    try:
        node.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, lambda m: got.append(m.step),
                                 topics.lockstep_qos())

        def state():
            return _call(node, GetState, "/bridge/get_state", GetState.Request()).current_state.id

        def change(tid):
            return _call(node, ChangeState, "/bridge/change_state",
                         ChangeState.Request(transition=Transition(id=tid))).success
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert node.count_publishers(topics.BRIDGE_RESPONSE) == 0          # nothing built before configure
        # Parameters are served while the node waits for its manager (those of the case: once configured).
        names = _call(node, ListParameters, "/bridge/list_parameters", ListParameters.Request()).result.names
        assert "autostart" in names and "scenario" not in names
        assert change(Transition.TRANSITION_CONFIGURE) and state() == State.PRIMARY_STATE_INACTIVE
        names = _call(node, ListParameters, "/bridge/list_parameters", ListParameters.Request()).result.names
        assert {"scenario", "speed", "step_timeout"} <= set(names)
        vals = _call(node, GetParameters, "/bridge/get_parameters",
                     GetParameters.Request(names=["speed", "step_timeout"])).values
        assert vals[0].string_value == SPEED and vals[1].double_value == 5.0
        assert change(Transition.TRANSITION_CLEANUP) and state() == State.PRIMARY_STATE_UNCONFIGURED
        assert change(Transition.TRANSITION_CONFIGURE) and state() == State.PRIMARY_STATE_INACTIVE
        end = time.monotonic() + 30
        while node.count_publishers(topics.BRIDGE_RESPONSE) == 0 and time.monotonic() < end:
            time.sleep(0.05)
        time.sleep(1.0)                                 # our subscription matched the new publisher
        assert got == []                                # inactive: no step ran
        assert change(Transition.TRANSITION_ACTIVATE)
        out, _ = proc.communicate(timeout=RUN_TIMEOUT)
        assert proc.returncode == 0, out[-3000:]
        from rclpy.executors import SingleThreadedExecutor
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        end = time.monotonic() + 10
        while len(got) < 456 and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.1)
        assert sorted(set(got)) == list(range(456))      # the whole run, after activate
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
        node.destroy_node()
        ctx.shutdown()
        lease.close()


def _interrupted_long_run(tmp_path, on_poll):
    """A run of 11,000 steps (0.2 ms), supervised with `on_poll`, which ends it (RosRunError)."""
    long = tmp_path / "long.yaml"
    long.write_text(SCENARIO_TEXT.replace('dt: "5 ms"', 'dt: "0.2 ms"'))
    system = launcher.RosSystem(str(long), SPEED, "none", tmp_path)
    try:
        system.start()
        with pytest.raises(launcher.RosRunError):
            system.wait(RUN_TIMEOUT, on_poll=on_poll)
    finally:
        system.close()
    return system


# ---------------------------------------------------------------- parameters during a run
def test_parameter_services_answer_during_a_run(scenario, tmp_path):
    from rcl_interfaces.srv import GetParameters, ListParameters
    answers = {}

    def ask(system, codes):
        if answers or not system.collector.response:
            return
        ctx, node = _client_node(system.domain_id)
        try:
            for name in ("bridge", "vehicle_0", "vehicle_1", "monitor", "recorder"):
                names = _call(node, ListParameters, f"/{name}/list_parameters", ListParameters.Request()).result.names
                answers[name] = set(names)
            answers["speed"] = _call(node, GetParameters, "/monitor/get_parameters",
                                     GetParameters.Request(names=["speed"])).values[0].string_value
            answers["step"] = max(system.collector.response)
        finally:
            node.destroy_node()
            ctx.shutdown()
        system.stop()
    _interrupted_long_run(tmp_path, ask)
    assert answers["speed"] == SPEED
    assert {"scenario", "speed", "step_timeout", "expected_vehicles", "autostart"} <= answers["bridge"]
    assert {"vehicle_index", "scenario"} <= answers["vehicle_1"]
    assert {"output_dir", "static_reference"} <= answers["monitor"]
    assert {"output", "topics"} <= answers["recorder"]
    assert answers["step"] < 11000                        # asked during the run (11,364 steps), not after it


# ---------------------------------------------------------------- the launcher's death
def _domain_of(pid):
    env = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    return int(next(e for e in env if e.startswith(b"ROS_DOMAIN_ID=")).split(b"=", 1)[1])


def _locked(domain):
    path = Path(tempfile.gettempdir()) / "bridge_sim_ros_domains" / f"{domain}.lock"
    with open(path, "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return True
        fcntl.flock(fh, fcntl.LOCK_UN)
        return False


def test_nodes_die_with_a_killed_launcher_and_keep_the_domain_reserved(tmp_path):
    long = tmp_path / "long.yaml"
    long.write_text(SCENARIO_TEXT.replace('dt: "5 ms"', 'dt: "0.2 ms"'))
    out = (tmp_path / "out").resolve()
    cli = subprocess.Popen([str(PREFIX / "bin" / "bridge-sim"), "run", str(long), "--mode", "ros", "--out", str(out)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                           env={k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"})
    try:
        end = time.monotonic() + 120
        while len(_procs_in(out)) < 5 and time.monotonic() < end and cli.poll() is None:
            time.sleep(0.1)
        time.sleep(1.0)
        nodes = _procs_in(out)
        assert len(nodes) >= 5 and cli.poll() is None
        domain = _domain_of(nodes[0])
        assert _locked(domain)
        cli.kill()                                       # SIGKILL: the launcher cleans up nothing
        cli.wait(10)
        end = time.monotonic() + 60
        while _procs_in(out) and time.monotonic() < end:
            assert _locked(domain), "the domain was released while nodes still run on it"
            time.sleep(0.02)
        assert _procs_in(out) == []                      # every node died with the launcher
        # An exiting process lets go of its working directory (what _procs_in reads) before the
        # kernel's deferred close of its files drops its lock: allow that moment, at most 5 s.
        end = time.monotonic() + 5
        while _locked(domain) and time.monotonic() < end:
            time.sleep(0.02)
        assert not _locked(domain)                       # and the domain went with the last one
    finally:
        for pid in _procs_in(out):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


# ---------------------------------------------------------------- ROS_DOMAIN_ID, monitor SIGINT
def test_mode_ros_honours_ros_domain_id(scenario, tmp_path):
    domain = launcher.DomainLease()
    did = domain.domain_id
    domain.close()                                        # free for the run; the run uses it as given
    r = subprocess.run([str(PREFIX / "bin" / "bridge-sim"), "run", scenario, "--mode", "ros", "--composed",
                        "--case", "none", "--out", str(tmp_path / "out")],
                       env=dict(os.environ, ROS_DOMAIN_ID=str(did)), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"domain {did}:" in r.stdout
    r = subprocess.run([str(PREFIX / "bin" / "bridge-sim"), "run", scenario, "--mode", "ros", "--composed",
                        "--case", "none", "--out", str(tmp_path / "out2")],
                       env=dict(os.environ, ROS_DOMAIN_ID="banana"), capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "ROS_DOMAIN_ID" in r.stderr and "banana" in r.stderr, r.stderr[-2000:]


def test_monitor_interrupted_mid_run_marks_impact_csv_partial(scenario, tmp_path):
    sent = {}

    def interrupt(system, codes):
        if not sent and len(system.collector.response) > 200:
            sent["step"] = max(system.collector.response)
            system.kill("monitor", signal.SIGINT)
        if sent and codes.get("monitor") is not None:
            system.stop()
    system = _interrupted_long_run(tmp_path, interrupt)
    assert system.exited["monitor"] == 1
    n = system.case.n_steps
    first = (tmp_path / "impact.csv").read_text().splitlines()[0]
    assert first.startswith("# partial: interrupted at step ") and first.endswith(f" of {n}"), first
    step = int(first.split("at step ")[1].split()[0])
    assert 0 <= step < n                                  # (the monitor may lag the collector: no lower bound)
    assert len((tmp_path / "impact.csv").read_text().splitlines()) > 2
