"""Lockstep steps/s of the bridge_sim node system, beside a naive rclpy baseline (not a test).

    .venv/bin/python bench/lockstep.py [--pairs K] [--repeat K] [--only REGEX]

Coupled runs of config/scenarios/bench_six_vehicles.yaml (test_warren truss, rigid-body cars,
dt 2 ms, 3,546 steps; the one-vehicle case takes its first car only, same steps):

  (1) bridge_sim nodes, 1 vehicle node in a separate process
  (2) bridge_sim nodes, 6 vehicle nodes in separate processes
  (3) bridge_sim nodes, 6 vehicles composed in one process with the bridge (one Loop)
  baseline: the same components and step counts, one std_msgs/Float64MultiArray per vehicle per
  direction, every process driven by rclpy.spin_once (the textbook way), 1 and 6 vehicles.

Both sides do the same physics (coupling.BridgeComponent, vehicles.VehicleComponent), so the
figures compare the transport. The steps/s are timed over the lockstep loop only (start-up and
discovery excluded); the bridge_sim figures are those its bridge node logs. "physics only" is the
same components called in one process without any messages: the ceiling for any transport.

Before and after issue 8 in the same run: lockstep.Loop now runs on rclpy.experimental.
EventsExecutor; the wait-set loop it replaced lives on in bench/waitset_loop.py only. The rows
marked "before" run the same node code on that loop: node processes started by this script (the
"after" rows beside them are started the same way, on lockstep.Loop), and the composed run with
it patched in. The last lines give each after row against its before row. On this shared machine
one configuration's figure moves by 10-20 % from one run to the next (and "physics only" by up to 2x
within an hour), more than the two loops differ, so each before/after pair is run K times
interleaved (before, after, after, before, ...; --pairs, default 5): the table gives the median of
each side, and the last lines the median and range of the K paired ratios.
"raw lockstep messages" rows exchange the exact raw CDR buffers the nodes send, with no physics
and no node code, driven four ways: the wait-set loop (before), lockstep.Loop (after),
rclpy.executors.SingleThreadedExecutor and a bare rclpy.experimental.EventsExecutor (only the
driver differs). "transport only" runs the same node code (and the same naive loops) with the
components replaced by stand-ins that do no physics: the message passing alone. "floor" is a
minimal wait-set loop with no node code (what rclpy and Fast DDS alone cost on this machine at
this moment).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "bench_six_vehicles.yaml"
sys.path.insert(0, str(ROOT))


def one_vehicle_scenario(tmp):
    """bench_six_vehicles with a one-car train (same bridge, dt and speed; the run is shorter, so the
    step count is fixed by extra_time to match the six-car run)."""
    import yaml
    from bridge_sim.ros.bridge_node import Case
    six = Case(str(SCENARIO))
    train = yaml.safe_load((ROOT / "config" / "trains" / "bench_six_cars.yaml").read_text())
    train["consist"][0]["count"] = 1
    (tmp / "one_car.yaml").write_text(yaml.safe_dump(train))
    sc = yaml.safe_load(SCENARIO.read_text())
    sc["bridge"] = str(ROOT / "config" / "bridges" / "test_warren.yaml")
    sc["trains"][0]["train"] = str(tmp / "one_car.yaml")
    path = tmp / "bench_one_vehicle.yaml"
    path.write_text(yaml.safe_dump(sc))
    one = Case(str(path))
    sc.setdefault("solver", {})["extra_time"] = f"{(six.n_steps - one.n_steps) * one.setup.dt} s"
    path.write_text(yaml.safe_dump(sc))
    return path


# ---------------------------------------------------------------- no physics (transport only)
class NullBridge:
    """Stands in for coupling.BridgeComponent: the same interface, no physics (transport-only rows)."""

    def __init__(self, case):
        s = case.setup
        self.layout, self.dt, self.speeds = s.layout, s.dt, s.speeds
        self.nw, self.displacement = s.layout.n_wheels, np.zeros((1, s.model.n))
        self._kin = tuple(np.zeros((1, self.nw)) for _ in range(3))

    def positions(self, n):
        return self.layout.positions(n * self.dt, self.speeds)

    def kinematics(self):
        return self._kin

    def step(self, forces):
        pass


class NullVehicle:
    """Stands in for vehicles.VehicleComponent: static forces, no physics."""

    def __init__(self, case, v):
        nw = case.wheel_counts[v]
        self.contact_force = np.full((1, nw), 1.0e5)
        self.tensile_steps = np.zeros((1, nw), np.int64)
        self.tensile_total = 0
        self.layout, self.speeds = case.setup.layout.subset([v]), case.setup.speeds
        self._body = tuple(np.zeros((1, 1, 3)) for _ in range(3))

    def start(self, kin):
        pass

    def step(self, kin):
        return self.contact_force

    def contact_forces(self, kin):
        return self.contact_force

    def contact_forces_and_step(self, kin):
        return self.contact_force, self.contact_force

    def body_state(self):
        return self._body


def _loop(driver, context, node):
    """The loop a node process runs on: lockstep.Loop (after) or the wait-set loop (before)."""
    if driver == "waitset":
        from waitset_loop import WaitSetLoop
        return WaitSetLoop(context, [node])
    from bridge_sim.ros import lockstep
    return lockstep.Loop(context, [node])


def node_process(kind, scenario, v=None, driver="loop", physics=True):
    """A bridge_sim node process on the loop ``driver`` names; without physics its component is
    replaced by a Null*. The node code runs as is."""
    import rclpy

    from bridge_sim.ros.bridge_node import BridgeNode
    from bridge_sim.ros.vehicle_node import VehicleNode
    args = ["--ros-args", "-p", f"scenario:={scenario}"]
    if kind == "bridge":
        args += ["-p", "wait_for_monitor:=false", "-p", "wait_for_recorder:=false"]
    else:
        args += ["-p", f"vehicle_index:={v}", "-p", "state_subscribers:=0", "-p", "wait_for_recorder:=false"]
    rclpy.init(args=args)
    node = BridgeNode() if kind == "bridge" else VehicleNode(vehicle_index=v)
    if not physics:
        node.component = NullBridge(node.case) if kind == "bridge" else NullVehicle(node.case, v)
    loop = _loop(driver, node.context, node)
    node.run(loop)
    loop.close()
    if kind == "bridge":              # the lockstep loop only (start-up and discovery excluded), as the other rows
        print(f"RESULT {node.step} {node.wall_times[1]} {node.cpu_per_step}", flush=True)
    node.destroy_node()
    rclpy.shutdown()


def run_processes(bridge_argv, vehicle_argvs, vehicle_cpu, vehicle_stream="stdout"):
    """Start the vehicle processes, then run the bridge process to its end, on a leased domain.
    The bridge prints `RESULT steps seconds cpu_us_per_step`; each vehicle prints its CPU per step,
    matched by the regex `vehicle_cpu` on `vehicle_stream`. Returns (steps/s, bridge CPU, mean
    vehicle CPU, all processes' CPU), CPU in µs per step."""
    from bridge_sim.ros import launcher
    out_of = 0 if vehicle_stream == "stdout" else 1
    pipes = ({"stdout": subprocess.PIPE, "stderr": subprocess.DEVNULL} if out_of == 0 else
             {"stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE})
    with launcher.DomainLease() as lease:
        env = launcher.ros_env(lease.domain_id)
        procs = [subprocess.Popen(a, env=env, start_new_session=True, text=True, **pipes) for a in vehicle_argvs]
        try:
            r = subprocess.run(bridge_argv, env=env, capture_output=True, text=True, timeout=900,
                               start_new_session=True)
            m = re.search(r"RESULT (\d+) ([0-9.e+-]+) ([0-9.e+-]+)", r.stdout)
            if m is None:
                for p in procs:
                    if p.poll() is None:
                        os.killpg(p.pid, 9)
                errs = "\n".join((p.communicate(timeout=20)[out_of] or "")[-800:] for p in procs)
                raise RuntimeError(f"the bridge process failed: {r.stderr[-800:]}\nvehicles: {errs}")
            cpu_v = [float(re.search(vehicle_cpu, p.communicate(timeout=20)[out_of]).group(1)) for p in procs]
        finally:
            for p in procs:
                if p.poll() is None:
                    os.killpg(p.pid, 9)
    steps, secs, cpu_b = int(m.group(1)), float(m.group(2)), float(m.group(3))
    return steps / secs, cpu_b, float(np.mean(cpu_v)), cpu_b + sum(cpu_v)


def node_run(scenario, driver, physics=True):
    """The bridge and vehicle node processes of ``scenario``, started here on the loop ``driver``."""
    from bridge_sim.case import Case
    me = [sys.executable, __file__]
    flag = [] if physics else ["--no-physics"]
    V = len(Case(str(scenario)).vehicle_ids)
    return run_processes(me + ["node-bridge", str(scenario), driver] + flag,
                         [me + ["node-vehicle", str(scenario), str(v), driver] + flag for v in range(V)],
                         r"cpu (\d+) us/step", vehicle_stream="stderr")


# ---------------------------------------------------------------- the floor: a minimal wait-set loop
def _matched(pub, sub, n):
    """Wait until n peers match both ways, let discovery settle; then (wall, CPU) start times."""
    while pub.get_subscription_count() < n or sub.get_publisher_count() < n:
        time.sleep(0.05)
    time.sleep(0.5)
    return time.perf_counter(), time.process_time()


def minimal(role, n_vehicles, steps, index=0):
    """No node code at all: Float64MultiArray on one broadcast and one shared topic, a raw wait set
    and take_message (the fastest set-up measured in docs/ros.md): what rclpy + Fast DDS cost here."""
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from std_msgs.msg import Float64MultiArray
    q = _naive_qos()
    rclpy.init()
    ctx = rclpy.get_default_context()
    node = rclpy.create_node(f"minimal_{role}{index}")
    mine, theirs = ("k", "f") if role == "bridge" else ("f", "k")
    pub = node.create_publisher(Float64MultiArray, mine, q)
    sub = node.create_subscription(Float64MultiArray, theirs, lambda m: None, q)
    ws = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, ctx.handle)

    def take():
        for _ in range(12):
            ws.clear_entities()
            ws.add_subscription(sub.handle)
            ws.wait(int(5e9))
            got = 0
            while sub.handle.take_message(sub.msg_type, False) is not None:
                got += 1
            if got:
                return got
        print(f"MINIMAL_STUCK {role} {index}: nothing for 60 s at step {done[0]}", file=sys.stderr, flush=True)
        sys.exit(1)
    msg = Float64MultiArray(data=[0.0] * (49 if role == "bridge" else 9))
    done = [0]
    if role == "bridge":
        t0, c0 = _matched(pub, sub, n_vehicles)
        for _ in range(steps):
            pub.publish(msg)
            got = 0
            while got < n_vehicles:
                got += take()
            done[0] += 1
        secs = time.perf_counter() - t0
        print(f"RESULT {steps} {secs} {1e6 * (time.process_time() - c0) / steps}", flush=True)
    else:
        while pub.get_subscription_count() < 1:    # a volatile writer reaches only readers it has matched
            time.sleep(0.05)
        c0 = None
        for _ in range(steps):
            take()
            c0 = c0 or time.process_time()
            pub.publish(msg)
        print(f"MINIMAL_VEHICLE {1e6 * (time.process_time() - c0) / steps}", flush=True)
        from rclpy.duration import Duration
        pub.wait_for_all_acked(Duration(seconds=10))   # the last forces must get there before exit
    rclpy.shutdown()


def minimal_run(n_vehicles, steps):
    me = [sys.executable, __file__]
    return run_processes(me + ["minimal-bridge", str(n_vehicles), str(steps)],
                         [me + ["minimal-vehicle", str(n_vehicles), str(steps), str(v)] for v in range(n_vehicles)],
                         r"MINIMAL_VEHICLE ([0-9.e+-]+)")


# ---------------------------------------------------------------- executors: the same raw messages, four drivers
DRIVERS = {"waitset": "wait-set loop (before: bench/waitset_loop.py)", "loop": "lockstep.Loop (after: EventsExecutor)",
           "single": "SingleThreadedExecutor", "events": "bare EventsExecutor"}


def executor_loop(role, driver, wheel_counts, steps, index=0):
    """One node per process exchanging the bridge_sim lockstep messages as raw CDR (the exact buffers
    the nodes send: WheelKinematics of every wheel out, one WheelContactForces per vehicle back, on
    the lockstep QoS), with no physics, driven by ``driver``: the wait-set loop of before
    (bench/waitset_loop.py), lockstep.Loop, rclpy.executors.SingleThreadedExecutor, or a bare
    rclpy.experimental.EventsExecutor; the two loops through spin_until (as the nodes drive them),
    the executors through spin_once. Only the driver differs between the rows."""
    import struct

    import rclpy
    from rclpy.duration import Duration

    from bridge_sim.ros import lockstep, messages, topics
    from bridge_sim_msgs.msg import WheelContactForces, WheelKinematics
    rclpy.init()
    ctx = rclpy.get_default_context()
    node = rclpy.create_node(f"exec_{role}{index}", start_parameter_services=False)
    V, dt, q = len(wheel_counts), 0.002, topics.lockstep_qos()
    ids = [f"car_{v + 1}" for v in range(V)]
    kin = messages.KinematicsOut(ids, wheel_counts, dt)
    zeros = np.zeros(int(sum(wheel_counts)))
    step_at = {}
    state = {"got": 0, "n": -1, "c0": None}
    if role == "bridge":
        pub = node.create_publisher(WheelKinematics, topics.WHEEL_KINEMATICS, q)

        def on_msg(buf):
            state["got"] += 1
        sub = node.create_subscription(WheelContactForces, topics.CONTACT_FORCES, on_msg, q, raw=True)
    else:
        out = messages.ForcesOut(ids[index], index, wheel_counts[index], dt)
        force = np.zeros(wheel_counts[index])
        pub = node.create_publisher(WheelContactForces, topics.CONTACT_FORCES, q)
        step_at["kin"] = kin.offsets["step"][0]

        def on_msg(buf):
            n = struct.unpack_from("<Q", buf, step_at["kin"])[0]
            state["c0"] = state["c0"] or time.process_time()
            state["n"] = n
            send(out.fill(n, force, 0))
        sub = node.create_subscription(WheelKinematics, topics.WHEEL_KINEMATICS, on_msg, q, raw=True)
    send = lockstep.raw_publisher_fn(pub)
    if driver in ("waitset", "loop"):       # as the nodes use it: spin_until the step is answered
        loop = _loop(driver, ctx, node)
        spin = None
    else:
        if driver == "single":
            from rclpy.executors import SingleThreadedExecutor as Executor
        else:
            from rclpy.experimental import EventsExecutor as Executor
        ex = Executor(context=ctx)
        ex.add_node(node)
        spin = lambda: ex.spin_once(timeout_sec=5.0)  # noqa: E731
    if role == "bridge":
        t0, c0 = _matched(pub, sub, V)
        for n in range(steps):
            state["got"] = 0
            send(kin.fill(n, zeros, zeros, zeros, zeros))
            deadline = time.monotonic() + 60
            if spin is None:
                loop.spin_until(lambda: state["got"] >= V, timeout=60)
            while state["got"] < V:
                if spin is not None:
                    spin()
                if time.monotonic() > deadline:
                    print(f"EXEC_STUCK bridge at step {n}", file=sys.stderr, flush=True)
                    sys.exit(1)
        secs = time.perf_counter() - t0
        print(f"RESULT {steps} {secs} {1e6 * (time.process_time() - c0) / steps}", flush=True)
    else:
        while pub.get_subscription_count() < 1:      # a volatile writer reaches only readers it has matched
            time.sleep(0.05)
        if spin is None:
            loop.spin_until(lambda: state["n"] >= steps - 1)
        while state["n"] < steps - 1:
            spin()
        print(f"EXEC_VEHICLE {1e6 * (time.process_time() - state['c0']) / steps}", flush=True)
        pub.wait_for_all_acked(Duration(seconds=10))
    rclpy.shutdown()


def executor_run(driver, wheel_counts, steps):
    me = [sys.executable, __file__]
    wc = ",".join(str(c) for c in wheel_counts)
    return run_processes(me + ["exec-bridge", driver, wc, str(steps)],
                         [me + ["exec-vehicle", driver, wc, str(steps), str(v)] for v in range(len(wheel_counts))],
                         r"EXEC_VEHICLE ([0-9.e+-]+)")


# ---------------------------------------------------------------- bridge_sim node system
def bridge_sim_run(scenario, composed, out):
    from bridge_sim.ros import launcher
    opts = dict(monitor=False, recorder=False, collect=False, match_timeout=60.0, step_timeout=20.0)
    if composed:
        run = launcher.run_system(str(scenario), "", "", out, composed=True, timeout=900, write=False, **opts)
        steps, secs = run.lockstep
    else:
        system = launcher.RosSystem(str(scenario), "", "", out, **opts)
        try:
            system.start()
            system.wait(900)
            log = system.log_text("bridge")
        finally:
            system.close()
        m = re.search(r"; (\d+) steps in ([0-9.]+) s .*cpu (\d+) us/step", log)
        steps, secs, cpu_b = int(m.group(1)), float(m.group(2)), float(m.group(3))
        cpu_v = [float(re.search(r"cpu (\d+) us/step", system.log_text(n)).group(1))
                 for n in system.procs if n.startswith("vehicle_")]
        return steps / secs, cpu_b, float(np.mean(cpu_v)), cpu_b + sum(cpu_v)
    return steps / secs, None, None, run.cpu_per_step


def composed_before(scenario, out):
    """(3) on the wait-set loop of before: run_composed with lockstep.Loop patched for this run."""
    from waitset_loop import WaitSetLoop

    from bridge_sim.ros import lockstep
    real, lockstep.Loop = lockstep.Loop, WaitSetLoop
    try:
        return bridge_sim_run(scenario, True, out)
    finally:
        lockstep.Loop = real


# ---------------------------------------------------------------- naive baseline
def _naive_qos():
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def naive_bridge(scenario, physics=True):
    import rclpy
    from std_msgs.msg import Float64MultiArray

    from bridge_sim import coupling
    from bridge_sim.ros.bridge_node import Case
    rclpy.init()
    case = Case(scenario)
    s = case.setup
    bridge = (coupling.BridgeComponent(s.model, s.layout, case.scenario.solver.integrator, s.dt, s.speeds, s.fleet.Mu)
              if physics else NullBridge(case))
    node = rclpy.create_node("naive_bridge")
    V = len(case.vehicle_ids)
    pubs = [node.create_publisher(Float64MultiArray, f"kin_{v}", _naive_qos()) for v in range(V)]
    got = {}
    forces = np.zeros((1, s.layout.n_wheels))

    def on_force(v):
        def cb(msg):
            got[v] = msg.data
        return cb
    subs = [node.create_subscription(Float64MultiArray, f"force_{v}", on_force(v), _naive_qos()) for v in range(V)]
    while not all(p.get_subscription_count() >= 1 for p in pubs) or not all(sb.get_publisher_count() >= 1 for sb in subs):
        time.sleep(0.05)
    time.sleep(0.5)
    t0, c0 = time.perf_counter(), time.process_time()
    for n in range(case.n_steps):
        w, wd, wdd = bridge.kinematics()
        for v, p in enumerate(pubs):
            sl = case.wheels[v]
            p.publish(Float64MultiArray(data=[float(n), *w[0, sl], *wd[0, sl], *wdd[0, sl]]))
        got.clear()
        while len(got) < V:
            rclpy.spin_once(node, timeout_sec=5.0)
        for v in range(V):
            forces[0, case.wheels[v]] = np.asarray(got[v])
        bridge.step(forces)
    secs = time.perf_counter() - t0
    cpu = time.process_time() - c0
    for p in pubs:           # tell the vehicles to stop
        p.publish(Float64MultiArray(data=[-1.0]))
    time.sleep(0.3)
    print(f"RESULT {case.n_steps} {secs} {1e6 * cpu / case.n_steps}")
    rclpy.shutdown()


def naive_vehicle(scenario, v, physics=True):
    import rclpy
    from std_msgs.msg import Float64MultiArray

    from bridge_sim.ros.bridge_node import Case
    rclpy.init()
    case = Case(scenario)
    comp = case.vehicle_component([v]) if physics else NullVehicle(case, v)
    node = rclpy.create_node(f"naive_vehicle_{v}")
    pub = node.create_publisher(Float64MultiArray, f"force_{v}", _naive_qos())
    nw = case.wheel_counts[v]
    state = {"n": 0, "done": False}

    def on_kin(msg):
        d = np.asarray(msg.data)
        if d[0] < 0:
            state["done"] = True
            return
        kin = (d[None, 1:1 + nw], d[None, 1 + nw:1 + 2 * nw], d[None, 1 + 2 * nw:])
        if state["n"] == 0:
            state["c0"] = time.process_time()
            comp.start(kin)
        else:
            comp.contact_forces(kin)
        pub.publish(Float64MultiArray(data=list(comp.step(kin)[0])))
        state["n"] += 1
    node.create_subscription(Float64MultiArray, f"kin_{v}", on_kin, _naive_qos())
    while pub.get_subscription_count() < 1:        # a volatile writer reaches only readers it has matched
        time.sleep(0.05)
    while not state["done"]:
        rclpy.spin_once(node, timeout_sec=1.0)
    print(f"NAIVE_VEHICLE {1e6 * (time.process_time() - state['c0']) / state['n']}", flush=True)
    rclpy.shutdown()


def naive_run(scenario, physics=True):
    from bridge_sim.ros.bridge_node import Case
    me = [sys.executable, __file__]
    flag = [] if physics else ["--no-physics"]
    V = len(Case(str(scenario)).vehicle_ids)
    return run_processes(me + ["naive-bridge", str(scenario)] + flag,
                         [me + ["naive-vehicle", str(scenario), str(v)] + flag for v in range(V)],
                         r"NAIVE_VEHICLE ([0-9.e+-]+)")


def physics_only(scenario):
    from bridge_sim import coupling
    from bridge_sim.ros.bridge_node import Case
    case = Case(str(scenario))
    s = case.setup
    bridge = coupling.BridgeComponent(s.model, s.layout, case.scenario.solver.integrator, s.dt, s.speeds, s.fleet.Mu)
    comps = [case.vehicle_component([v]) for v in range(len(case.vehicle_ids))]
    kin = bridge.kinematics()
    for c, sl in zip(comps, case.wheels):
        c.start(tuple(k[:, sl] for k in kin))
    t0 = time.perf_counter()
    for n in range(case.n_steps):
        f = np.concatenate([c.step(tuple(k[:, sl] for k in kin)) for c, sl in zip(comps, case.wheels)], axis=1)
        bridge.step(f)
        kin = bridge.kinematics()
        for c, sl in zip(comps, case.wheels):
            c.contact_forces(tuple(k[:, sl] for k in kin))
    secs = time.perf_counter() - t0
    return case.n_steps / secs, None, None, 1e6 * secs / case.n_steps


def _median(xs):
    xs = sorted(xs)
    k = len(xs) // 2
    return xs[k] if len(xs) % 2 else 0.5 * (xs[k - 1] + xs[k])


def _print_row(label, result):
    cpu = "  ".join("    -" if c is None else f"{c:5.0f}" for c in result[1:])
    print(f"{label:82s} {result[0]:8.0f}   {cpu}", flush=True)


def _run_pair(before_fn, after_fn, pairs):
    """``pairs`` runs of each, interleaved (before, after, after, before, ...), so that a drift of
    the machine's speed during the run falls on both alike. Returns (before runs, after runs)."""
    runs = {"before": [], "after": []}
    for i in range(pairs):
        order = (("before", before_fn), ("after", after_fn))
        for name, fn in (order if i % 2 == 0 else order[::-1]):
            runs[name].append(fn())
    return runs["before"], runs["after"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs of a row that is not a before/after pair (the best is printed)")
    ap.add_argument("--pairs", type=int, default=5,
                    help="interleaved runs of each before/after pair (the median of each side is printed, and the "
                         "median and range of the K paired ratios)")
    ap.add_argument("--only", help="run only the rows whose label matches this regular expression")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        one, six = one_vehicle_scenario(tmp), SCENARIO
        from bridge_sim.ros.bridge_node import Case
        case6 = Case(str(six))
        steps, wc6 = case6.n_steps, [int(c) for c in case6.wheel_counts]
        print(f"scenario {six.name}: {steps} steps per run; {os.cpu_count()} cores; "
              f"load average {os.getloadavg()[0]:.2f} at start; before/after pairs: {args.pairs} interleaved runs each, "
              f"medians printed")
        print(f"{'':82s} {'steps/s':>8s}   cpu us/step: bridge, per vehicle, all processes")
        vs = lambda k: f"{k} vehicle{'s' * (k > 1)}"  # noqa: E731
        before = "    before: the same nodes on the wait-set loop"
        after = "    after: the same nodes started the same way (lockstep.Loop)"
        fns, order = {}, []
        for label, fn in [
            ("physics only, 1 vehicle (no messages)", lambda: physics_only(one)),
            ("physics only, 6 vehicles (no messages)", lambda: physics_only(six)),
            ("(1) bridge_sim, 1 vehicle process", lambda: bridge_sim_run(one, False, tmp / "o1")),
            ("    naive spin_once baseline, 1 vehicle process", lambda: naive_run(one)),
            (f"{before}, 1 vehicle process", lambda: node_run(one, "waitset")),
            (f"{after}, 1 vehicle process", lambda: node_run(one, "loop")),
            ("(2) bridge_sim, 6 vehicle processes", lambda: bridge_sim_run(six, False, tmp / "o6")),
            ("    naive spin_once baseline, 6 vehicle processes", lambda: naive_run(six)),
            (f"{before}, 6 vehicle processes", lambda: node_run(six, "waitset")),
            (f"{after}, 6 vehicle processes", lambda: node_run(six, "loop")),
            ("(3) bridge_sim, 6 vehicles composed (1 process)", lambda: bridge_sim_run(six, True, tmp / "c6")),
            (f"{before}, 6 vehicles composed", lambda: composed_before(six, tmp / "b6")),
            ("    transport only: naive baseline, 1 vehicle", lambda: naive_run(one, physics=False)),
            ("    transport only: nodes on the wait-set loop (before), 1", lambda: node_run(one, "waitset", False)),
            ("transport only: bridge_sim nodes, 1 vehicle process", lambda: node_run(one, "loop", physics=False)),
            ("    transport only: naive baseline, 6 vehicles", lambda: naive_run(six, physics=False)),
            ("    transport only: nodes on the wait-set loop (before), 6", lambda: node_run(six, "waitset", False)),
            ("transport only: bridge_sim nodes, 6 vehicle processes", lambda: node_run(six, "loop", physics=False)),
            ("floor: minimal wait-set loop, no node code, 1 vehicle", lambda: minimal_run(1, steps)),
            ("floor: minimal wait-set loop, no node code, 6 vehicles", lambda: minimal_run(6, steps)),
        ] + [(f"raw lockstep messages, {label}, {vs(k)}", lambda d=d, k=k: executor_run(d, wc6[:k], steps))
             for k in (1, 6) for d, label in DRIVERS.items()]:
            if args.only and not re.search(args.only, label):
                continue
            fns[label] = fn
            order.append(label)
        pairs = [(f"{after}, 1 vehicle process", f"{before}, 1 vehicle process"),
                 (f"{after}, 6 vehicle processes", f"{before}, 6 vehicle processes"),
                 ("(3) bridge_sim, 6 vehicles composed (1 process)", f"{before}, 6 vehicles composed"),
                 ("transport only: bridge_sim nodes, 1 vehicle process",
                  "    transport only: nodes on the wait-set loop (before), 1"),
                 ("transport only: bridge_sim nodes, 6 vehicle processes",
                  "    transport only: nodes on the wait-set loop (before), 6")]
        pairs += [(f"raw lockstep messages, {DRIVERS[d]}, {vs(k)}", f"raw lockstep messages, {DRIVERS['waitset']}, {vs(k)}")
                  for k in (1, 6) for d in ("loop", "single", "events")]
        # A row is run with its before row, interleaved, when both are selected (the raw wait-set row
        # is the before of three: it is run with the lockstep.Loop one).
        pair_of = {}
        for new, base in pairs:
            if new in fns and base in fns and base not in pair_of:
                pair_of[base] = pair_of[new] = (new, base)
        r, paired, done = {}, {}, set()
        for label in order:
            if label in done:
                continue
            try:
                if label in pair_of:
                    new, base = pair_of[label]
                    b, a = _run_pair(fns[base], fns[new], args.pairs)
                    for lab, runs in ((base, b), (new, a)):
                        med = [_median([x[c] for x in runs]) if runs[0][c] is not None else None for c in range(4)]
                        r[lab] = med[0]
                        _print_row(lab, med)
                        done.add(lab)
                    paired[new] = [x[0] / y[0] for x, y in zip(a, b)]
                    continue
                best = max((fns[label]() for _ in range(args.repeat)), key=lambda x: x[0])
            except Exception as e:          # one failed row must not lose the others
                print(f"{label:82s}   failed: {type(e).__name__}: {str(e)[-300:]}", flush=True)
                r[label] = float("nan")
                continue
            r[label] = best[0]
            _print_row(label, best)
        ratio = lambda a, b: r.get(a, float("nan")) / r.get(b, float("nan"))  # noqa: E731
        if not args.only:
            print(f"\nratio to the naive baseline, coupled: 1 vehicle "
                  f"{ratio('(1) bridge_sim, 1 vehicle process', '    naive spin_once baseline, 1 vehicle process'):.2f}x, "
                  f"6 vehicles {ratio('(2) bridge_sim, 6 vehicle processes', '    naive spin_once baseline, 6 vehicle processes'):.2f}x; "
                  f"transport only: 1 vehicle "
                  f"{ratio('transport only: bridge_sim nodes, 1 vehicle process', '    transport only: naive baseline, 1 vehicle'):.2f}x, "
                  f"6 vehicles "
                  f"{ratio('transport only: bridge_sim nodes, 6 vehicle processes', '    transport only: naive baseline, 6 vehicles'):.2f}x")
        print("\nsteps/s against the wait-set loop of before (same run; paired: the median and range of the "
              "interleaved runs' ratios):")
        for new, base in pairs:
            if new in paired:
                q = sorted(paired[new])
                print(f"  {new.strip()}: {_median(q):.2f}x (pairs {q[0]:.2f}-{q[-1]:.2f}, n={len(q)})")
            elif new in r and base in r:
                print(f"  {new.strip()}: {ratio(new, base):.2f}x (medians)")
        print(f"load average {os.getloadavg()[0]:.2f} at the end (other work on the machine slows every figure)")


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    phys = "--no-physics" not in sys.argv
    if cmd == "naive-bridge":
        naive_bridge(sys.argv[2], phys)
    elif cmd == "naive-vehicle":
        naive_vehicle(sys.argv[2], int(sys.argv[3]), phys)
    elif cmd in ("minimal-bridge", "minimal-vehicle"):
        minimal(cmd.split("-")[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]) if len(sys.argv) > 4 else 0)
    elif cmd in ("exec-bridge", "exec-vehicle"):
        executor_loop(cmd.split("-")[1], sys.argv[2], [int(c) for c in sys.argv[3].split(",")], int(sys.argv[4]),
                      int(sys.argv[5]) if len(sys.argv) > 5 else 0)
    elif cmd == "node-bridge":
        node_process("bridge", sys.argv[2], driver=sys.argv[3], physics=phys)
    elif cmd == "node-vehicle":
        node_process("vehicle", sys.argv[2], int(sys.argv[3]), driver=sys.argv[4], physics=phys)
    else:
        main()
