"""Running the R-447 scenarios and their variants: every run goes through bridge_sim.sweep.sweep
(its process pool, batching and retries) into <out>/<run name>/, with entries.pkl for --reuse.

The scenarios are read by the `load` the entry point passes (bridge_sim.config.load_scenario): this
package receives specs, it parses no files of the engine's."""
import pickle
import shutil
import sys
import time
from pathlib import Path

import yaml

from ... import report, results
from ...bridge import BridgeModel
from ...sweep import sweep
from . import paths
from .ours import Ours
from .r447 import BRIDGES, ICS, REPORT_MEMBERS, TABLE7

SCENARIOS = {"priest_river": ("priest_river", "priest_river_fine"), "devils_river": ("devils_river", "devils_river_fine")}
HISTORY_ITEMS = {"priest_river": ("15", "4"), "devils_river": ("21", "5")}     # hanger, midspan node
# Numerical variants: name -> solver overrides.
VARIANTS = {
    "dt_0.5ms": {"dt": 0.0005},
    "cd_condensed": {"integrator": "central_difference", "condense": "vertical"},
    "guyan": {"condense": "vertical"},
    "irs": {"condense": "vertical_irs"},
}
# Sensitivity to two of the unknown inputs (not a fit: the changes are fixed in advance and reported
# beside the differences to the report): name -> (floor mass factor, body pitch and roll inertia factor).
PERTURBATIONS = {"floor_mass_+10%": (1.1, 1.0), "body_inertia_+20%": (1.0, 1.2)}
# The initial conditions of the five-speed scenarios, written other ways (issue 9): the engine's up
# sense (what the scenarios did before), and R-447's sense with the roll the other way round.
IC_UP = [{"name": "none"}, {"name": "bounce_roll", "convention": "bridge_sim", "bounce": "0.5 in", "roll": "0.04 rad"}]
IC_ROLL_REVERSED = [{"name": "bounce_roll", "convention": "r447", "bounce": "0.5 in", "roll": "-0.04 rad"}]
# The geometry readings tried (calibration): the variant scenario of each bridge, and the bridge the
# model had before issue 9.
GEOMETRY_VARIANT = {"priest_river": "priest_river_vertical_end_posts", "devils_river": "devils_river_end_panels"}
PREVIOUS_BRIDGE = {"priest_river": "priest_river", "devils_river": "devils_river_end_panels"}
SOFT_COUPLER = {"couplers": "universal_joint", "coupler_stiffness": "1 N/m"}
COUPLER_RAMP_AT_ONCE = "0 m"
CONVERGENCE_DT = (0.0005, 0.00025)      # s: reruns of the largest fine-sweep reversal impacts


def scenario_data(base):
    """config/scenarios/<base>.yaml as written."""
    return yaml.safe_load(paths.scenario(base).read_text())


def _scaled_copy(src, out, prefix, change):
    """A copy <out>/<prefix>_<name> of a YAML file, with what change(data) changes."""
    data = yaml.safe_load(src.read_text())
    change(data)
    path = out / f"{prefix}_{src.name}"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _times(value, factor):
    number, unit = value.split(" ", 1)
    return f"{float(number) * factor!r} {unit}"


def _train_copy(tfile, out_dir, inertia, couplers):
    def change(t):
        for v in t["vehicle_types"].values():
            for key in ("pitch_inertia", "roll_inertia"):
                v[key] = _times(v[key], inertia)
        if couplers is not None:
            t.update(couplers if isinstance(couplers, dict) else {"couplers": couplers})
    return _scaled_copy(tfile, out_dir, "train", change)


def derived_scenario(base, out_dir, bridge=None, ics=None, speeds=None, floor=1.0, inertia=1.0, couplers=None,
                     solver=None):
    """A copy of config/scenarios/<base>.yaml in out_dir (absolute paths), optionally on another bridge
    file, with other initial conditions or speeds, with the floor mass or the vehicle body pitch and
    roll inertias scaled (their files then copied beside it, scaled), with the trains' `couplers`
    (a name, or a mapping of the train keys to set), or with these `solver` keys."""
    out_dir.mkdir(parents=True, exist_ok=True)
    data = scenario_data(base)
    bfile = paths.CONFIG / "bridges" / f"{bridge or data['bridge']}.yaml"
    if floor != 1.0:
        bfile = _scaled_copy(bfile, out_dir, "bridge", lambda b: b["floor"].update(
            mass_per_length=_times(b["floor"]["mass_per_length"], floor)))
    data["bridge"] = str(bfile)
    for tr in data["trains"]:
        tfile = paths.CONFIG / "trains" / f"{tr['train']}.yaml"
        if inertia != 1.0 or couplers is not None:
            tfile = _train_copy(tfile, out_dir, inertia, couplers)
        tr["train"] = str(tfile)
    for key, value in (("initial_conditions", ics), ("speeds", speeds)):
        if value is not None:
            data[key] = value
    if solver is not None:
        data["solver"] = {**data.get("solver", {}), **solver}
    path = out_dir / f"{base}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _variant_runs(b, inputs):
    """{name: (scenario path, solver overrides, keep the sweep report)} of one bridge's variants."""
    base = SCENARIOS[b][0]
    runs = {f"{b}_{v}": (paths.scenario(base), ov, False) for v, ov in VARIANTS.items()}
    for name, (floor, inertia) in PERTURBATIONS.items():
        runs[f"{b}_{name}"] = derived_scenario(base, inputs / f"{b}_{name.rsplit('_', 1)[0]}", floor=floor,
                                               inertia=inertia)
    runs[f"{b}_before"] = derived_scenario(base, inputs / f"{b}_before", bridge=PREVIOUS_BRIDGE[b], ics=IC_UP)
    runs[f"{b}_roll_reversed"] = derived_scenario(base, inputs / f"{b}_roll_reversed", ics=IC_ROLL_REVERSED)
    runs[f"{b}_geometry_variant"] = paths.scenario(GEOMETRY_VARIANT[b])
    runs[f"{b}_couplers"] = derived_scenario(base, inputs / f"{b}_couplers", couplers="universal_joint")
    runs[f"{b}_couplers_at_once"] = derived_scenario(base, inputs / f"{b}_couplers_at_once", couplers="universal_joint",
                                                     solver={"coupler_ramp": COUPLER_RAMP_AT_ONCE})
    runs[f"{b}_couplers_soft"] = derived_scenario(base, inputs / f"{b}_couplers_soft", couplers=SOFT_COUPLER)
    return {k: v if isinstance(v, tuple) else (v, None, False) for k, v in runs.items()}


def planned_runs(out_root):
    """{run name: (scenario path, solver overrides, keep the sweep report)} for every run but the
    time-step refinement (which depends on the fine sweeps)."""
    runs = {name: (paths.scenario(name), None, True) for b in BRIDGES for name in SCENARIOS[b]}
    for b in BRIDGES:
        runs.update(_variant_runs(b, out_root / "inputs"))
    return runs


def _without_history(path, out, load):
    """A copy of a scenario that keeps no time histories (for the variants), and its spec."""
    data = yaml.safe_load(Path(path).read_text())
    data["outputs"]["history"] = False
    if not str(data["bridge"]).endswith(".yaml"):
        data["bridge"] = str(paths.CONFIG / "bridges" / f"{data['bridge']}.yaml")
    for tr in data["trains"]:
        if not str(tr["train"]).endswith(".yaml"):
            tr["train"] = str(paths.CONFIG / "trains" / f"{tr['train']}.yaml")
    path = out / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path, load(path)


def _sweep_report(name, out, sc, entries, keep_history):
    """What `bridge-sim sweep` writes, plus the field-test maxima of Table 7 for the report's Table 7."""
    model = BridgeModel(sc.bridge, condense=sc.solver.condense, damping=sc.damping)
    results.write_tables(out, sc, model, [e["result"] for e in entries], entries)
    bridge = next(b for b in BRIDGES if name.startswith(b))
    tests = {k: v[2] for k, v in TABLE7[bridge].items()}
    given = getattr(sc.bridge, "test_max_impact", None) or {}
    if given and any(abs(given.get(k, v) - v) > 1e-9 for k, v in tests.items()):
        print(f"warning: {sc.bridge.file}: report.test_max_impact {given} differs from R-447 Table 7 "
              f"as transcribed {tests}", file=sys.stderr)
    hm, hn = HISTORY_ITEMS[bridge]
    report.write_report(sc, entries, out, field_tests=tests,
                        history_member=hm if keep_history else None, history_node=hn if keep_history else None)


def _reused(pkl, reuse):
    """The entries of an earlier run, if `reuse` asks for them (None: run it)."""
    if reuse == "resume" and pkl.is_file():
        return pickle.loads(pkl.read_bytes())
    if reuse is True:
        if not pkl.is_file():
            sys.exit(f"--reuse: {pkl} is missing; run without --reuse first")
        return pickle.loads(pkl.read_bytes())
    return None


def run_one(out_root, name, path, overrides, full, workers, reuse, load):
    """One sweep into out_root/name (entries.pkl, and the sweep report if `full`)."""
    out = out_root / name
    pkl = out / "entries.pkl"
    entries = _reused(pkl, reuse)
    if entries is not None:
        return entries
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    sc = load(path)
    t0 = time.perf_counter()
    keep_history = full and sc.outputs.history
    if not keep_history and sc.outputs.history:
        path, sc = _without_history(path, out, load)
    entries = sweep(sc, str(path), workers=workers, overrides=overrides,
                    history_dir=str(out) if keep_history else None, progress=False)
    failed = [e for e in entries if "result" not in e]
    if failed:
        sys.exit(f"{name}: {len(failed)} case(s) failed, e.g. {failed[0]['label']} / {failed[0]['ic']}: "
                 f"{failed[0].get('error')}")
    if full:
        _sweep_report(name, out, sc, entries, keep_history)
    for e in entries:
        e["result"].history = {}
    pkl.write_bytes(pickle.dumps(entries))
    print(f"  {name}: {len(entries)} cases in {time.perf_counter() - t0:.0f} s", flush=True)
    return entries


def r447_ic(base, name):
    """The initial condition `name` of config/scenarios/<base>.yaml, as written there."""
    return next(c for c in scenario_data(base)["initial_conditions"] if c["name"] == name)


def run_all(out_root, workers, reuse, load):
    """({run name: entries}, {run name: scenario path}): the planned runs, then the time-step refinement
    of the largest reversal-side impact of each fine sweep ({b}_dt_<dt>)."""
    plan = planned_runs(out_root)
    runs = {name: run_one(out_root, name, *job, workers, reuse, load) for name, job in plan.items()}
    run_paths = {name: job[0] for name, job in plan.items()}
    for b in BRIDGES:
        fine_name = SCENARIOS[b][1]
        fine = Ours(b, runs[fine_name], load(paths.scenario(fine_name)))
        _, mph, ic, _ = fine.largest_reversal(REPORT_MEMBERS[b]["diagonal"], ICS)
        base = SCENARIOS[b][0]
        path = derived_scenario(base, out_root / "inputs" / f"{b}_dt", ics=[r447_ic(base, ic)], speeds=[f"{mph:g} mph"])
        for dt in CONVERGENCE_DT:
            runs[f"{b}_dt_{dt:g}"] = run_one(out_root, f"{b}_dt_{dt:g}", path, {"dt": dt}, False, workers, reuse, load)
            run_paths[f"{b}_dt_{dt:g}"] = path
    return runs, run_paths
