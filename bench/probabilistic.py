"""Scale benchmark of the probabilistic sweep (issue 11): Priest River under FRA class 4, 61 speeds
× 200 realisations (12,200 cases, about 10^8 case-steps), run through `montecarlo.run` on the local
process pool and on a `distributed.LocalCluster` of 2 workers, beside the deterministic engine's
case-steps/s measured in the same run (the 61 speeds as one batch, no irregularity). Also checks that
both runs gave the same samples, bitwise. Wall and CPU times are printed (CPU: the workers' own, so a
loaded machine still shows what the cores did), and, for a slice (--realisations N < 200), the time of
the whole scale case projected from its case-steps at the slice's rates. Not a test: figures are
printed, never asserted.

    .venv/bin/python bench/probabilistic.py [--realisations 200] [--workers 2] [--skip-dask] [--out DIR]

With --out the local run's probabilistic report is written there (as `bridge-sim sweep` writes it).
"""
import argparse
import dataclasses
import os
import pickle
import resource
import time
from pathlib import Path

import numpy as np

from bridge_sim import analysis, montecarlo, probreport, report
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_scenario

HERE = Path(__file__).resolve().parent
SCENARIO = HERE.parent / "config/scenarios/priest_river_fra4.yaml"


def with_speeds(path, speeds, out):
    """A copy of the scenario at other speeds, its bridge and train named by absolute path."""
    import tempfile
    import yaml
    from bridge_sim.config import resolve
    data = yaml.safe_load(path.read_text())
    data["speeds"] = speeds
    data["bridge"] = str(resolve(data["bridge"], "bridges", path, "bridge"))
    for tr in data["trains"]:
        tr["train"] = str(resolve(tr["train"], "trains", path, "train"))
    folder = Path(out) if out else Path(tempfile.mkdtemp())
    folder.mkdir(parents=True, exist_ok=True)
    copy = folder / f"{path.stem}_speeds.yaml"
    copy.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    return copy.resolve()


def deterministic_rate(path):
    """Case-steps/s of the deterministic engine: every speed of the scenario in one batch, smooth track."""
    sc = load_scenario(path)
    sc = dataclasses.replace(sc, tracks=[dataclasses.replace(t, irregularity=None) if hasattr(t, "irregularity") else t
                                         for t in sc.tracks])
    sc.outputs.history = False
    t0, c0 = time.perf_counter(), time.process_time()
    res = analysis.simulate(sc, sc.speeds, sc.speed_labels, sc.initial_conditions[0])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = sum(r.n_steps for r in res)
    return steps / wall, wall, steps, cpu


def children_cpu():
    """CPU seconds of this process's finished (reaped) children: the local pool's workers."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def cluster_cpu(address):
    """CPU seconds the Dask workers have used so far (their own processes)."""
    from distributed import Client
    with Client(address) as client:
        return sum(client.run(time.process_time).values())


def probabilistic_run(sc, path, msel, jsel, scheduler=None, **kw):
    """(entries, used, wall, case-steps, CPU s of the workers and this process)."""
    c0 = time.process_time() + (cluster_cpu(scheduler) if scheduler else children_cpu())
    t0 = time.perf_counter()
    entries, used = montecarlo.run(sc, str(path), msel, jsel, progress=False, scheduler=scheduler, **kw)
    wall = time.perf_counter() - t0
    cpu = time.process_time() + (cluster_cpu(scheduler) if scheduler else children_cpu()) - c0
    steps = sum(e["result"].n_steps for e in entries if "result" in e)
    return entries, used, wall, steps, cpu


def full_case_steps(entries, count):
    """Case-steps of every speed x initial condition at `count` realisations (a case's step count
    depends on its speed only, not on its realisation)."""
    per_case = {(e["realisation"][0], e["ic"], e["speed"]): e["result"].n_steps for e in entries if "result" in e}
    return count * sum(per_case.values())


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default=str(SCENARIO))
    p.add_argument("--realisations", type=int, help="override realisations.count (default: the scenario's); "
                   "fewer than the scenario's: a slice, from which the whole is projected")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--batch", type=int, help="cases per integration batch (default: the sweep's)")
    p.add_argument("--skip-dask", action="store_true")
    p.add_argument("--out", help="write the local run's probabilistic report here")
    p.add_argument("--speeds", help="run these speeds instead, e.g. '30 mph,40 mph' (a copy of the scenario "
                   "with them is written beside --out, or to a temporary folder)")
    args = p.parse_args()
    path = Path(args.scenario).resolve()
    if args.speeds:
        path = with_speeds(path, [v.strip() for v in args.speeds.split(",")], args.out)
    sc = load_scenario(path)
    spec = sc.realisations
    full_count = spec.count
    if args.realisations:
        spec.count = args.realisations
    spec.tolerance, spec.round = None, spec.count            # every realisation, one round: the scale asked
    model = BridgeModel(sc.bridge, condense=sc.solver.condense, damping=sc.damping)
    msel, jsel = report.designated(model, sc)
    n_cases = len(sc.speeds) * len(sc.initial_conditions) * spec.count * len(spec.models)
    print(f"scenario: {sc.name}; {len(sc.speeds)} speeds x {len(sc.initial_conditions)} initial condition(s) x "
          f"{spec.count} realisations x {len(spec.models)} model(s) = {n_cases} cases; cores: {os.cpu_count()}; "
          f"load average before: {os.getloadavg()[0]:.2f}")
    deterministic_rate(path)                                  # warm-up: numba caches, imports
    det_rate, det_wall, det_steps, det_cpu = deterministic_rate(path)
    print(f"deterministic engine, {len(sc.speeds)} speeds in one batch, one process: {det_steps} case-steps in "
          f"{det_wall:.1f} s = {det_rate:,.0f} case-steps/s (CPU {det_cpu:.1f} s: {det_steps / det_cpu:,.0f} "
          "case-steps per CPU-second)")

    rows = []
    entries, used, wall, steps, cpu = probabilistic_run(sc, path, msel, jsel, workers=args.workers,
                                                        batch_size=args.batch)
    rows.append((f"local process pool, {args.workers} workers", wall, steps, len(entries), cpu))
    print(f"local run: {len(entries)} cases, {steps} case-steps in {wall:.1f} s (CPU {cpu:.1f} s)", flush=True)
    local = montecarlo.gather(sc, entries)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "entries.pickle", "wb") as f:
            pickle.dump(entries, f)
        # the report the scenario's own rounds and tolerance give (seeds do not depend on rounds)
        sc_report = load_scenario(path)
        if args.realisations:
            sc_report.realisations.count = args.realisations
        used = {m: montecarlo.stop_count(sc_report, local, m, msel, jsel) for m in local.member}
        keep = [e for e in entries if e["realisation"][1] < used[e["realisation"][0]][0]]
        probreport.write(sc_report, keep, used, out, deterministic=probreport.level_track(sc_report, model))
        print(f"wrote the report to {out} ({', '.join(f'{sc.realisations.models[m].name}: {n} realisations, converged {c}' for m, (n, c) in used.items())})")
    if not args.skip_dask:
        from distributed import LocalCluster
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            d_entries, _, d_wall, d_steps, d_cpu = probabilistic_run(sc, path, msel, jsel,
                                                                     scheduler=cluster.scheduler_address,
                                                                     batch_size=args.batch)
        rows.append(("distributed.LocalCluster, 2 workers", d_wall, d_steps, len(d_entries), d_cpu))
        dask = montecarlo.gather(sc, d_entries)
        same = all(np.array_equal(local.member[m], dask.member[m], equal_nan=True)
                   and np.array_equal(local.joint[m], dask.joint[m], equal_nan=True) for m in local.member)
        print(f"local and LocalCluster samples bitwise equal: {same}")
    print(f"\n{'run':42s} {'cases':>6s} {'case-steps':>12s} {'wall [s]':>9s} {'case-steps/s':>13s} {'x 1-core engine':>15s} "
          f"{'CPU [s]':>8s} {'case-steps/CPU-s':>16s}")
    for label, wall, steps, n, cpu in rows:
        print(f"{label:42s} {n:6d} {steps:12d} {wall:9.1f} {steps / wall:13,.0f} {steps / wall / det_rate:15.2f} "
              f"{cpu:8.1f} {steps / cpu:16,.0f}")
    print(f"{'deterministic engine, 1 batch, 1 process':42s} {len(sc.speeds):6d} {det_steps:12d} {det_wall:9.1f} "
          f"{det_rate:13,.0f} {1.0:15.2f} {det_cpu:8.1f} {det_steps / det_cpu:16,.0f}")
    if spec.count < full_count:
        full = full_case_steps(entries, full_count)
        n_full = n_cases // spec.count * full_count
        print(f"\nprojected to the whole ({n_full} cases, {full_count} realisations, {full:,} case-steps):")
        for label, wall, steps, n, cpu in rows:
            print(f"  {label:42s} at this run's wall rate {full / (steps / wall) / 60:6.1f} min; on {args.workers} "
                  f"idle cores at its CPU rate {full / (steps / cpu) / args.workers / 60:6.1f} min")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
