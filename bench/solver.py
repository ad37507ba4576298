"""Solver benchmark (issue 2): coupled run-steps per second for the Priest River scenario with
four rigid-body vehicles, beside OpenSeesPy running the same truss under moving constant forces
(Newmark, same dt and step count), measured in the same run. Also the memory of a 100-vehicle
train crossing at 70 mph. Not a test: figures are printed, never asserted.

    .venv/bin/python bench/solver.py [--scenario config/scenarios/priest_river.yaml] [--quick]
"""
import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bridge_sim import analysis, coupling  # noqa: E402
from bridge_sim.config import load_scenario  # noqa: E402
from bridge_sim.units import quantity  # noqa: E402


def time_engine(scenario, speeds, coupling_mode, both_ics=False):
    """Run-steps/s of one integration batch: the speeds (with the scenario's last initial condition,
    or with each of its initial conditions when both_ics) integrated together."""
    scenario.solver.coupling = coupling_mode
    scenario.outputs.history = False
    ics = scenario.initial_conditions if both_ics else scenario.initial_conditions[-1:]
    cases = [(v, ic) for ic in ics for v in speeds]
    speeds = [v for v, _ in cases]
    case = coupling.setup(scenario, speeds)
    t0 = time.perf_counter()
    results = analysis.simulate(scenario, speeds, [f"{v:.3f}" for v in speeds], [ic for _, ic in cases])
    wall = time.perf_counter() - t0
    steps = sum(r.n_steps for r in results)
    return steps / wall, wall, steps, case.dt, int(case.n_steps.max())


def time_opensees(scenario, speed, dt, n_steps):
    from opensees_peer import run_moving_forces
    from peer_model import near_plane_axle_loads, near_plane_truss
    xy, members, supports, deck, mass, _ = near_plane_truss(scenario)
    loads, front = near_plane_axle_loads(scenario)
    res = run_moving_forces(xy, members, supports, deck, mass, loads, speed, dt, n_steps, x_start=front)
    return res["steps_per_s"], res["wall_s"]


def memory_run(vehicles, speed_mph):
    """Peak RSS of a child process running an n-vehicle train at the given speed."""
    code = f"""
import resource, sys, tempfile, yaml, os
from pathlib import Path
from bridge_sim.config import load_scenario
from bridge_sim import analysis
src = Path({str(HERE.parent / 'config')!r})
tmp = Path(tempfile.mkdtemp())
for d in ('bridges', 'trains', 'scenarios'):
    (tmp / d).mkdir()
sc = yaml.safe_load(open(src / 'scenarios' / sys.argv[1]))
(tmp / 'bridges' / (sc['bridge'] + '.yaml')).write_text((src / 'bridges' / (sc['bridge'] + '.yaml')).read_text())
tr = yaml.safe_load(open(src / 'trains' / (sc['trains'][0]['train'] + '.yaml')))
types = list(tr['vehicle_types'])
tr['consist'] = [{{'vehicle': types[i % len(types)], 'gap_after': '6 ft'}} for i in range({vehicles})]
(tmp / 'trains' / 'long.yaml').write_text(yaml.safe_dump(tr))
sc['trains'][0]['train'] = 'long'
sc['speeds'] = ['{speed_mph} mph']
sc['initial_conditions'] = [{{'name': 'bounce_roll', 'bounce': '0.5 in', 'roll': '0.04 rad'}}]
sc.setdefault('outputs', {{}})['history'] = True
(tmp / 'scenarios' / 's.yaml').write_text(yaml.safe_dump(sc))
s = load_scenario(tmp / 'scenarios' / 's.yaml')
r = analysis.simulate(s)[0]
print(r.n_steps, len(s.traffic[0].train.vehicles), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code, SCENARIO.name], capture_output=True, text=True, check=True)
    n_steps, nv, rss_kb = map(int, out.stdout.split())
    return n_steps, nv, rss_kb / 1024.0, time.perf_counter() - t0


def main():
    global SCENARIO
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default=str(HERE.parent / "config/scenarios/priest_river.yaml"))
    p.add_argument("--quick", action="store_true", help="skip the 100-vehicle memory run")
    args = p.parse_args()
    SCENARIO = Path(args.scenario)
    sc = load_scenario(SCENARIO)
    v50 = quantity("50 mph", "speed")
    print(f"scenario: {sc.name}; bridge {sc.bridge.name}; {len(sc.traffic[0].train.vehicles)} vehicles "
          f"({', '.join(sorted({v.model for v in sc.traffic[0].train.vehicles}))}); cores: {os.cpu_count()}")
    # warm-up (numba compiles the contact kernels once and caches them)
    time_engine(load_scenario(SCENARIO), [v50], "partitioned")
    rows = []
    for label, speeds, mode in (("bridge_sim partitioned, 1 speed", [v50], "partitioned"),
                                ("bridge_sim partitioned, 5 speeds batched (30-70 mph)",
                                 [quantity(f"{m} mph", "speed") for m in (30, 40, 50, 60, 70)], "partitioned"),
                                ("bridge_sim partitioned, 61 speeds batched (20-80 mph)",
                                 [quantity(f"{m} mph", "speed") for m in range(20, 81)], "partitioned"),
                                ("bridge_sim partitioned, 61 speeds x 2 initial conditions batched",
                                 [quantity(f"{m} mph", "speed") for m in range(20, 81)], "partitioned2"),
                                ("bridge_sim monolithic (eq. 6), 1 speed", [v50], "monolithic")):
        rate, wall, steps, dt, n = time_engine(load_scenario(SCENARIO), speeds, mode.rstrip("2"), mode.endswith("2"))
        rows.append((label, rate, wall, steps))
        if label.endswith("1 speed") and mode == "partitioned":
            dt50, n50 = dt, n
    os_rate, os_wall = time_opensees(sc, v50, dt50, n50)
    print(f"\ndt = {dt50 * 1e3:.4f} ms, {n50} steps at 50 mph\n")
    print(f"{'set-up':58s} {'run-steps/s':>12s} {'wall [s]':>9s} {'x OpenSees':>10s}")
    for label, rate, wall, steps in rows:
        print(f"{label:58s} {rate:12.0f} {wall:9.2f} {rate / os_rate:10.2f}")
    print(f"{'OpenSeesPy 3.7.1, near truss, moving forces, Newmark':58s} {os_rate:12.0f} {os_wall:9.2f} {1.0:10.2f}")
    if not args.quick:
        n_steps, nv, rss, wall = memory_run(100, 70)
        print(f"\n100-vehicle train at 70 mph: {nv} vehicles, {n_steps} steps, peak RSS {rss:.0f} MiB, {wall:.1f} s")


if __name__ == "__main__":
    main()
