"""The lockstep node system (bridge_sim.ros): ROS runs against the in-process partitioned run.

Every run here is a two-car crossing of the test_warren truss at 60 mph with dt = 5 ms (455
steps), nodes started through the ament layout (<prefix>/lib/bridge_sim/<exe>, as `ros2 run`
does) unless composed. Each system runs on a ROS domain reserved with launcher.DomainLease
(a lock file per id), with discovery on localhost only, so concurrent test runs on this machine
never meet; every process has its own process group and is killed on the way out.

Equality "within 1e-9" is relative to the largest magnitude of each compared series.
"""
import functools
import math
import os
import re
import signal
import subprocess
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from bridge_sim import analysis, coupling
from bridge_sim.config import load_scenario
from bridge_sim.ros import launcher, messages
from bridge_sim.ros.bridge_node import DIAG_NAME
from ros_helpers import run_killing

REPO = Path(__file__).resolve().parents[1]
PREFIX = Path(sys.prefix)
SPEED = "60 mph"
RUN_TIMEOUT = 240.0
REL = 1e-9

SCENARIO_TEXT = f"""\
name: Test Warren, two cars, 5 ms steps
bridge: {REPO / 'config' / 'bridges' / 'test_warren.yaml'}
tracks: [{{name: main, offset: "0 ft"}}]
trains: [{{train: {REPO / 'config' / 'trains' / 'test_two_cars.yaml'}, track: main}}]
speeds: ["{SPEED}"]
initial_conditions:
  - {{name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}}
  - {{name: none}}
solver: {{dt: "5 ms"}}
outputs: {{members: all, joints: all}}
"""


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("ros_scenario") / "warren_5ms.yaml"
    path.write_text(SCENARIO_TEXT)
    return str(path)


@pytest.fixture(autouse=True)
def no_leftover_nodes(tmp_path):
    """Every node process runs with its output directory (under tmp_path) as working directory:
    after each test none may be left; any that are get killed and fail the test."""
    yield
    left = [pid for pid, cwd in _cwds() if cwd.startswith(str(tmp_path))]
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not left, f"node processes left running: {left}"


def _cwds():
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                yield int(p.name), os.readlink(p / "cwd")
            except OSError:
                pass


@functools.lru_cache(maxsize=None)
def reference(path, ic_name):
    """The in-process partitioned run (coupling.run_partitioned), vehicle histories kept in float64,
    and analysis.simulate's CaseResult (envelopes, impacts)."""
    sc = load_scenario(path, speeds=[SPEED])
    ic = next(i for i in sc.initial_conditions if i.name == ic_name)
    case = coupling.setup(sc)
    model, n = case.model, int(case.n_steps[0])
    rec = coupling.Recorder(model, 1, n, np.arange(len(model.member_ids)), np.arange(len(model.joint_ids)), True,
                            case.fleet, True)
    rec.body, rec.contact = np.zeros(rec.body.shape), np.zeros(rec.contact.shape)   # float64 here
    tensile = coupling.run_partitioned(case, sc, ic, rec)
    sim = analysis.simulate(sc, ic=ic)[0]
    return dict(n=n, defl=rec.joint[:, 0], force=rec.member[:, 0], body=rec.body[:, 0], contact=rec.contact[:, 0],
                tensile=int(tensile.sum()), sim=sim)


def assert_rel(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    scale = np.nanmax(np.abs(b))
    err = np.nanmax(np.abs(a - b)) if a.size else 0.0
    assert np.array_equal(np.isnan(a), np.isnan(b)), f"{what}: NaNs differ"
    assert err <= REL * scale, f"{what}: max difference {err:.3g} > {REL:g} x {scale:.3g}"


def assert_matches(run, path, ic_name):
    ref = reference(path, ic_name)
    res = run.result
    assert res.n_steps == ref["n"] == 455
    h = res.history
    assert_rel(h["t"], np.arange(ref["n"] + 1) * res.dt, "time")
    assert_rel(h["joint_deflection"], ref["defl"], "joint deflection history")
    assert_rel(h["member_force"], ref["force"], "member force history")
    assert_rel(h["vehicle_state"], ref["body"], "vehicle bounce/pitch/roll history")
    assert_rel(h["contact_force"], ref["contact"], "contact force history")
    sim = ref["sim"]
    for k in ("member_max", "member_min", "joint_max", "joint_min"):
        assert_rel(res.dynamic[k], sim.dynamic[k], f"dynamic envelope {k}")
    for k in ("member_pos", "member_neg", "joint_pos"):
        assert_rel(res.impact[k], sim.impact[k], f"impact {k}")
    assert res.tensile_steps == ref["tensile"] == sim.tensile_steps
    # The response really moved: a peak deflection of millimetres, not zeros.
    assert 1e-3 < np.abs(h["joint_deflection"]).max() < 0.1


def no_rejections(run):
    rej = run.rejections()
    assert rej and rej["rejected_total"] == 0, rej


def groups_gone(system):
    for p in system.procs.values():
        with pytest.raises(ProcessLookupError):
            os.killpg(p.pid, 0)


def run_together(systems):
    """Run several systems at once (one supervising thread each); returns their RunResults."""
    with ThreadPoolExecutor(len(systems)) as pool:
        futures = [pool.submit(s.run, RUN_TIMEOUT) for s in systems]
        return [f.result() for f in futures]


def finish(run):
    run.result = launcher.case_result(run)
    return run


# ---------------------------------------------------------------- (a) separate processes
def test_separate_processes_match_in_process_run(scenario, tmp_path):
    system = launcher.RosSystem(scenario, SPEED, "bounce_roll", tmp_path)
    try:
        run = finish(system.run(RUN_TIMEOUT))
    finally:
        system.close()
    assert set(run.returncodes) >= {"bridge", "vehicle_0", "vehicle_1"}
    assert all(c == 0 for c in run.returncodes.values()), run.returncodes
    groups_gone(system)
    # Exactly the processes `ros2 run bridge_sim <exe>` would start.
    assert system.commands["vehicle_1"][0] == str(PREFIX / "lib" / "bridge_sim" / "vehicle_node")
    assert_matches(run, scenario, "bounce_roll")
    no_rejections(run)
    assert sorted(run.collector.response) == list(range(456))
    assert "recorder" in run.returncodes                     # the recorder is part of every default system
    from bridge_sim.ros import mcap_io
    steps = [r.message.step for r in mcap_io.read_messages(tmp_path / launcher.RECORDING, ["/bridge_response"])]
    assert steps == list(range(456))


# ---------------------------------------------------------------- (b) namespaces in one domain
def test_two_namespaced_systems_in_one_domain(scenario, tmp_path):
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile
    from rosgraph_msgs.msg import Clock

    a = launcher.RosSystem(scenario, SPEED, "bounce_roll", tmp_path / "a", namespace="/line_4/bridge_17")
    b = launcher.RosSystem(scenario, SPEED, "none", tmp_path / "b", namespace="/line_4/bridge_18",
                           domain_id=a.domain_id)
    clocks = {"/clock": [], "/line_4/bridge_17/clock": [], "/line_4/bridge_18/clock": []}
    try:
        a._init_local()

        def probe(ctx, ns, cli):          # no remapping: it listens to the real names
            node = Node("clock_probe", context=ctx, start_parameter_services=False)
            for topic, got in clocks.items():
                node.create_subscription(Clock, topic, lambda m, got=got: got.append(m.clock),
                                         QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000))
            return node
        a.add_node(probe)
        ra, rb = run_together([a, b])
        # The probe's last ticks may still be queued in this process: serve it until they are taken.
        final = round(455 * 0.005 * 1e9)
        ns_topics = ("/line_4/bridge_17/clock", "/line_4/bridge_18/clock")
        a.loop.spin_until(lambda: all(clocks[t] and clocks[t][-1].sec * 10**9 + clocks[t][-1].nanosec == final
                                      for t in ns_topics), timeout=30)
    finally:
        a.close()
        b.close()
    assert a.domain_id == b.domain_id
    for run, ic in ((ra, "bounce_roll"), (rb, "none")):
        finish(run)
        assert_matches(run, scenario, ic)
        no_rejections(run)
    # Each system's clock stays in its namespace; nothing on the global /clock.
    assert clocks["/clock"] == []
    for topic in ns_topics:
        last = clocks[topic][-1]
        assert last.sec * 10**9 + last.nanosec == final, topic


# ---------------------------------------------------------------- (c) two domains
def test_two_runs_on_different_domains_do_not_see_each_other(scenario, tmp_path):
    """Same node names, same namespace, different initial conditions, at the same time: each
    bridge also waits for a 'gate' node, created in both systems once both bridges are up, so
    the two lockstep runs overlap."""
    import time as _time
    from rclpy.node import Node

    from bridge_sim.ros import topics
    from bridge_sim_msgs.msg import BridgeResponse
    gated = {"bridge_params": {"wait_for_nodes": ["collector", "gate"]}}
    a = launcher.RosSystem(scenario, SPEED, "bounce_roll", tmp_path / "a", **gated)
    b = launcher.RosSystem(scenario, SPEED, "none", tmp_path / "b", **gated)
    most, first_last = {}, {}

    def watch(name):
        def on_step(step):
            now = _time.monotonic()
            first_last.setdefault(name, [now, now])[1] = now
        return on_step

    def graph(system, codes):
        """The most nodes of each name system a's graph ever showed during its run."""
        if system.collector.last_step >= 0:
            names = system.collector.get_node_names()
            for n in set(names):
                most[n] = max(most.get(n, 0), names.count(n))

    def gate(ctx, ns, cli):
        node = Node("gate", context=ctx, start_parameter_services=False)
        node.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, lambda m: None, topics.lockstep_qos(), raw=True)
        return node
    try:
        for s, name in ((a, "a"), (b, "b")):
            s._init_local()
            s.collector.on_step = watch(name)
        with ThreadPoolExecutor(2) as pool:
            fa, fb = pool.submit(a.run, RUN_TIMEOUT, graph), pool.submit(b.run, RUN_TIMEOUT)
            end = _time.monotonic() + 120
            while not all("bridge" in s.collector.get_node_names() for s in (a, b)) and _time.monotonic() < end:
                _time.sleep(0.05)
            a.add_node(gate)
            # b may start only once a is stepping, so b's nodes are alive through a's run
            while "a" not in first_last and _time.monotonic() < end:
                _time.sleep(0.01)
            b.add_node(gate)
            ra, rb = fa.result(), fb.result()
    finally:
        a.close()
        b.close()
    assert a.domain_id != b.domain_id
    # While it ran, system a's graph never held two nodes of one name (b's would double them).
    assert most["bridge"] == most["collector"] == most["gate"] == 1, most
    assert all(c == 1 for c in most.values()), most
    # System b's nodes were alive through a's whole run: b was in its graph before a's gate was
    # added and gets its own gate only once a is stepping. Whether the two lockstep phases overlap
    # further depends on the machine's load, so that is not asserted.
    (a0, a1), (b0, b1) = first_last["a"], first_last["b"]
    assert a0 < b0 < b1, first_last
    for run, ic in ((ra, "bounce_roll"), (rb, "none")):
        finish(run)
        assert_matches(run, scenario, ic)
        no_rejections(run)


# ---------------------------------------------------------------- (d) a vehicle dies
def test_killed_vehicle_stops_the_bridge_naming_vehicle_and_step(scenario, tmp_path):
    system = launcher.RosSystem(scenario, SPEED, "bounce_roll", tmp_path, step_timeout=2.0)
    error, codes, killed_step = run_killing(system, "vehicle_1", 100, RUN_TIMEOUT)
    msg = str(error)
    m = re.search(r"bridge_node failed \(exit 1\): .*vehicle car_2 \(index 1, node vehicle_1\) sent no contact "
                  r"forces for step (\d+) within 2 s", msg)
    assert m, msg
    stopped_at = int(m.group(1))
    # The bridge stopped after the kill and before the end, at the step after vehicle_1's last answer
    # (its state for step k follows its forces for k). How many steps ran between seeing step 100 and
    # the kill landing depends only on the machine's speed, so it is not bounded here.
    ref = reference(scenario, "bounce_roll")
    assert killed_step <= stopped_at < ref["n"]
    answered = [k for (vid, k) in system.collector.state if vid == "car_2"]
    assert answered and max(answered) + 1 <= stopped_at
    assert all(c is not None for c in codes.values()), codes
    assert codes["bridge"] == 1 and codes["vehicle_1"] == -signal.SIGKILL
    groups_gone(system)
    # The other vehicle saw the bridge leave and stopped by itself.
    assert codes["vehicle_0"] == 1
    assert "the bridge went away" in system.log_text("vehicle_0")
    # The bridge said so on /diagnostics too.
    errors = [d for d in system.collector.diagnostics if d["level"] == 2 and d["name"] == DIAG_NAME]
    assert errors and "car_2" in errors[-1]["message"] and f"step {stopped_at}" in errors[-1]["message"]
    # Everything up to the failing step was published and is the in-process run's.
    col = system.collector
    assert sorted(col.response) == list(range(stopped_at + 1))
    got = np.array([col.response[n][0] for n in range(stopped_at + 1)])
    assert_rel(got, ref["defl"][:stopped_at + 1], "deflection before the failure")
    assert "recorder" in codes                     # the recorder is part of every default system
    from bridge_sim.ros import mcap_io
    recs = mcap_io.read_messages(tmp_path / launcher.RECORDING, ["/bridge_response"])
    assert [r.message.step for r in recs] == list(range(stopped_at + 1))
    assert_rel([messages.f64(r.message.joint_deflection) for r in recs], ref["defl"][:stopped_at + 1],
               "recorded deflection before the failure")


# ---------------------------------------------------------------- (e) bad messages
BAD_AT = {20: "wrong_step_ahead", 21: "wrong_step_behind", 30: "wrong_size", 40: "nan", 50: "inf",
          60: "unknown_index", 70: "unknown_id"}


def injecting_vehicle(params):
    """A real vehicle_1 (VehicleNode) that, at some steps, first sends one bad WheelContactForces."""
    from rclpy.parameter import Parameter

    from bridge_sim.ros.vehicle_node import VehicleNode
    from bridge_sim_msgs.msg import WheelContactForces

    def factory(ctx, ns, cli):
        node = VehicleNode(vehicle_index=1, context=ctx, namespace=ns, cli_args=cli,
                           parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        good = node._publish_forces
        sent = []

        def publish(buf):
            msg = messages.decode(bytes(buf), WheelContactForces)      # what the node is about to send
            kind = BAD_AT.get(msg.step)
            if kind:
                bad = WheelContactForces(step=msg.step, vehicle_id=msg.vehicle_id, vehicle_index=msg.vehicle_index,
                                         force=list(msg.force))
                if kind == "wrong_step_ahead":
                    bad.step = msg.step + 3
                elif kind == "wrong_step_behind":
                    bad.step = msg.step - 1
                elif kind == "wrong_size":
                    bad.force = list(msg.force[:5])
                elif kind == "nan":
                    bad.force[2] = math.nan
                elif kind == "inf":
                    bad.force[7] = -math.inf
                elif kind == "unknown_index":
                    bad.vehicle_index = 7
                elif kind == "unknown_id":
                    bad.vehicle_id = "car_9"
                bad.force = [f * 3.0 for f in bad.force]          # would spoil the run if integrated
                node.pub_forces.publish(bad)
                sent.append(kind)
            good(buf)
        node._publish_forces = publish
        node.sent_bad = sent
        return node
    return factory


def test_bad_forces_are_rejected_counted_and_never_integrated(scenario, tmp_path):
    system = launcher.RosSystem(scenario, SPEED, "bounce_roll", tmp_path)
    try:
        system._init_local()
        spec = next(s for s in system.specs if s.name == "vehicle_1")
        node = system.add_node(injecting_vehicle(spec.params))
        run = finish(system.run(RUN_TIMEOUT, skip=("vehicle_1",)))
    finally:
        system.close()
    assert sorted(node.sent_bad) == sorted(BAD_AT.values())
    rej = run.rejections()
    assert rej == {"rejected_total": 7, "rejected_wrong_step": 2, "rejected_wrong_size": 1, "rejected_non_finite": 2,
                   "rejected_unknown_vehicle": 2, "rejected_duplicate": 0}, rej
    warns = [d for d in run.collector.diagnostics if d["level"] == 1 and d["name"] == DIAG_NAME]
    assert len(warns) == 7
    assert "car_9" in warns[-1]["last_rejection"]
    assert_matches(run, scenario, "bounce_roll")


# ---------------------------------------------------------------- composed, CLI, partial vehicles
def test_cli_ros_composed_run_writes_the_in_process_results(scenario, tmp_path):
    out = tmp_path / "out"
    r = subprocess.run([str(PREFIX / "bin" / "bridge-sim"), "run", scenario, "--mode", "ros", "--composed",
                        "--case", "bounce_roll", "--out", str(out)],
                       capture_output=True, text=True, timeout=RUN_TIMEOUT, start_new_session=True)
    assert r.returncode == 0, r.stderr[-2000:]
    ref = reference(scenario, "bounce_roll")
    h = np.load(out / "history_60_mph_bounce_roll.npz")
    assert_rel(h["joint_deflection_m"], ref["defl"], "npz joint deflection")
    assert_rel(h["member_force_N"], ref["force"], "npz member force")
    assert_rel(h["contact_force_N"], ref["contact"], "npz contact force")
    assert (out / "impact.csv").is_file() and (out / "impact.md").is_file()
    assert "composed (one process)" in r.stdout


def test_composed_with_one_vehicle_inside_the_bridge(scenario, tmp_path):
    """expected_vehicles = [1]: vehicle 0 is integrated inside the bridge node, vehicle 1 is a node."""
    run = launcher.run_system(scenario, SPEED, "bounce_roll", tmp_path, composed=True, timeout=RUN_TIMEOUT,
                              vehicles=[1], monitor=False, recorder=False)
    assert_matches(run, scenario, "bounce_roll")
    no_rejections(run)


# ---------------------------------------------------------------- (f) the ament layout
@pytest.mark.parametrize("exe", ["bridge_node", "vehicle_node", "monitor_node", "recorder_node"])
def test_ament_executables_start(exe):
    path = PREFIX / "lib" / "bridge_sim" / exe
    r = subprocess.run([str(path), "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"usage: {exe} --ros-args")


def test_bad_scenario_is_one_line_error_exit_2(tmp_path):
    lease = launcher.DomainLease()
    try:
        r = subprocess.run([str(PREFIX / "lib" / "bridge_sim" / "bridge_node"), "--ros-args",
                            "-p", f"scenario:={tmp_path / 'missing.yaml'}"], capture_output=True, text=True,
                           timeout=120, env=launcher.ros_env(lease.domain_id))
    finally:
        lease.close()
    assert r.returncode == 2
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert err == [f"bridge_node: error: {tmp_path / 'missing.yaml'}: scenario: file not found"], r.stderr


# ---------------------------------------------------------------- SIGINT / SIGTERM of the launcher
def _procs_in(directory):
    """Pids of the processes whose working directory is ``directory`` (the launcher starts its nodes there)."""
    return [pid for pid, cwd in _cwds() if cwd == str(directory)]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_launcher_kills_every_node(scenario, tmp_path, sig):
    import time as _time
    long = tmp_path / "long.yaml"
    long.write_text(SCENARIO_TEXT.replace('dt: "5 ms"', 'dt: "0.2 ms"'))      # 11,000 steps: still running
    out = (tmp_path / "out").resolve()
    cli = subprocess.Popen([str(PREFIX / "bin" / "bridge-sim"), "run", str(long), "--mode", "ros", "--out", str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        end = _time.monotonic() + 120
        while len(_procs_in(out)) < 5 and _time.monotonic() < end and cli.poll() is None:
            _time.sleep(0.1)
        _time.sleep(1.0)                       # the nodes are past their start-up (re-exec) by now
        nodes = _procs_in(out)
        assert len(nodes) >= 5 and cli.poll() is None, (nodes, cli.poll())
        cli.send_signal(sig)
        _, err = cli.communicate(timeout=60)
    finally:
        if cli.poll() is None:
            os.killpg(cli.pid, signal.SIGKILL)
            cli.wait(10)
        for pid in _procs_in(out):             # a failed launcher must not leave nodes behind this test
            os.killpg(pid, signal.SIGKILL)
    assert cli.returncode == 130, err[-2000:]
    assert "interrupted" in err
    assert _procs_in(out) == []
    for pid in nodes:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


# ---------------------------------------------------------------- the launch file (no ROS launch here)
def test_launch_file_describes_the_system(scenario, monkeypatch):
    """launch/bridge_sim.launch.py run against stand-ins of launch / launch_ros."""
    import importlib.util
    import types
    made = []

    class Recorded:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs
            made.append(self)

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context[self.name]

    fake = {"launch": types.ModuleType("launch"), "launch.actions": types.ModuleType("launch.actions"),
            "launch.substitutions": types.ModuleType("launch.substitutions"),
            "launch_ros": types.ModuleType("launch_ros"), "launch_ros.actions": types.ModuleType("launch_ros.actions")}
    fake["launch"].LaunchDescription = lambda items: list(items)
    fake["launch.actions"].DeclareLaunchArgument = Recorded
    fake["launch.actions"].OpaqueFunction = Recorded
    fake["launch.substitutions"].LaunchConfiguration = LaunchConfiguration
    fake["launch_ros.actions"].Node = Recorded
    for name, mod in fake.items():
        monkeypatch.setitem(sys.modules, name, mod)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(PREFIX))
    spec = importlib.util.spec_from_file_location("bridge_sim_launch", REPO / "launch" / "bridge_sim.launch.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    desc = mod.generate_launch_description()
    args = {a.args[0] for a in desc if a.args}
    assert args == {"scenario", "speed", "initial_condition", "namespace", "output_dir", "params_file",
                    "use_sim_time", "scene"}
    opaque = desc[-1].kwargs["function"]
    nodes = opaque({"scenario": scenario, "speed": "60 mph", "initial_condition": "none",
                    "namespace": "/line_4/bridge_17", "output_dir": "/tmp/x", "params_file": "",
                    "use_sim_time": "false", "scene": "false"})
    by_name = {n.kwargs["name"]: n.kwargs for n in nodes}
    assert sorted(by_name) == ["bridge", "monitor", "recorder", "vehicle_0", "vehicle_1"]
    for name, kw in by_name.items():
        assert (PREFIX / "lib" / "bridge_sim" / kw["executable"]).is_file()
        params_file = Path(kw["parameters"][0])
        assert params_file.is_file(), params_file
        assert kw["namespace"] == "/line_4/bridge_17"
        assert kw["remappings"] == [("/clock", "/line_4/bridge_17/clock")]
    assert by_name["vehicle_1"]["parameters"][1]["vehicle_index"] == 1
    assert by_name["bridge"]["parameters"][1]["speed"] == "60 mph"


def test_missing_peers_are_named_when_matching_times_out(scenario, tmp_path):
    system = launcher.RosSystem(scenario, SPEED, "none", tmp_path, monitor=False, match_timeout=3.0)
    try:
        with pytest.raises(launcher.RosRunError) as err:
            system.run(RUN_TIMEOUT, skip=("vehicle_1", "recorder"))
        codes = {n: p.poll() for n, p in system.procs.items()}
    finally:
        system.close()
    msg = str(err.value)
    assert "bridge_node failed (exit 1)" in msg and "not matched within 3 s" in msg, msg
    assert "vehicle car_2 (index 1) (node /vehicle_1: no subscriber on /wheel_kinematics)" in msg
    assert "vehicle car_2 (index 1) (node /vehicle_1: no publisher on /contact_forces)" in msg
    assert "the recorder (node /recorder: no subscriber on /bridge_response)" in msg
    assert "car_1" not in msg                                   # vehicle_0 was there
    assert codes["bridge"] == 1 and codes["vehicle_0"] == 1
    assert "the bridge went away" in system.log_text("vehicle_0")


def test_bridge_alone_with_every_vehicle_inside(scenario, tmp_path):
    """expected_vehicles = none: the bridge node integrates both vehicles itself, nothing is awaited."""
    run = launcher.run_system(scenario, SPEED, "bounce_roll", tmp_path, composed=True, timeout=RUN_TIMEOUT,
                              vehicles=[], monitor=False, recorder=False)
    assert_matches(run, scenario, "bounce_roll")
    assert run.rejections()["rejected_total"] == 0
