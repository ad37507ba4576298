#!/usr/bin/env python3
"""docs/validation.md: bridge_sim's numbers beside those of AAR report R-447 (1981).

Runs the four R-447 scenarios (config/scenarios/priest_river.yaml, devils_river.yaml and their
_fine variants, every 1 mph from 20 to 80 mph) through bridge_sim.sweep into results/validation/,
writes the sweep report of each (tables.md, table_<ic>.csv, table7.md/csv, plots/, impact.csv,
cases.csv, as `bridge-sim sweep` does), runs the variants of the five-speed scenarios (numerics:
dt = 0.5 ms, central differences on the condensed model, Guyan and IRS condensation; inputs: floor
mass, body inertias; issue 9: the initial conditions as they were applied before, the roll the
other way round, the geometry readings not adopted), and writes docs/validation.md with the plots
it embeds copied to docs/img/validation/. Every run goes through bridge_sim.sweep.sweep.

The report's numbers (Tables 1-7, the ranges of §5.1.1 and §5.1.2, the maxima of conclusion 1 and
the statements of §5.2) are read from config/r447/report_data.yaml (scripts/r447_data.py);
test/test_validation_data.py checks that file against the report's text. Nothing here is fitted to
the report's dynamic results. The document is built one function per section (SECTIONS).

Deterministic: the same inputs give the same document and plots (no dates or timings in them).

    .venv/bin/python scripts/validation_report.py [--workers 2] [--reuse]

--reuse rebuilds the document from the results of an earlier run (results/validation/*/entries.pkl)
without simulating, e.g. after editing only this script's text; --resume keeps the runs an
interrupted run finished and makes the others.
"""
import argparse
import hashlib
import math
import pickle
import shutil
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# =====================================================================================================
# R-447's numbers: config/r447/report_data.yaml, the one transcription (scripts/r447_data.py reads it).
sys.path.insert(0, str(Path(__file__).resolve().parent))
import r447_data  # noqa: E402
from bridge_sim.report import KIND_NAMES, fmt  # noqa: E402

SPEEDS = r447_data.speeds()            # mph, Tables 3-6
# Tables 3-6: rows (id, MAX. STATIC, the opposite static extreme printed in parentheses or None,
# [(DYNAMIC, % IMPACT) per speed]); % IMPACT None where the report prints '---' (dynamic below static).
# Stresses in psi (tension +), deflections in inches (down +). "3970(-166)" -> 3970, -166.
TABLES = r447_data.tables()
BRIDGES = ("priest_river", "devils_river")
ICS = ("none", "bounce_roll")
KINDS = ("bottom_chord", "top_chord", "hanger", "diagonal", "end_post")
BRIDGE_NAMES = {"priest_river": "Priest River", "devils_river": "Devil's River"}
TABLE_OF = {(t["bridge"], t["ic"]): n for n, t in TABLES.items()}

# The designated members (Figures 1 and 2 are not legible; kinds from §5.1.1 and Table 7, see the
# bridge notes) with their far-truss counterparts (+33 and +37 in the tables).
REPORT_MEMBERS = {
    "priest_river": {"bottom_chord": (3, 36), "top_chord": (11, 44), "hanger": (15, 48), "diagonal": (22, 55),
                     "end_post": (29, 62)},
    "devils_river": {"bottom_chord": (5, 42), "top_chord": (14, 51), "hanger": (21, 58), "diagonal": (30, 67),
                     "end_post": (11, 48)},
}
# §5.1: "the impact extremums were picked up, for a particular node, from all of the nodal impact
# results at the nodes which were symmetrically located with respect to the center line": node k
# and its mirror, in both trusses (+18 and +20).
FAR_JOINT_OFFSET = {"priest_river": 18, "devils_river": 20}
FAR_MEMBER_OFFSET = {"priest_river": 33, "devils_river": 37}
NODE_GROUPS = {
    "priest_river": {"2": (2, 6, 20, 24), "4": (4, 22)},
    "devils_river": {"2": (2, 8, 22, 28), "3": (3, 7, 23, 27), "5": (5, 25)},
}

# Table 7: kind -> (maximum analytical impact %, total A.R.E.A. impact %, maximum test impact %).
TABLE7 = r447_data.table7()
# §5.1.1 (members) and §5.1.2 (nodes): (minimum %, [its speeds]), (maximum %, [its speeds]), "median" %,
# as printed (the "median" is the mean of the values, see docs/validation.md).
RANGES = r447_data.ranges()
NODE_RANGES = r447_data.node_ranges()
# Where conclusion 1 puts the maximum impact of each kind (speeds, mph), with its words.
CONCLUSION1 = r447_data.conclusion1()
# §5.2.1 / §5.2.2: the largest model impact as a share of the AREA limit (%); test values above the
# model (test as % of model); "differences" between model and test (%, read as (model - test) / test).
SEC52 = r447_data.sec52()
# Conclusion 3: kinds whose test maximum exceeds the model's with-initial-condition maximum; the
# test maxima are otherwise "intermediate between the model's without- and with-initial-conditions".
CONCLUSION3_EXCEPTIONS = r447_data.conclusion3_exceptions()

SCENARIOS = {"priest_river": ("priest_river", "priest_river_fine"), "devils_river": ("devils_river", "devils_river_fine")}
HISTORY_ITEMS = {"priest_river": ("15", "4"), "devils_river": ("21", "5")}     # hanger, midspan node
VARIANTS = {  # name -> (solver overrides, description)
    "dt_0.5ms": ({"dt": 0.0005}, "Newmark, full model, dt = 0.5 ms (half the scenarios' step)"),
    "cd_condensed": ({"integrator": "central_difference", "condense": "vertical"},
                     "central differences on the model condensed to its vertical DOFs (R-447 §3, §6), dt = 1 ms"),
    "guyan": ({"condense": "vertical"}, "Newmark on the model condensed statically (Guyan) to its vertical DOFs"),
    "irs": ({"condense": "vertical_irs"}, "Newmark on the model condensed dynamically (iterated IRS) to its vertical DOFs"),
}
# Sensitivity to two of the unknown inputs (not a fit: the changes are fixed in advance and reported
# beside the differences to the report). name -> description.
PERTURBATIONS = {
    "floor_mass_+10%": "floor (and ballast) mass +10 % (bridge frequencies about −3 to −4 %)",
    "body_inertia_+20%": "vehicle body pitch and roll inertias +20 %",
}
# The initial conditions of the five-speed scenarios, written other ways (issue 9): the engine's up
# sense (what the scenarios did before), and R-447's sense with the roll the other way round.
IC_UP = [{"name": "none"}, {"name": "bounce_roll", "convention": "bridge_sim", "bounce": "0.5 in", "roll": "0.04 rad"}]
IC_ROLL_REVERSED = [{"name": "bounce_roll", "convention": "r447", "bounce": "0.5 in", "roll": "-0.04 rad"}]
# The geometry readings tried (scripts/calibrate_r447.py): the variant scenario of each bridge, and the
# bridge the model had before issue 9.
GEOMETRY_VARIANT = {"priest_river": "priest_river_vertical_end_posts", "devils_river": "devils_river_end_panels"}
PREVIOUS_BRIDGE = {"priest_river": "priest_river", "devils_river": "devils_river_end_panels"}
# In the comparisons of section 10 a static extreme below this share of the other is no reversal: the
# smallest real one in the report's tables is member 22's, -166 against 3970 psi (4.2 %).
REVERSAL_FLOOR = 0.025
CONVERGENCE_DT = (0.0005, 0.00025)      # s: reruns of the largest fine-sweep reversal impacts
IMG_BUDGET = 3_000_000      # bytes, docs/img/validation/


# =====================================================================================================
# Reading the report's data
def report_rows(bridge, ic, what):
    """{id: (static, opposite, [(dynamic, impact|None)])} of Table 3/4/5/6 ('members' or 'nodes')."""
    t = TABLES[TABLE_OF[(bridge, ic)]]
    return {str(r[0]): (r[1], r[2], r[3]) for r in t[what]}


def report_impacts(bridge, ic, what, ids):
    """[[impact or None per speed] per id]."""
    rows = report_rows(bridge, ic, what)
    return [[c[1] for c in rows[str(i)][2]] for i in ids]


def reversal_governs(static, dynamic):
    """The governing dynamic value has the sign opposite to the larger static extreme."""
    return (dynamic > 0) != (static > 0)


def decimals(x):
    s = repr(float(x)) if not isinstance(x, str) else x
    return len(s.split(".")[1]) if "." in s else 0


def printed_decimals(x):
    """Decimals as the report printed a number (the data keep them: 2.6 -> 1, 12.0 -> 1, 4.30 -> 1)."""
    return decimals(f"{x}")


# =====================================================================================================
# Statistics as the report computes them
def series_range(values_by_speed, speeds):
    """(min, [speeds], max, [speeds], mean, median, n) over every non-negative value at every speed,
    as §5.1 does ("neglecting [negative] values"; the extremes of either truss and of symmetric
    nodes). values_by_speed: [[values at speed k]]."""
    pts = [(v, s) for vals, s in zip(values_by_speed, speeds) for v in vals
           if v is not None and math.isfinite(v) and v >= 0]
    if not pts:
        return None
    lo = min(v for v, _ in pts)
    hi = max(v for v, _ in pts)
    vals = [v for v, _ in pts]
    return {"min": lo, "min_at": sorted({s for v, s in pts if v == lo}), "max": hi,
            "max_at": sorted({s for v, s in pts if v == hi}), "mean": sum(vals) / len(vals),
            "median": statistics.median(vals), "n": len(vals)}


def envelope(values_by_speed):
    """Per speed, the largest value of any item (the report's curves, Figures 6-17)."""
    out = []
    for vals in values_by_speed:
        ok = [v for v in vals if v is not None and math.isfinite(v)]
        out.append(max(ok) if ok else float("nan"))
    return out


def close_as_printed(printed, value, dec=None):
    """printed (a number the report rounded or truncated to `dec` decimals) agrees with value."""
    dec = printed_decimals(printed) if dec is None else dec
    return abs(printed - value) <= 10.0 ** -dec * 1.0001


def argmax_speeds(env, speeds, rel=0.0):
    ok = [(v, s) for v, s in zip(env, speeds) if math.isfinite(v)]
    if not ok:
        return []
    hi = max(v for v, _ in ok)
    return [s for v, s in ok if v >= hi - rel]


# =====================================================================================================
# Formatting
def f4(x):
    """4 significant figures, as R-447 prints (bridge_sim.report.fmt; '—' for None/NaN)."""
    return fmt(x) or "—"


def f2(x, signed=False):
    if x is None or not math.isfinite(x):
        return "—"
    x = 0.0 if abs(x) < 0.005 else x
    return f"{x:+.2f}" if signed else f"{x:.2f}"


def f1(x, signed=False):
    if x is None or not math.isfinite(x):
        return "—"
    x = 0.0 if abs(x) < 0.05 else x
    return f"{x:+.1f}" if signed else f"{x:.1f}"


def rnum(x):
    """A number of the report as it was printed (the data keep its digits, less trailing zeros)."""
    return f"{x:g}"


def imp_cell(v):
    """An impact %: the report's '—' for negative values, with the value kept in parentheses."""
    if v is None or not math.isfinite(v):
        return "—"
    return f4(v) if v >= 0 else f"— ({v:.2f})"


def speeds_text(ss):
    return " and ".join(str(int(s)) if float(s).is_integer() else f"{s:g}" for s in ss) + " mph" if ss else "—"


def table(head, rows, align=None):
    out = ["| " + " | ".join(head) + " |", "|" + "|".join(align or ["---"] * len(head)) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:12]


# =====================================================================================================
# Running: every run goes through bridge_sim.sweep.sweep (its process pool, batching and retries)
def derived_scenario(base, out_dir, bridge=None, ics=None, speeds=None, floor=1.0, inertia=1.0, couplers=None,
                     solver=None):
    """A copy of config/scenarios/<base>.yaml in out_dir (absolute paths), optionally on another bridge
    file, with other initial conditions or speeds, with the floor mass or the vehicle body pitch and
    roll inertias scaled (their files then copied beside it, scaled), with the trains' `couplers`
    (a name, or a mapping of the train keys to set), or with these `solver` keys."""
    import yaml
    out_dir.mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load((ROOT / "config" / "scenarios" / f"{base}.yaml").read_text())
    bfile = ROOT / "config" / "bridges" / f"{bridge or data['bridge']}.yaml"
    if floor != 1.0:
        b = yaml.safe_load(bfile.read_text())
        value, unit = b["floor"]["mass_per_length"].split(" ", 1)
        b["floor"]["mass_per_length"] = f"{float(value) * floor!r} {unit}"
        bfile = out_dir / f"bridge_{bfile.name}"
        bfile.write_text(yaml.safe_dump(b, sort_keys=False))
    data["bridge"] = str(bfile)
    for tr in data["trains"]:
        tfile = ROOT / "config" / "trains" / f"{tr['train']}.yaml"
        if inertia != 1.0 or couplers is not None:
            t = yaml.safe_load(tfile.read_text())
            for v in t["vehicle_types"].values():
                for key in ("pitch_inertia", "roll_inertia"):
                    value, unit = v[key].split(" ", 1)
                    v[key] = f"{float(value) * inertia!r} {unit}"
            if couplers is not None:
                t.update(couplers if isinstance(couplers, dict) else {"couplers": couplers})
            tfile = out_dir / f"train_{tfile.name}"
            tfile.write_text(yaml.safe_dump(t, sort_keys=False))
        tr["train"] = str(tfile)
    if ics is not None:
        data["initial_conditions"] = ics
    if speeds is not None:
        data["speeds"] = speeds
    if solver is not None:
        data["solver"] = {**data.get("solver", {}), **solver}
    path = out_dir / f"{base}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def planned_runs(out_root):
    """{run name: (scenario path, solver overrides, keep the sweep report)} for every run but the
    time-step refinement (which depends on the fine sweeps)."""
    scen = ROOT / "config" / "scenarios"
    runs = {name: (scen / f"{name}.yaml", None, True) for b in BRIDGES for name in SCENARIOS[b]}
    for b in BRIDGES:
        base = SCENARIOS[b][0]
        for v, (ov, _) in VARIANTS.items():
            runs[f"{b}_{v}"] = (scen / f"{base}.yaml", ov, False)
        inputs = out_root / "inputs"
        runs[f"{b}_floor_mass_+10%"] = (derived_scenario(base, inputs / f"{b}_floor_mass", floor=1.1), None, False)
        runs[f"{b}_body_inertia_+20%"] = (derived_scenario(base, inputs / f"{b}_body_inertia", inertia=1.2), None, False)
        runs[f"{b}_before"] = (derived_scenario(base, inputs / f"{b}_before", bridge=PREVIOUS_BRIDGE[b], ics=IC_UP),
                               None, False)
        runs[f"{b}_roll_reversed"] = (derived_scenario(base, inputs / f"{b}_roll_reversed", ics=IC_ROLL_REVERSED),
                                      None, False)
        runs[f"{b}_geometry_variant"] = (scen / f"{GEOMETRY_VARIANT[b]}.yaml", None, False)
        runs[f"{b}_couplers"] = (derived_scenario(base, inputs / f"{b}_couplers", couplers="universal_joint"),
                                 None, False)
        runs[f"{b}_couplers_at_once"] = (derived_scenario(base, inputs / f"{b}_couplers_at_once",
                                                          couplers="universal_joint", solver={"coupler_ramp": "0 m"}),
                                         None, False)
        runs[f"{b}_couplers_soft"] = (derived_scenario(base, inputs / f"{b}_couplers_soft", couplers=SOFT_COUPLER),
                                      None, False)
    return runs


def run_one(out_root, name, path, overrides, full, workers, reuse):
    """One sweep into out_root/name (entries.pkl, and the sweep report if `full`)."""
    from bridge_sim import report, results
    from bridge_sim.bridge import BridgeModel
    from bridge_sim.config import load_scenario
    from bridge_sim.sweep import sweep
    out = out_root / name
    pkl = out / "entries.pkl"
    if reuse == "resume" and pkl.is_file():
        return pickle.loads(pkl.read_bytes())
    if reuse is True:
        if not pkl.is_file():
            sys.exit(f"--reuse: {pkl} is missing; run without --reuse first")
        return pickle.loads(pkl.read_bytes())
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    sc = load_scenario(path)
    t0 = time.perf_counter()
    keep_history = full and sc.outputs.history
    if not keep_history and sc.outputs.history:
        # no time histories for the variants: a scenario copy that keeps none
        import yaml
        data = yaml.safe_load(Path(path).read_text())
        data["outputs"]["history"] = False
        for k in ("bridge",):
            if not str(data[k]).endswith(".yaml"):
                data[k] = str(ROOT / "config" / "bridges" / f"{data[k]}.yaml")
        for tr in data["trains"]:
            if not str(tr["train"]).endswith(".yaml"):
                tr["train"] = str(ROOT / "config" / "trains" / f"{tr['train']}.yaml")
        path = out / "scenario.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        sc = load_scenario(path)
    entries = sweep(sc, str(path), workers=workers, overrides=overrides,
                    history_dir=str(out) if keep_history else None, progress=False)
    failed = [e for e in entries if "result" not in e]
    if failed:
        sys.exit(f"{name}: {len(failed)} case(s) failed, e.g. {failed[0]['label']} / {failed[0]['ic']}: "
                 f"{failed[0].get('error')}")
    if full:
        # what `bridge-sim sweep` writes, plus the field-test maxima of Table 7 for the report's Table 7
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
    for e in entries:
        e["result"].history = {}
    pkl.write_bytes(pickle.dumps(entries))
    print(f"  {name}: {len(entries)} cases in {time.perf_counter() - t0:.0f} s", flush=True)
    return entries


def run_all(out_root, workers, reuse):
    """({run name: entries}, {run name: scenario path}): the planned runs, then the time-step refinement
    of the largest reversal-side impact of each fine sweep ({b}_dt_<dt>)."""
    plan = planned_runs(out_root)
    runs = {name: run_one(out_root, name, *job, workers, reuse) for name, job in plan.items()}
    paths = {name: job[0] for name, job in plan.items()}
    for b in BRIDGES:
        fine = Ours(b, runs[SCENARIOS[b][1]], ROOT / "config" / "scenarios" / f"{SCENARIOS[b][1]}.yaml")
        _, mph, ic = max(((fine.impact(ic, sp, "member", i), sp, ic) for ic in ICS for sp in fine.speeds
                          for i in REPORT_MEMBERS[b]["diagonal"]), key=lambda x: x[0])
        base = SCENARIOS[b][0]
        data_ic = r447_ic(base, ic)
        path = derived_scenario(base, out_root / "inputs" / f"{b}_dt", ics=[data_ic], speeds=[f"{mph:g} mph"])
        for dt in CONVERGENCE_DT:
            runs[f"{b}_dt_{dt:g}"] = run_one(out_root, f"{b}_dt_{dt:g}", path, {"dt": dt}, False, workers, reuse)
            paths[f"{b}_dt_{dt:g}"] = path
    return runs, paths


def r447_ic(base, name):
    """The initial condition `name` of config/scenarios/<base>.yaml, as written there."""
    import yaml
    data = yaml.safe_load((ROOT / "config" / "scenarios" / f"{base}.yaml").read_text())
    return next(c for c in data["initial_conditions"] if c["name"] == name)


class Ours:
    """Our results for one bridge, indexed like the report's tables."""

    def __init__(self, bridge, entries, scenario_path):
        import numpy as np
        from bridge_sim import arema, report
        from bridge_sim.bridge import BridgeModel
        from bridge_sim.config import load_scenario
        self.np = np
        self.bridge = bridge
        self.sc = load_scenario(scenario_path)
        self.model = BridgeModel(self.sc.bridge, condense=self.sc.solver.condense)
        self.limits = arema.scenario_limits(self.model, self.sc)
        self.grid = report.Grid.of(entries)
        r0 = self.grid.any()
        msel, _ = report.designated(self.model, self.sc)
        self.q = report.Quantities(r0, msel, self.sc.outputs.units, False)
        self.report = report
        self.speeds = [round(float(v) / 0.44704, 6) for v in self.grid.speeds]      # mph

    def result(self, ic, mph):
        k = min(range(len(self.speeds)), key=lambda i: abs(self.speeds[i] - mph))
        if abs(self.speeds[k] - mph) > 1e-6:
            raise KeyError(mph)
        return self.grid.results[(ic, k)]

    def index(self, what, iid):
        ids = self.model.member_ids if what == "member" else self.model.joint_ids
        return ids.index(str(iid))

    def cell(self, ic, mph, what, iid):
        r = self.result(ic, mph)
        i = self.index(what, iid)
        return self.report.cell(r, what, i, self.q.member if what == "member" else self.q.joint)

    def impact(self, ic, mph, what, iid):
        return self.cell(ic, mph, what, iid)["impact"]

    def main_sign_impact(self, ic, mph, iid):
        """Member impact against the larger static extreme only (tension for a diagonal)."""
        r = self.result(ic, mph)
        i = self.index("member", iid)
        smax, smin = float(r.static["member_max"][i]), float(r.static["member_min"][i])
        key = "member_pos" if abs(smax) >= abs(smin) else "member_neg"
        return float(r.impact[key][i]) * 100.0

    def robust_impact(self, ic, mph, what, iid, rel=REVERSAL_FLOOR):
        """The governing impact, but a static extreme below `rel` of the other counts as no reversal
        (the percentage of so small a static value measures nothing; until issue 20 a reduced model's
        static error left such spurious reversals: IRS gave the hangers -0.7 % (Priest River) and
        -1.6 % (Devil's River) of their static force)."""
        r = self.result(ic, mph)
        i = self.index(what, iid)
        smax, smin = float(r.static[f"{what}_max"][i]), float(r.static[f"{what}_min"][i])
        big = max(abs(smax), abs(smin))
        vals = [float(r.impact[f"{what}_{k}"][i]) for k, st in (("pos", smax), ("neg", smin)) if abs(st) >= rel * big]
        vals = [v for v in vals if math.isfinite(v)]
        return 100.0 * max(vals) if vals else float("nan")

    def values(self, ic, what, ids, speeds=SPEEDS, main_sign=False):
        if main_sign:
            return [[self.main_sign_impact(ic, s, i) for i in ids] for s in speeds]
        return [[self.impact(ic, s, what, i) for i in ids] for s in speeds]

    def limit(self, iid):
        return float(self.limits[self.index("member", iid)]) * 100.0

    def kind_of(self, iid):
        return self.model.member_kinds[self.index("member", iid)]


# =====================================================================================================
# Plots
def _fig(w=7.6, h=4.3):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=90)
    FigureCanvasAgg(fig)
    return fig


IC_LABEL = {"none": "no initial conditions", "bounce_roll": "bounce 0.5 in + roll 0.04 rad (R-447's sense)"}
IC_COLOR = {"none": "tab:blue", "bounce_roll": "tab:orange"}


def plot_fine_kind(path, bridge, kind, fine, rep_env, limit, test, governing=None):
    """fine: {ic: (speeds, impacts)}; governing: the same with the reversal side (diagonals), dotted."""
    import numpy as np
    fig = _fig(7.6, 5.0 if governing else 4.8)
    ax = fig.add_subplot(1, 1, 1)
    main = " (main sign)" if governing else ""
    for ic in ICS:
        x, y = fine[ic]
        ax.plot(x, y, color=IC_COLOR[ic], lw=1.3, label=f"bridge_sim, {IC_LABEL[ic]}{main}")
        if governing:
            gx, gy = governing[ic]
            ax.plot(gx, gy, color=IC_COLOR[ic], lw=0.8, ls=":", label=f"bridge_sim, {IC_LABEL[ic]} (governing sign)")
        ax.plot(SPEEDS, rep_env[ic], color=IC_COLOR[ic], ls="none", marker="s", ms=7, mfc="none", mew=1.6,
                label=f"R-447 Table {TABLE_OF[(bridge, ic)]}, {IC_LABEL[ic]}")
    ax.axhline(limit, color="tab:red", lw=1.2, label=f"AREA limit {limit:.1f} % (ours)")
    ax.axhline(test, color="tab:green", lw=1.2, ls="--", label=f"field-test maximum {test:g} %")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvspan(30, 70, color="0.93", zorder=0)
    ax.set_xlim(19, 81)
    if governing:
        top = max([limit, test] + [np.nanmax(fine[ic][1]) for ic in ICS]
                  + [np.nanmax(np.asarray(rep_env[ic], float)) for ic in ICS])
        lo = min(0.0, min(np.nanmin(fine[ic][1]) for ic in ICS))
        ax.set_ylim(lo - 1, 1.6 * top)
    ax.set_xlabel("speed [mph]")
    ax.set_ylabel("impact [%]")
    ax.set_title(f"{BRIDGE_NAMES[bridge]}: impact in the {KIND_NAMES[kind]} (max of the designated members of both "
                 f"trusses)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    fig.tight_layout()
    fig.savefig(path)


def plot_fine_nodes(path, bridge, groups, fine, rep_env):
    n = len(groups)
    fig = _fig(7.6, 2.4 * n + 0.8)
    for k, g in enumerate(groups):
        ax = fig.add_subplot(n, 1, k + 1)
        for ic in ICS:
            x, y = fine[g][ic]
            ax.plot(x, y, color=IC_COLOR[ic], lw=1.2, label=f"bridge_sim, {IC_LABEL[ic]}")
            ax.plot(SPEEDS, rep_env[g][ic], color=IC_COLOR[ic], ls="none", marker="s", ms=6, mfc="none", mew=1.5,
                    label=f"R-447, {IC_LABEL[ic]}")
        ax.axvspan(30, 70, color="0.93", zorder=0)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_xlim(19, 81)
        ax.set_ylabel("impact [%]")
        ax.set_title(f"{BRIDGE_NAMES[bridge]}: deflection impact, node {g} group "
                     f"(nodes {', '.join(map(str, NODE_GROUPS[bridge][g]))})", fontsize=9)
        ax.grid(True, alpha=0.3)
        if k == n - 1:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=2, frameon=False)
    ax.set_xlabel("speed [mph]")
    fig.tight_layout()
    fig.savefig(path)


# =====================================================================================================
# The document
class Doc:
    def __init__(self):
        self.lines = []

    def __call__(self, *text):
        self.lines.extend(text)

    def p(self, text):
        self.lines += [text, ""]

    def t(self, head, rows, align=None):
        self.lines += [table(head, rows, align)]

    def text(self):
        return "\n".join(self.lines).rstrip() + "\n"


class Ctx:
    """What the sections of the document share: our results indexed like the report's tables, the
    findings about the report, the summary figures (S) and Table 7 of ours (t7)."""

    def __init__(self, runs, paths, img_dir):
        self.runs, self.paths = runs, paths
        self.scen_path = {n: ROOT / "config" / "scenarios" / f"{n}.yaml" for b in BRIDGES for n in SCENARIOS[b]}
        sp = self.scen_path
        self.ours = {b: Ours(b, runs[SCENARIOS[b][0]], sp[SCENARIOS[b][0]]) for b in BRIDGES}
        self.fine = {b: Ours(b, runs[SCENARIOS[b][1]], sp[SCENARIOS[b][1]]) for b in BRIDGES}
        names = list(VARIANTS) + list(PERTURBATIONS) + ["before", "roll_reversed", "geometry_variant", "couplers",
                                                         "couplers_at_once", "couplers_soft"]
        self.var = {(b, v): Ours(b, runs[f"{b}_{v}"], paths[f"{b}_{v}"]) for b in BRIDGES for v in names}
        self.findings = []            # errors and inconsistencies found in the report, computed below
        self.S = {}
        self.diffs_all = {}
        self.img_dir = img_dir
        self.rel_img = Path("img") / "validation"
        for b in BRIDGES:
            o = self.ours[b]
            mism = [(k, i, o.kind_of(i)) for k, ids in REPORT_MEMBERS[b].items() for i in ids if o.kind_of(i) != k]
            if mism:
                raise SystemExit(f"{b}: designated member kinds differ from the report's: {mism}")
        self.t7 = table7_ours(self.ours)
        self.fine_env = fine_envelopes(self.fine)


def kind_vals(src, b, ic, kind, speeds=SPEEDS, main_sign=False):
    return src.values(ic, "member", REPORT_MEMBERS[b][kind], speeds, main_sign)


def node_vals(src, b, ic, g, speeds=SPEEDS):
    return src.values(ic, "joint", NODE_GROUPS[b][g], speeds)


def rep_kind_vals(b, ic, kind):
    v = report_impacts(b, ic, "members", REPORT_MEMBERS[b][kind])
    return [list(x) for x in zip(*v)]


def rep_main_max(b, ic, kind):
    """The report's largest main-sign (tension for a diagonal) impact of a kind in one table."""
    rows = report_rows(b, ic, "members")
    return max(imp for i in REPORT_MEMBERS[b][kind] for dyn, imp in rows[str(i)][2]
               if imp is not None and not reversal_governs(rows[str(i)][0], dyn))


def rep_node_vals(b, ic, g):
    v = report_impacts(b, ic, "nodes", NODE_GROUPS[b][g])
    return [list(x) for x in zip(*v)]


def table7_ours(ours):
    """Table 7 of ours: per (bridge, kind) the largest impact (governing sign) with where it is, the
    largest on the main sign and the AREA limit."""
    t7 = {}
    for b in BRIDGES:
        for kind in KINDS:
            best = None
            for ic in ICS:
                for s in SPEEDS:
                    for i in REPORT_MEMBERS[b][kind]:
                        c = ours[b].cell(ic, s, "member", i)
                        if best is None or c["impact"] > best[0]:
                            best = (c["impact"], i, s, ic, c["sign"] * (1 if c["primary"] > 0 else -1) < 0)
            main = max(ours[b].main_sign_impact(ic, s, i) for ic in ICS for s in SPEEDS for i in REPORT_MEMBERS[b][kind])
            t7[(b, kind)] = {"max": best[0], "member": best[1], "speed": best[2], "ic": best[3], "reversal": best[4],
                             "main": main, "limit": ours[b].limit(REPORT_MEMBERS[b][kind][0])}
    return t7


def fine_envelopes(fine):
    """{(bridge, ic, kind | kind_main | node<g>): (speeds, envelope)} of the fine sweeps."""
    fine_env = {}
    for b in BRIDGES:
        fs = fine[b].speeds
        for ic in ICS:
            for kind in KINDS:
                fine_env[(b, ic, kind)] = (fs, envelope(kind_vals(fine[b], b, ic, kind, fs)))
                fine_env[(b, ic, kind + "_main")] = (fs, envelope(kind_vals(fine[b], b, ic, kind, fs, main_sign=True)))
            for g in NODE_GROUPS[b]:
                fine_env[(b, ic, "node" + g)] = (fs, envelope(node_vals(fine[b], b, ic, g, fs)))
    return fine_env


def sec_header(d, ctx):
    """Title, provenance and inputs."""
    d("# Validation against AAR report R-447", "")
    d.p("_Generated by `scripts/validation_report.py` (do not edit by hand); the runs it makes are in "
        "`results/validation/`. R-447's numbers are read from `config/r447/report_data.yaml` (transcribed once, "
        "each value with its table, row and column), which `test/test_validation_data.py` checks against the "
        "report's text._")
    inputs = []
    for b in BRIDGES:
        sc = ctx.ours[b].sc
        files = [sc.bridge.file, *[tr.train.file for tr in sc.traffic], ctx.scen_path[SCENARIOS[b][0]],
                 ctx.scen_path[SCENARIOS[b][1]]]
        for f in dict.fromkeys(map(str, files)):
            inputs.append(f"`{Path(f).resolve().relative_to(ROOT)}` ({sha(f)})")
    d.p("Inputs (sha256, first 12 hex digits): " + ", ".join(inputs) + ".")
    d("@@SUMMARY@@", "")


SECTIONS = ("sec_header", "sec_method", "sec_initial_conditions", "sec_inputs", "sec_statics", "sec_tables",
            "sec_trends", "sec_ranges", "sec_table7", "sec_tension_side", "sec_conclusions", "sec_fine", "sec_histories",
            "sec_sensitivity", "sec_changes", "sec_differences")


def build(runs, paths, img_dir, doc_path):
    """docs/validation.md from the runs: one function per section (SECTIONS), the summary last."""
    if img_dir.exists():
        for f in img_dir.glob("*.png"):
            f.unlink()
    img_dir.mkdir(parents=True, exist_ok=True)
    ctx = Ctx(runs, paths, img_dir)
    d = Doc()
    for name in SECTIONS:
        globals()[name](d, ctx)
    size = sum(f.stat().st_size for f in img_dir.glob("*.png"))
    if size > IMG_BUDGET:
        print(f"warning: docs/img/validation holds {size / 1e6:.2f} MB (> {IMG_BUDGET / 1e6:.0f} MB)", file=sys.stderr)
    text = d.text().replace("@@SUMMARY@@\n", "\n".join(summary_section(ctx.S, ctx.t7, ctx.ours)) + "\n")
    doc_path.write_text(text)
    return size


def sec_method(d, ctx):
    """Section 1: method."""
    ours = ctx.ours
    d("## 1. What is compared, and how", "")
    d.p("* **Impact** (R-447 §5): I = max|Λd| − 1 with Λd = Γd/Γsm, for the tension and the compression extreme "
        "separately; the tables print the larger of the two, as R-447 does (member 22's −178 psi at 30 mph in "
        "Table 3 is the compression side of a member whose static range is +3970/−166 psi). bridge_sim's values "
        "are those of its own sweep report (`bridge_sim.report`, `results/validation/<scenario>/tables.md`).\n"
        "* **Per kind** (§5.1, Figures 6–15, Table 7): the designated member of each kind in both trusses "
        "(Priest River 3/36, 11/44, 15/48, 22/55, 29/62; Devil's River 5/42, 14/51, 21/58, 30/67, 11/48). "
        "**Per node** (§5.1.2, Figures 16–17): a node together with its mirror about midspan, in both trusses "
        "(Priest River node 2 = {2, 6, 20, 24}, node 4 = {4, 22}; Devil's River 2 = {2, 8, 22, 28}, "
        "3 = {3, 7, 23, 27}, 5 = {5, 25}) — §5.1: \"the impact extremums were picked up, for a particular node, "
        "from all of the nodal impact results at the nodes which were symmetrically located\".\n"
        "* **Ranges** (§5.1.1, §5.1.2) are recomputed from the report's own tables the way its text evidently did: "
        "minimum and maximum over every non-negative value of the group (both trusses, symmetric nodes) at the five "
        "speeds, and a \"median (average)\" that is the **mean** of those values — the text's medians match the mean "
        "in every case where the tables and text agree, not the median (e.g. Priest River bottom chord without "
        "initial conditions: text 1.24, mean 1.24, median 1.03). Ours are computed the same way.\n"
        "* **Initial conditions** (§5): 0.5 in bounce and 0.04 rad roll imposed on every vehicle, in phase, when its "
        "first axle enters the span, in the report's sense: the bounce downward, loading the wheels, and the roll "
        "lowering the near-truss side (next subsection); scenarios `initial_conditions: bounce_roll` with "
        "`convention: r447`.\n"
        + "\n* All runs: " + solver_text(ours) + "; section 10 varies the time step and the integrator.")

def sec_inputs(d, ctx):
    """Section 2: inputs."""
    import numpy as np
    from bridge_sim.vehicles import build_fleet
    ours = ctx.ours
    d("## 2. Inputs: given by R-447, and chosen here", "")
    d.p("R-447 gives the spans, panel count (Priest River only), truss and stringer spacings, the suspension "
        "stiffnesses, the initial conditions, the speeds, and the static stresses and deflections of Tables 3 and 5. "
        "It does not give the truss depths or Devil's River's chord curve and panel layout, the member areas, the "
        "floor and ballast masses, the analysis train's axle loads and spacings, unsprung masses, body inertias, "
        "the lateral wheel spacing b, nor its time step. Everything it omits was chosen as the input files' `notes:` "
        "say (quoted below), with statics calibrated to Tables 3 and 5 (`scripts/calibrate_r447.py`); no input "
        "was tuned to the dynamic results.")
    for b in BRIDGES:
        sc = ours[b].sc
        for label, obj in [("bridge", sc.bridge)] + [("train", tr.train) for tr in sc.traffic]:
            notes = getattr(obj, "notes", None) or _yaml_notes(obj.file)
            d(f"<details><summary>{BRIDGE_NAMES[b]} {label}: notes of <code>{Path(obj.file).resolve().relative_to(ROOT)}"
              f"</code></summary>", "", "```text", notes.rstrip(), "```", "</details>", "")
    # natural frequencies
    rows = []
    for b in BRIDGES:
        f = ours[b].model.modes(8).frequencies
        uniq = []
        for x in f:
            if not uniq or abs(x - uniq[-1]) > 1e-6 * x:
                uniq.append(x)
        fl, _ = build_fleet(ours[b].sc)
        veh = {}
        for v in range(len(fl.ids)):
            a = fl.active[v]
            import scipy.linalg as sla
            w = sla.eigh(fl.K[v][np.ix_(a, a)], fl.M[v][np.ix_(a, a)], eigvals_only=True)
            veh.setdefault(fl.ids[v].rsplit("_", 1)[0], np.sqrt(np.abs(w)) / (2 * np.pi))
        rows.append([BRIDGE_NAMES[b], ", ".join(f"{x:.2f}" for x in uniq[:4]),
                     "; ".join(f"{k}: " + ", ".join(f"{x:.2f}" for x in v) for k, v in veh.items())])
    d.p("Natural frequencies that set the dynamics (each bridge mode appears twice, once per truss: the floor "
        "is simply supported and couples the trusses only through the loads):")
    d.t(["bridge", "bridge modes [Hz]", "vehicle body modes on rigid ground [Hz]"], rows)
    fl, _ = build_fleet(ours["priest_river"].sc)
    b_half = float(np.max(np.abs(fl.G[:, 2])))
    k_loco = float(fl.k[0])
    p_stat = float(fl.static_force[0])
    d.p(f"Size of the initial conditions: the 0.04 rad roll moves a wheel's spring end by 0.04 × b = "
        f"{0.04 * b_half / 0.0254:.2f} in (b = {b_half / 0.0254:.1f} in), i.e. ±{0.04 * b_half * k_loco / 4448.2216:.1f} kip "
        f"on a locomotive wheel whose static load is {p_stat / 4448.2216:.1f} kip; the 0.5 in bounce adds "
        f"{0.0127 * k_loco / 4448.2216:.1f} kip. b and the roll inertia are among the chosen inputs, so the "
        "with-initial-conditions results depend on choices the report does not document.")

def sec_statics(d, ctx):
    """Section 3: statics."""
    ours, S = ctx.ours, ctx.S
    d("## 3. Static stresses and deflections (column 2 of Tables 3–6)", "")
    for b in BRIDGES:
        tn = TABLE_OF[(b, "none")]
        rows = []
        near_members = {str(ids[0]) for ids in REPORT_MEMBERS[b].values()}
        far_joint = FAR_JOINT_OFFSET[b]
        for what, key in (("member", "members"), ("joint", "nodes")):
            for iid, (st, opp, _) in report_rows(b, "none", key).items():
                if (what == "member" and iid not in near_members) or (what == "joint" and int(iid) > far_joint):
                    continue
                c = ours[b].cell("none", SPEEDS[0], what, iid)
                dv = (c["primary"] / st - 1) * 100
                kind = ours[b].kind_of(iid).replace("_", " ") if what == "member" else "node"
                unit = "psi" if what == "member" else "in"
                ostr = (f4(c["primary"]) + (f"({f4(c['opposite'])})" if c["opposite"] is not None else ""))
                rstr = f"{st:g}" + (f"({opp:g})" if opp is not None else "")
                diff = f2(dv, True)
                if opp is not None and c["opposite"] is not None:
                    diff += f" ({f1((c['opposite'] / opp - 1) * 100, True)})"
                rows.append([("member " if what == "member" else "node ") + iid, kind, unit, rstr, ostr, diff])
        far = far_static_check(ours[b], b)
        d(f"**{BRIDGE_NAMES[b]}** (Tables {tn} and {tn + 1}; the static column is the same in both).", "")
        d.t(["item", "kind", "unit", "R-447", "bridge_sim", "difference %"], rows)
        S[("static", b)] = max(abs(float(r[5].split()[0])) for r in rows if r[0].startswith("node"))
        S[("static_m", b)] = max(abs(float(r[5].split()[0])) for r in rows if r[0].startswith("member"))
        d.p(f"The far-truss rows ({far['ids']}) equal the near-truss ones in both the report and bridge_sim "
            f"(largest relative difference between the trusses in bridge_sim: {far['dev']:.1e}; the track is on the "
            "centreline). The member areas were derived from these stresses, and the truss geometry and the car weight "
            "fitted to some of these deflections and to the diagonal's reversal (bridge and train notes, section 2), "
            "so this table checks the calibration more than it tests a prediction.")

def sec_tables(d, ctx):
    """Section 4: impact tables."""
    import numpy as np
    ours, S, diffs_all = ctx.ours, ctx.S, ctx.diffs_all
    d("## 4. Impact per member, node and speed (Tables 3–6)", "")
    d.p("Each cell: % impact, R-447 | bridge_sim. \"(c)\": the compression (reversal) side of a member whose static "
        "range has both signs governs; \"—\": dynamic extreme below the static one (negative impact, value in "
        "parentheses for bridge_sim). Far-truss rows follow the near-truss ones as in the report. The dynamic stresses and "
        "deflections beside each impact, in the report's full layout, are in "
        "`results/validation/priest_river/tables.md` and `devils_river/tables.md` (and `table_<ic>.csv`).")
    for b in BRIDGES:
        for ic in ICS:
            tn = TABLE_OF[(b, ic)]
            d(f"### Table {tn}: {BRIDGE_NAMES[b]}, {IC_LABEL[ic]}", "")
            head = ["item", "kind"] + [x for s in SPEEDS for x in (f"{s} mph R-447", f"{s} mph ours")]
            diffs = []
            for what, key in (("member", "members"), ("joint", "nodes")):
                rows = []
                for iid, (st, opp, cells) in report_rows(b, ic, key).items():
                    row = [iid, ours[b].kind_of(iid).replace("_", " ") if what == "member" else "node"]
                    for s, (dyn, imp) in zip(SPEEDS, cells):
                        c = ours[b].cell(ic, s, what, iid)
                        rc = imp_cell(imp) + (" (c)" if imp is not None and reversal_governs(st, dyn) else "")
                        oc = imp_cell(c["impact"]) + (" (c)" if c["sign"] * (1 if c["primary"] > 0 else -1) < 0 else "")
                        row += [rc, oc]
                        if imp is not None and math.isfinite(c["impact"]):
                            diffs.append(c["impact"] - imp)
                    rows.append(row)
                d.t(head, rows)
            diffs_all[(b, ic)] = diffs
            a = np.asarray(diffs)
            S[("cells", b, ic)] = (float(np.mean(a)), float(np.mean(np.abs(a))), int(a.size))
            d.p(f"Over the {a.size} cells with a value on both sides: bridge_sim − R-447 = {np.mean(a):+.2f} points on "
                f"average, mean |difference| {np.mean(np.abs(a)):.2f}, largest {a[np.argmax(np.abs(a))]:+.2f}; "
                f"bridge_sim higher in {(a > 0).sum()} of {a.size}.")

def sec_ranges(d, ctx):
    """Section 5: ranges."""
    ours, S, findings = ctx.ours, ctx.S, ctx.findings
    d("## 5. The ranges of §5.1.1 (members) and §5.1.2 (nodes)", "")
    d.p("Minimum (speed) / maximum (speed) / \"median\" (the mean) over the five speeds, per kind or node group, "
        "negative impacts left out. \"R-447 text\": as printed in §5.1; \"R-447 tables\": recomputed from the "
        "report's Tables 3–6 (a ✗ marks a text value the tables do not give); \"bridge_sim\": ours, the same way.")
    for b in BRIDGES:
        for ic in ICS:
            rows = []
            for kind in KINDS:
                txt = RANGES[(b, ic)][kind]
                rep = series_range(rep_kind_vals(b, ic, kind), SPEEDS)
                our = series_range(kind_vals(ours[b], b, ic, kind), SPEEDS)
                marks = check_range(txt, rep)
                repeated = (b, ic, kind) == ("devils_river", "none", "top_chord") and txt == RANGES[(b, ic)]["end_post"]
                if marks["bad"] and not repeated:
                    findings.append(range_finding(f"§5.1.1 {BRIDGE_NAMES[b]}, {IC_LABEL[ic]}, {KIND_NAMES[kind]}", txt,
                                                  marks, rep, b, ic, "members", REPORT_MEMBERS[b][kind]))
                rows.append([KIND_NAMES[kind], range_text_printed(txt, marks), range_text(rep), range_text(our)])
            d(f"**{BRIDGE_NAMES[b]}, {IC_LABEL[ic]}** (§5.1.1 {'A' if b == 'priest_river' else 'B'}"
              f"{1 if ic == 'none' else 2})", "")
            d.t(["kind", "R-447 text", "R-447 tables", "bridge_sim"], rows)
    for b in BRIDGES:
        rows = []
        for ic in ICS:
            for g in NODE_GROUPS[b]:
                txt = NODE_RANGES[(b, ic)][g]
                rep = series_range(rep_node_vals(b, ic, g), SPEEDS)
                our = series_range(node_vals(ours[b], b, ic, g), SPEEDS)
                marks = check_range(txt, rep)
                if marks["bad"]:
                    findings.append(range_finding(f"§5.1.2 {BRIDGE_NAMES[b]}, node {g}, {IC_LABEL[ic]}", txt, marks, rep,
                                                  b, ic, "nodes", NODE_GROUPS[b][g]))
                rows.append([f"node {g}", IC_LABEL[ic], range_text_printed(txt, marks), range_text(rep), range_text(our)])
        d(f"**{BRIDGE_NAMES[b]}, nodal deflections** (§5.1.2)", "")
        d.t(["node group", "initial conditions", "R-447 text", "R-447 tables", "bridge_sim"], rows)
    d.p(ranges_commentary(ours, kind_vals, rep_kind_vals, S))

def sec_table7(d, ctx):
    """Section 6: Table 7."""
    ours, findings, t7 = ctx.ours, ctx.findings, ctx.t7
    d("## 6. Table 7: maximum analytical impact, AREA limit, field test", "")
    rows = []
    for b in BRIDGES:
        for kind in KINDS:
            ra, rl, rt = TABLE7[b][kind]
            o = t7[(b, kind)]
            rep_max = max((v for vals in rep_kind_vals(b, "none", kind) + rep_kind_vals(b, "bounce_roll", kind)
                           for v in vals if v is not None), default=float("nan"))
            if not close_as_printed(ra, rep_max):
                findings.append(f"Table 7 {BRIDGE_NAMES[b]} {KIND_NAMES[kind]}: {ra} against {rep_max} in Tables 3–6")
            where = f"member {o['member']}, {o['speed']} mph, {o['ic']}" + (", compression side" if o["reversal"] else "")
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], rnum(ra), f4(o["max"]), where, f4(o["main"]), f"{rl:.1f}",
                         f"{o['limit']:.2f}", f"{rt:g}", f"{o['max'] / o['limit'] * 100:.0f} %"])
    d.t(["bridge", "kind", "R-447 max %", "bridge_sim max %", "where (ours)", "ours, main sign only %",
         "AREA R-447 %", "AREA ours %", "test max %", "ours / AREA"], rows)
    d.p("\"Main sign only\": the impact against the larger static extreme (tension in a diagonal), leaving out "
        "the reversal side, whose static value is small (−166 and −323 psi) so that a small dynamic increment is "
        "a large percentage. R-447's own Table 7 mixes both: its Priest River diagonal maximum (20.25 %, member 55 at "
        "30 mph, −200 against −166 psi) is a reversal-side value, its Devil's River one (18.55 %, 5703 against "
        "4811 psi) a tension value. Our AREA limits: `bridge_sim.arema.scenario_limits`, not reduced for the "
        "ballasted deck, as §5.2 does.")
    d.p(arema_paragraph(ours, findings))

def sec_conclusions(d, ctx):
    """Section 7: conclusions."""
    import numpy as np
    ours, S, findings, t7, fine_env = ctx.ours, ctx.S, ctx.findings, ctx.t7, ctx.fine_env
    d("## 7. The report's conclusions 1–4, checked", "")
    d("### Conclusion 1: \"Impact did not necessarily increase with the increase in train speed\"", "")
    d.p("Where the maximum of each kind's curve (both trusses) occurs: the speed conclusion 1 names, the speed "
        "Tables 3–6 give, ours at the five speeds, and ours over the fine sweep (20–80 mph and 30–70 mph, "
        "1 mph steps). ✗: the text does not match the report's own tables.")
    at_top = {"report": 0, "ours": 0, "fine": 0}
    n_series = 0
    c1_match = 0
    for ic in ICS:
        rows = []
        quotes = []
        for b in BRIDGES:
            said, words = CONCLUSION1[(b, ic)]
            quotes.append(f"> {'A' if b == 'priest_river' else 'B'}. {BRIDGE_NAMES[b]}: {words}")
            for kind in KINDS:
                renv = envelope(rep_kind_vals(b, ic, kind))
                oenv = envelope(kind_vals(ours[b], b, ic, kind))
                rmax = argmax_speeds(renv, SPEEDS)
                omax = argmax_speeds(oenv, SPEEDS)
                fs, fy = fine_env[(b, ic, kind)]
                fmax = argmax_speeds(fy, fs)
                inner = [(s, y) for s, y in zip(fs, fy) if 30 <= s <= 70]
                fmax_in = argmax_speeds([y for _, y in inner], [s for s, _ in inner])
                ok = set(said[kind]) & set(rmax)
                if not ok:
                    findings.append(f"Conclusion 1 ({IC_LABEL[ic]}), {BRIDGE_NAMES[b]} {KIND_NAMES[kind]}: maximum "
                                    f"said to be at {speeds_text(said[kind])}; Table {TABLE_OF[(b, ic)]} has it at "
                                    f"{speeds_text(rmax)} ({f4(max(renv))} %)")
                n_series += 1
                c1_match += bool(set(omax) & set(rmax))
                at_top["report"] += rmax == [70]
                at_top["ours"] += omax == [70]
                at_top["fine"] += fmax == [80]
                rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], speeds_text(said[kind]) + ("" if ok else " ✗"),
                             f"{speeds_text(rmax)} ({f4(max(renv))})", f"{speeds_text(omax)} ({f4(np.nanmax(oenv))})",
                             f"{speeds_text(fmax_in)} ({f4(max(y for _, y in inner))})",
                             f"{speeds_text(fmax)} ({f4(np.nanmax(fy))})"])
        d(f"**{IC_LABEL[ic].capitalize()}** (conclusion 1 {'i' if ic == 'none' else 'ii'}):", "")
        for q in quotes:
            d(q, ">")
        d.lines[-1] = ""
        d.t(["bridge", "kind", "conclusion 1 says", "R-447 tables", "ours, 5 speeds", "ours, 30–70 mph",
             "ours, 20–80 mph"], rows)
    mono = monotonic_count(fine_env)
    S["c1"] = (c1_match, n_series)
    d.p(f"Verdict. The report's curves peak at the highest speed (70 mph) in {at_top['report']} of {n_series} "
        f"(bridge, initial condition, kind) series; ours in {at_top['ours']} of {n_series} at the five speeds, and "
        f"{at_top['fine']} of {n_series} fine-sweep curves peak at 80 mph. Of the {mono['n']} fine-sweep curves "
        f"(20–80 mph), {mono['mono']} never decrease by more than 1 point from one speed to the next; the median "
        f"curve has {mono['med_peaks']} local maxima above its neighbours by 1 point or more. "
        + ("So in bridge_sim too impact does not simply grow with speed: it rises and falls as the passage times of "
           "the axle groups over the panels and the span move in and out of phase with the bridge and vehicle modes. "
           if 2 * mono["mono"] < mono["n"] else "Most bridge_sim curves do grow with speed. ")
        + (f"The speeds at which the maxima fall, however, are mostly not the report's ({c1_match} of {n_series} "
           "agree at the five speeds): they depend on the frequencies, i.e. on the inputs of section 2."
           if 2 * c1_match < n_series else
           f"The speeds of the maxima agree with the report's tables in {c1_match} of {n_series} series."))

    d("### Conclusion 2: \"initial conditions ... generally magnified appreciably the resulting impact\"", "")
    rows = []
    mag = {"report": 0, "ours": 0, "fine": 0, "n": 0}
    for b in BRIDGES:
        for kind in KINDS:
            r0 = max(v for vals in rep_kind_vals(b, "none", kind) for v in vals if v is not None)
            r1 = max(v for vals in rep_kind_vals(b, "bounce_roll", kind) for v in vals if v is not None)
            rm0 = series_range(rep_kind_vals(b, "none", kind), SPEEDS)["mean"]
            rm1 = series_range(rep_kind_vals(b, "bounce_roll", kind), SPEEDS)["mean"]
            o0 = np.nanmax(kind_vals(ours[b], b, "none", kind))
            o1 = np.nanmax(kind_vals(ours[b], b, "bounce_roll", kind))
            om0 = series_range(kind_vals(ours[b], b, "none", kind), SPEEDS)["mean"]
            om1 = series_range(kind_vals(ours[b], b, "bounce_roll", kind), SPEEDS)["mean"]
            fm0 = np.nanmean(fine_env[(b, "none", kind)][1])
            fm1 = np.nanmean(fine_env[(b, "bounce_roll", kind)][1])
            mag["n"] += 1
            mag["report"] += rm1 > rm0
            mag["ours"] += om1 > om0
            mag["fine"] += fm1 > fm0
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{f2(r0)} → {f2(r1)}", f"{f2(rm0)} → {f2(rm1)}",
                         f"{f2(o0)} → {f2(o1)}", f"{f2(om0)} → {f2(om1)}", f"{f2(fm0)} → {f2(fm1)}"])
    d.t(["bridge", "kind", "R-447 max, none → IC", "R-447 mean", "ours max", "ours mean", "ours mean of fine curve"], rows)
    S["c2"] = mag
    d.p(f"Verdict. With the initial conditions the mean impact of a kind grows in {mag['report']} of {mag['n']} cases "
        f"in the report, in {mag['ours']} of {mag['n']} in ours at the five speeds and in {mag['fine']} of {mag['n']} "
        "over the fine sweep (mean of the 20–80 mph envelope). Conclusion 2 holds in bridge_sim"
        + (" without exception." if mag["ours"] == mag["n"] and mag["fine"] == mag["n"] else
           " for most kinds; see the table for the exceptions."))

    d("### Conclusion 3: hangers; the test maxima between the two model cases", "")
    rows = []
    c3_same = c3_n = 0
    for b in BRIDGES:
        for kind in KINDS:
            test = TABLE7[b][kind][2]
            # the diagonals on the tension side, as §5.2 compares them (section 6)
            main = kind == "diagonal"
            r0, r1 = (rep_main_max(b, ic, kind) if main else
                      max(v for vals in rep_kind_vals(b, ic, kind) for v in vals if v is not None) for ic in ICS)
            o0 = float(np.nanmax(kind_vals(ours[b], b, "none", kind, main_sign=main)))
            o1 = float(np.nanmax(kind_vals(ours[b], b, "bounce_roll", kind, main_sign=main)))

            def where(lo, hi):
                return "between" if lo <= test <= hi else ("above both" if test > max(lo, hi) else
                                                            "below both" if test < min(lo, hi) else "between")
            rw = where(r0, r1)
            said_exc = (b, kind) in CONCLUSION3_EXCEPTIONS
            if (rw != "between") != said_exc:
                findings.append(f"Conclusion 3: the {BRIDGE_NAMES[b]} {KIND_NAMES[kind]} test maximum ({test:g} %) is "
                                f"{rw} the model maxima without / with initial conditions in Tables 3–6 "
                                f"({f2(r0)} / {f2(r1)} %), " + ("but it is named as an exception" if said_exc else
                                                                 "which the conclusion does not name as an exception"))
            c3_same += rw == where(o0, o1)
            c3_n += 1
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{test:g}", f"{f2(r0)} / {f2(r1)}", rw,
                         f"{f2(o0)} / {f2(o1)}", where(o0, o1)])
    S["c3"] = (c3_same, c3_n)
    d.p("\"The maximum test values were intermediate between the model's without-initial-conditions and "
        "with-initial-conditions maximum values, except in the cases of the bottom chord of the Priest River Bridge "
        "and the hangers of the Devil's River Bridge\" (diagonals on the tension side, as §5.2 compares them):")
    d.t(["bridge", "kind", "test max %", "R-447 max none / IC", "test is", "ours max none / IC", "test is (ours)"], rows)
    d.p(hanger_paragraph(ours, fine_env, rep_kind_vals, S))
    plain = ("Like R-447, bridge_sim models the hangers as pin-ended axial members: the bending from their offset end "
             "connections, which the field tests measured (hanger stresses 40–50 % above the calculated ones, §4.3), is "
             "not in either model, so the first sentence of conclusion 3 applies to bridge_sim unchanged.")
    d.p(plain)

    d("### Conclusion 4: \"The maximum analytical values were well within the AREA's specified limits\"", "")
    rows = []
    c4 = {"five": [], "five_main": [], "fine_in": [], "fine_in_main": [], "fine": [], "fine_main": []}
    for b in BRIDGES:
        for kind in KINDS:
            ra, rl, _ = TABLE7[b][kind]
            o = t7[(b, kind)]
            lim = o["limit"]
            vals = {}
            for key, env_key in (("fine", kind), ("fine_main", kind + "_main")):
                fs, _ = fine_env[(b, ICS[0], kind)]
                allv = [y for ic in ICS for s_, y in zip(*fine_env[(b, ic, env_key)])]
                inner = [y for ic in ICS for s_, y in zip(*fine_env[(b, ic, env_key)]) if 30 <= s_ <= 70]
                vals[key] = np.nanmax(allv)
                vals[key.replace("fine", "fine_in")] = np.nanmax(inner)
            vals["five"], vals["five_main"] = o["max"], o["main"]
            for key, v in vals.items():
                if v > lim:
                    c4[key].append((b, kind, v / lim * 100))
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{ra / rl * 100:.0f} %",
                         f"{vals['five'] / lim * 100:.0f} %", f"{vals['five_main'] / lim * 100:.0f} %",
                         f"{vals['fine_in'] / lim * 100:.0f} %", f"{vals['fine_in_main'] / lim * 100:.0f} %",
                         f"{vals['fine'] / lim * 100:.0f} %", f"{vals['fine_main'] / lim * 100:.0f} %"])
    d.p("Maximum impact as a share of the AREA limit of its kind; \"main\": against the larger static extreme only "
        "(section 6).")
    d.t(["bridge", "kind", "R-447", "ours, 5 speeds", "ours, 5 speeds, main", "ours, 30–70 mph", "ours, 30–70 mph, main",
         "ours, 20–80 mph", "ours, 20–80 mph, main"], rows)
    S["c4"] = c4
    d.p(conclusion4_paragraph(c4, S))

def sec_fine(d, ctx):
    """Section 8: fine sweep."""
    import numpy as np
    ours, fine, S, t7, fine_env = ctx.ours, ctx.fine, ctx.S, ctx.t7, ctx.fine_env
    img_dir, rel_img = ctx.img_dir, ctx.rel_img
    d("## 8. Between the report's speeds: the fine sweep (every 1 mph, 20–80 mph)", "")
    d.p("§5.1: \"it is entirely possible that maximum values may have occurred at some particular speed in the "
        "interval between any two discrete speed values\". Per kind (both trusses) and initial condition: the "
        "maximum over the report's five speeds, over every 1 mph from 30 to 70 mph, and over 20–80 mph (all from the "
        "fine sweep). The diagonals are listed twice: governing sign (as the report's tables) and main (tension) "
        "sign only.")
    rows = []
    gains = []
    for b in BRIDGES:
        keys = [k for kind in KINDS for k in ([kind, kind + "_main"] if kind == "diagonal" else [kind])]
        for kind in keys + ["node" + g for g in NODE_GROUPS[b]]:
            for ic in ICS:
                fs, fy = fine_env[(b, ic, kind)]
                five = [(y, s_) for s_, y in zip(fs, fy) if s_ in SPEEDS]
                inner = [(y, s_) for s_, y in zip(fs, fy) if 30 <= s_ <= 70]
                allp = [(y, s_) for s_, y in zip(fs, fy)]
                m5, mi, ma = max(five), max(inner), max(allp)
                if not kind.endswith("_main"):
                    gains.append((mi[0] - m5[0], b, kind, ic))
                rows.append([BRIDGE_NAMES[b], env_name(kind), IC_LABEL[ic], f"{f2(m5[0])} at {m5[1]:g}",
                             f"{f2(mi[0])} at {mi[1]:g}", f"{f2(ma[0])} at {ma[1]:g}", f2(mi[0] - m5[0], True)])
    d.t(["bridge", "kind / node", "initial conditions", "max at 5 speeds % (mph)", "max 30–70 mph", "max 20–80 mph",
         "30–70 gain (points)"], rows)
    g = sorted(gains, reverse=True)
    big = [x for x in g if x[0] > 1.0]
    S["fine_gain_median"] = float(np.median([x[0] for x in g]))
    S["fine_gain_big"] = (len(big), len(g))
    d.p(f"Between the report's speeds the maximum is higher by {f2(S['fine_gain_median'])} points (median over the "
        f"{len(g)} curves), by more than 1 point in {len(big)} of them; the largest gains are "
        + ", ".join(f"{f2(x[0])} points ({BRIDGE_NAMES[x[1]]}, {env_name(x[2])}, {IC_LABEL[x[3]]})" for x in g[:3])
        + ". The report's warning is borne out: 10 mph steps miss much of the peaks, which are only a few mph wide "
        "(plots below). The largest values of all are on the reversal side of the diagonals, where the dynamic "
        "oscillation of the member force at the moment the static force is near its small compressive extreme "
        "exceeds that extreme itself: see the time-step check below.")
    S["rev5"] = max(t7[(b, "diagonal")]["max"] for b in BRIDGES)
    S["rev_max"] = max(np.nanmax(fine_env[(b, ic, "diagonal")][1]) for b in BRIDGES for ic in ICS)
    conv = convergence_rows(ctx)
    d.t(["bridge", "case", "member", "static min psi", "dt = 1 ms", *[f"dt = {dt * 1e3:g} ms" for dt in CONVERGENCE_DT]],
        conv)
    d.p("Time-step check of the largest reversal-side impact of each fine sweep (dynamic minimum stress in psi and "
        "the compression impact in %). " + convergence_text(conv))
    consistency = five_vs_fine(ours, fine)
    d.p(f"(The five-speed runs and the fine sweep at 30, 40, …, 70 mph agree to {consistency:.1e} points of impact: "
        "different batching of the cases, same results.)")
    d.p("Plots: bridge_sim every 1 mph (lines), R-447's five points (squares; none where both trusses print '---'), "
        "the AREA limit and the field-test "
        "maximum of the kind; the shaded band is the report's speed range. For the diagonals the solid lines are the "
        "main (tension) sign, the thin dotted lines the governing sign (reversal side included; the axis may cut "
        "them off, values in the table above).")
    for b in BRIDGES:
        d(f"**{BRIDGE_NAMES[b]}**", "")
        for kind in KINDS:
            renv = {ic: envelope(rep_kind_vals(b, ic, kind)) for ic in ICS}
            fdat = {ic: fine_env[(b, ic, kind + ("_main" if kind == "diagonal" else ""))] for ic in ICS}
            extra = {ic: fine_env[(b, ic, kind)] for ic in ICS} if kind == "diagonal" else None
            name = f"{b}_fine_{kind}.png"
            plot_fine_kind(img_dir / name, b, kind, fdat, renv, t7[(b, kind)]["limit"], TABLE7[b][kind][2], extra)
            d(f"![{BRIDGE_NAMES[b]} {KIND_NAMES[kind]}: impact against speed]({rel_img / name})", "")
        groups = list(NODE_GROUPS[b])
        name = f"{b}_fine_nodes.png"
        plot_fine_nodes(img_dir / name, b, groups, {g_: {ic: fine_env[(b, ic, "node" + g_)] for ic in ICS} for g_ in groups},
                        {g_: {ic: envelope(rep_node_vals(b, ic, g_)) for ic in ICS} for g_ in groups})
        d(f"![{BRIDGE_NAMES[b]} nodes: deflection impact against speed]({rel_img / name})", "")

def sec_histories(d, ctx):
    """Section 9: time histories."""
    img_dir, rel_img = ctx.img_dir, ctx.rel_img
    d("## 9. Time histories against the static influence line", "")
    d.p("From the sweep report (`bridge_sim.report.plot_histories`): the hanger and the midspan node of each bridge, "
        "at the speed and initial condition (of the five-speed scenario) where their impact is largest; the static "
        "curve is the quasi-static pass of the same train mapped to time (t = s / v).")
    out_root = ROOT / "results" / "validation"
    for b in BRIDGES:
        plots = sorted((out_root / SCENARIOS[b][0] / "plots").glob("history_*.png"))
        if len(plots) != 2:
            raise SystemExit(f"{b}: expected two history plots, found {[p.name for p in plots]}")
        for p in plots:
            kind = "member" if "member" in p.name else "node"
            name = f"{b}_history_{kind}.png"
            shutil.copyfile(p, img_dir / name)
            d(f"![{BRIDGE_NAMES[b]} {p.stem.replace('_', ' ')}]({rel_img / name})", "")

def sec_sensitivity(d, ctx):
    """Section 10: numerics and inputs."""
    import numpy as np
    ours, var, S, t7, diffs_all = ctx.ours, ctx.var, ctx.S, ctx.t7, ctx.diffs_all
    d("## 10. Sensitivity: numerical choices and two unknown inputs", "")
    d.p("R-447 solved the condensed (vertical-DOF) system by central differences (§3, §6) with a time step it does "
        "not give. The five-speed scenarios were rerun with " + "; ".join(f"**{k}**: {v[1]}" for k, v in VARIANTS.items())
        + "; and, to see what the unknown inputs can do, with " + "; ".join(f"**{k}**: {v}" for k, v in PERTURBATIONS.items())
        + " (fixed in advance; not fitted). For each: the largest impact of each kind (five speeds, both initial "
        "conditions, governing sign, a static extreme below 2.5 % of the other taken as no reversal) and the mean change "
        "of the kind's cells against the baseline (main sign), in points.")
    names = list(VARIANTS) + list(PERTURBATIONS)
    srcs = {(b, n): var[(b, n)] for b in BRIDGES for n in names}
    rows = []
    sens = {n: [] for n in names}
    for b in BRIDGES:
        for kind in KINDS:
            row = [BRIDGE_NAMES[b], KIND_NAMES[kind], f4(t7[(b, kind)]["max"])]
            for n in names:
                src = srcs[(b, n)]
                vm = max(src.robust_impact(ic, s_, "member", i) for ic in ICS for s_ in SPEEDS
                         for i in REPORT_MEMBERS[b][kind])
                ch = [abs(src.main_sign_impact(ic, s_, i) - ours[b].main_sign_impact(ic, s_, i))
                      for ic in ICS for s_ in SPEEDS for i in REPORT_MEMBERS[b][kind]]
                sens[n] += ch
                row += [f4(vm), f"{np.mean(ch):.2f}"]
            rows.append(row)
        for g_ in NODE_GROUPS[b]:
            js = NODE_GROUPS[b][g_]
            row = [BRIDGE_NAMES[b], f"node {g_}", f4(max(ours[b].impact(ic, s_, "joint", j) for ic in ICS for s_ in SPEEDS
                                                          for j in js))]
            for n in names:
                src = srcs[(b, n)]
                vm = max(src.impact(ic, s_, "joint", j) for ic in ICS for s_ in SPEEDS for j in js)
                ch = [abs(src.impact(ic, s_, "joint", j) - ours[b].impact(ic, s_, "joint", j))
                      for ic in ICS for s_ in SPEEDS for j in js]
                row += [f4(vm), f"{np.mean(ch):.2f}"]
            rows.append(row)
    head = ["bridge", "kind", "max % (baseline)"]
    for n in names:
        head += [f"max % ({n})", f"mean change ({n})"]
    d.t(head, rows)
    spread = float(np.mean([abs(x) for dd in diffs_all.values() for x in dd]))
    S["sens"] = {n: float(np.mean(v)) for n, v in sens.items()}
    S["spread"] = spread
    d.p("Mean change of a designated member's main-sign impact over all its cells: "
        + "; ".join(f"{n} {S['sens'][n]:.2f} points" for n in names)
        + f". For comparison, the mean |bridge_sim − R-447| over the cells of Tables 3–6 is {spread:.2f} points. "
        + numerics_paragraph(S))

def sec_differences(d, ctx):
    """Section 11: differences and why."""
    ours, S, findings, diffs_all = ctx.ours, ctx.S, ctx.findings, ctx.diffs_all
    d("## 11. Where the reproduction differs from R-447, and why", "")
    d(*differences_section(S, diffs_all), "")
    d("### What looked like errors in R-447, by root cause", "")
    d.p("Found by recomputing the report's text and Table 7 from its Tables 3–6 (this script), unless marked "
        "otherwise, and grouped by what caused them: a misreading of the scanned text (OCR), an error in the report "
        "itself, or not an error at all. None of them is used to correct the comparison above, which takes the tables "
        "as printed.")
    findings = internal_consistency_findings() + findings + extra_findings(ours)
    findings = list(dict.fromkeys(findings))
    d(*root_cause_lines(findings, S), "")

def table_stats(src, b, ic):
    """|ours − R-447| over the cells of the table of (bridge, ic) that have a value on both sides:
    (median, worst, mean, n). Ours: the governing impact, a static extreme below REVERSAL_FLOOR of the
    other counted as no reversal (Ours.robust_impact; the same as the governing one for the full model)."""
    import numpy as np
    diffs = []
    for what, key in (("member", "members"), ("joint", "nodes")):
        for iid, (_, _, cells) in report_rows(b, ic, key).items():
            for sp, (_, imp) in zip(SPEEDS, cells):
                v = src.robust_impact(ic, sp, what, iid)
                if imp is not None and math.isfinite(v):
                    diffs.append(v - imp)
    a = np.abs(diffs)
    return float(np.median(a)), float(a.max()), float(a.mean()), int(a.size)


def near_far(src, b, ic):
    """Correlation of (near − far truss) impact, ours against R-447's, over the rows and speeds of the
    table (b, ic), and the share of cells where the same truss is higher."""
    import numpy as np
    ours, rep = [], []
    for what, key, off in (("member", "members", FAR_MEMBER_OFFSET[b]), ("joint", "nodes", FAR_JOINT_OFFSET[b])):
        rows = report_rows(b, ic, key)
        for iid in rows:
            far = str(int(iid) + off)
            if far not in rows:
                continue
            for k, sp in enumerate(SPEEDS):
                rn, rf = rows[iid][2][k][1], rows[far][2][k][1]
                if rn is None or rf is None:
                    continue
                rep.append(rn - rf)
                ours.append(src.robust_impact(ic, sp, what, iid) - src.robust_impact(ic, sp, what, far))
    ours, rep = np.array(ours), np.array(rep)
    return float(np.corrcoef(ours, rep)[0, 1]), float(np.mean(np.sign(ours) == np.sign(rep))), int(rep.size)


def sec_initial_conditions(d, ctx):
    """Section 1, continued: which way the initial conditions point, and the roll sign."""
    d("### The sense of the initial conditions", "")
    d.p("R-447 eq. (5), F = Mu(g − v̈b) + ky(yb ± li·φb ± b·θb − vb) + Ms·g, makes the contact force grow with "
        "yb − vb, and vb, the deflection under the wheel, is down positive in its tables: the report's vertical axis "
        "points down, and its \"1/2 in. bounce\" (§5) is a downward displacement of the body that compresses the "
        "springs and loads the wheels at entry. The scenarios now say so (`convention: r447`, docs/scenarios.md); "
        "until issue 9 they applied the 0.5 in upward (bridge_sim's own sense), which unloads the wheels. The "
        "report gives no sign for b in eq. (5) (\"the sign on li and b must be consistent with the pitch and roll "
        "movements\"), and its figures of the vehicle are not legible in the text, so the roll's sign was decided "
        "from its Tables 4 and 6, whose near- and far-truss rows differ only through the roll: both senses were "
        "run with the downward bounce, and the one whose near-minus-far differences follow the report's is kept. "
        "R-447's positive roll lowers the near-truss side (the near truss is loaded first):")
    rows = []
    for b in BRIDGES:
        ic = "bounce_roll"
        for label, src in (("lowers the near-truss side (kept)", ctx.ours[b]),
                           ("lowers the far-truss side", ctx.var[(b, "roll_reversed")])):
            med, worst, mean, n = table_stats(src, b, ic)
            r, agree, m = near_far(src, b, ic)
            rows.append([BRIDGE_NAMES[b], f"Table {TABLE_OF[(b, ic)]}", label, f2(med), f2(worst), f2(mean),
                         f"{r:+.2f}", f"{agree * 100:.0f} % of {m}"])
    d.t(["bridge", "table", "positive roll", "median abs. difference", "worst", "mean", "near − far correlation",
         "same truss higher"], rows)
    ctx.S["roll"] = rows
    d.p("With the roll the other way round the near-minus-far pattern is the report's mirror image (correlation "
        "of the opposite sign), so the reading is not a fine choice between close alternatives.")


def tension_side_max(b, kind):
    """The report's largest impact of a kind on the main (tension for a diagonal) side: (%, member,
    speed) over Tables 3-6, the cells where the reversal side governs left out."""
    best = None
    for ic in ICS:
        rows = report_rows(b, ic, "members")
        for i in REPORT_MEMBERS[b][kind]:
            st, _, cells = rows[str(i)]
            for sp, (dyn, imp) in zip(SPEEDS, cells):
                if imp is not None and not reversal_governs(st, dyn) and (best is None or imp > best[0]):
                    best = (imp, i, sp)
    return best


def sec_tension_side(d, ctx):
    """Section 6, continued: §5.2's percentages are on the tension side."""
    rows = []
    for b in BRIDGES:
        sec = SEC52[b]
        for kind in KINDS:
            v, i, sp = tension_side_max(b, kind)
            _, lim, test = TABLE7[b][kind]
            o = ctx.t7[(b, kind)]
            said = sec["differences"].get(kind)
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{f4(v)} (member {i}, {sp} mph)", f"{v / lim * 100:.0f} %",
                         f"{(v - test) / test * 100:.0f} %", "—" if said is None else f"{said} %",
                         f4(o["main"]), f"{o['main'] / o['limit'] * 100:.0f} %", f"{(o['main'] - test) / test * 100:.0f} %"])
    d.p("§5.2 compares on the main (tension) side: its \"68 % (or lower) of the specified AREA limits\" and the Priest "
        "River diagonals' \"difference was 171 %\" follow from the diagonal's largest tension-side value, member 55's "
        "16.80 % at 70 mph (16.80 / 24.7 = 68 %, (16.80 − 6.2) / 6.2 = 171 %), not from Table 7's 20.25 %, which is a "
        "compression-side value. Devil's River's 81 % and 108 % are its Table 7 diagonal value, a tension-side one "
        "already. The same comparison, per kind, with ours on the main sign:")
    d.t(["bridge", "kind", "R-447 max, main sign %", "of AREA", "(model − test) / test", "§5.2 says",
         "ours, main sign %", "of AREA", "(ours − test) / test"], rows)
    ctx.S["tension_share"] = {b: max(float(r[3].rstrip(" %")) for r in rows if r[0] == BRIDGE_NAMES[b]) for b in BRIDGES}
    ctx.S["tension_share_ours"] = {b: max(float(r[7].rstrip(" %")) for r in rows if r[0] == BRIDGE_NAMES[b])
                                   for b in BRIDGES}


def speed_correlation(ours_vals, rep_vals):
    """Pearson correlation of impact against speed, ours against the report's, over the speeds where
    both have a value (at least three, and neither constant); NaN otherwise."""
    import numpy as np
    pts = [(o, r) for o, r in zip(ours_vals, rep_vals) if r is not None and o is not None and math.isfinite(o)]
    if len(pts) < 3:
        return float("nan")
    a = np.array(pts, float)
    if np.ptp(a[:, 0]) == 0 or np.ptp(a[:, 1]) == 0:
        return float("nan")
    return float(np.corrcoef(a[:, 0], a[:, 1])[0, 1])


def sec_trends(d, ctx):
    """Section 4, continued: per row, does impact rise and fall with speed as in the report?"""
    import numpy as np
    d("### Speed trends per row", "")
    d.p("Per row of Tables 3–6: the correlation, over the five speeds, of our impact against the report's (+1: "
        "the same rise and fall with speed, 0: unrelated, −1: opposite; \"—\" where fewer than three speeds have a "
        "value on both sides). A cell-by-cell difference can be large while the trend agrees, and the other way round.")
    summary = {}
    for b in BRIDGES:
        rows = []
        for what, key in (("member", "members"), ("joint", "nodes")):
            for iid in report_rows(b, "none", key):
                row = [iid, ctx.ours[b].kind_of(iid).replace("_", " ") if what == "member" else "node"]
                for ic in ICS:
                    rep = [c[1] for c in report_rows(b, ic, key)[iid][2]]
                    ours = [ctx.ours[b].impact(ic, sp, what, iid) for sp in SPEEDS]
                    r = speed_correlation(ours, rep)
                    summary.setdefault((b, ic), []).append(r)
                    row.append("—" if not math.isfinite(r) else f"{r:+.2f}")
                rows.append(row)
        d(f"**{BRIDGE_NAMES[b]}**", "")
        d.t(["item", "kind"] + [f"Table {TABLE_OF[(b, ic)]} ({IC_LABEL[ic]})" for ic in ICS], rows)
    parts = []
    for (b, ic), rs in summary.items():
        ok = [r for r in rs if math.isfinite(r)]
        ctx.S[("trend", b, ic)] = (float(np.median(ok)), sum(r > 0.5 for r in ok), sum(r < 0 for r in ok), len(ok))
        m, good, neg, n = ctx.S[("trend", b, ic)]
        parts.append(f"Table {TABLE_OF[(b, ic)]}: median {m:+.2f}, above +0.5 in {good} of {n} rows, negative in {neg}")
    d.p("Summary: " + "; ".join(parts) + ".")


STAGES = ("before", "ic_sign", "geometry", "condensation")


def stage_sources(ctx, b):
    """[(stage, what it is, Ours)] of the before/after comparison of issue 9."""
    v = ctx.var
    if b == "priest_river":
        return [("before", "initial conditions up (bridge_sim's sense), 16-joint truss, full model", v[(b, "before")]),
                ("ic_sign", "initial conditions in R-447's sense (the primary model now)", ctx.ours[b]),
                ("geometry", "18-joint Warren with vertical end posts (variant, not adopted)", v[(b, "geometry_variant")]),
                ("condensation", "Guyan (static) condensation (not adopted)", v[(b, "guyan")]),
                ("condensation", "iterated IRS (dynamic) condensation (not adopted)", v[(b, "irs")]),
                ("couplers", COUPLERS_ROW, v[(b, "couplers")]),
                ("couplers", COUPLERS_AT_ONCE_ROW, v[(b, "couplers_at_once")]),
                ("final", "primary model: R-447's sense, 16-joint truss, full model", ctx.ours[b])]
    return [("before", "initial conditions up (bridge_sim's sense), 28 + 8 × 30.5 + 28 ft panels, full model",
             v[(b, "before")]),
            ("ic_sign", "initial conditions in R-447's sense, 28 + 8 × 30.5 + 28 ft panels (now a variant)",
             v[(b, "geometry_variant")]),
            ("geometry", "ten equal 30.15 ft panels on 301.5 ft (adopted)", ctx.ours[b]),
            ("condensation", "Guyan (static) condensation (not adopted)", v[(b, "guyan")]),
            ("condensation", "iterated IRS (dynamic) condensation (not adopted)", v[(b, "irs")]),
            ("couplers", COUPLERS_ROW, v[(b, "couplers")]),
            ("couplers", COUPLERS_AT_ONCE_ROW, v[(b, "couplers_at_once")]),
            ("final", "primary model: R-447's sense, equal panels, full model", ctx.ours[b])]


def sec_changes(d, ctx):
    """Section 10, continued: the figures before and after each change of issue 9."""
    d("### Before and after the changes of issue 9", "")
    d.p("Per table, |bridge_sim − R-447| over its cells (median, worst, mean, in points of impact), for the model "
        "as it was, after each change, and for the readings tried but not adopted. All at the five speeds, Newmark, "
        "dt = 1 ms; a static extreme below 2.5 % of the other counts as no reversal (the smallest real one in the "
        "report's tables is member 22's 4.2 %; for the full model this is the governing sign of section 4, and every "
        "reduction has the full model's statics, docs/scenarios.md).")
    rows = []
    for b in BRIDGES:
        for stage, what, src in stage_sources(ctx, b):
            cells = []
            for ic in ICS:
                med, worst, mean, n = table_stats(src, b, ic)
                ctx.S.setdefault(("stage", b, ic), []).append((stage, what, med, worst, mean))
                cells += [f"{f2(med)} / {f2(worst)} / {f2(mean)}"]
            rows.append([BRIDGE_NAMES[b], stage.replace("_", " "), what, *cells])
    d.t(["bridge", "stage", "model", *[f"Tables {'3/5' if ic == 'none' else '4/6'}: median / worst / mean"
                                       for ic in ICS]], rows)
    d.p("The initial-condition sign is the change that matters: with the report's downward bounce and its roll, the "
        "with-initial-condition tables come much closer (the tables without initial conditions do not change). The "
        "Priest River hangers at 70 mph, which the report prints '---' (dynamic below static, §5.1.1 A2 iii), "
        "go from " + ", ".join(f"{f2(ctx.var[('priest_river', 'before')].impact('bounce_roll', 70, 'member', i))} %"
                                for i in REPORT_MEMBERS["priest_river"]["hanger"])
        + " (members 15, 48) to " + ", ".join(f"{f2(ctx.ours['priest_river'].impact('bounce_roll', 70, 'member', i))} %"
                                              for i in REPORT_MEMBERS["priest_river"]["hanger"])
        + "; Devil's River's (members 21, 58; '---' and 0.85 % in Table 6) from "
        + ", ".join(f"{f2(ctx.var[('devils_river', 'before')].impact('bounce_roll', 70, 'member', i))} %"
                    for i in REPORT_MEMBERS["devils_river"]["hanger"])
        + " to " + ", ".join(f"{f2(ctx.ours['devils_river'].impact('bounce_roll', 70, 'member', i))} %"
                             for i in REPORT_MEMBERS["devils_river"]["hanger"]) + ".")
    d.p(geometry_paragraph(ctx))
    d.p(condensation_paragraph(ctx))
    d.p(couplers_paragraph(ctx))


COUPLERS_ROW = ("universal joints between the cars (§2.2), each car's initial condition at its own entry, the "
                "joint taking up the jump over 1.5 m (the default), primary model otherwise")
COUPLERS_AT_ONCE_ROW = "the same, the joint taking the jump at once (`coupler_ramp: 0`, not adopted)"
SOFT_COUPLER = {"couplers": "universal_joint", "coupler_stiffness": "1 N/m"}
# Measured on main 03d72bb, where every car of a coupled train got its initial condition when the first
# of them entered (issue 20): Tables 4 and 6, median |bridge_sim - R-447|, stiff joint and a 1 N/m one.
ALL_AT_FIRST_ENTRY = {"stiff": (4.23, 6.12), "soft": (5.63, 6.28)}


def couplers_paragraph(ctx):
    """The R-447 tables with and without couplers (issue 9 §4, issue 20)."""
    parts, soft = [], []
    for b in BRIDGES:
        cells = []
        for ic in ICS:
            without = table_stats(ctx.ours[b], b, ic)
            coupled = table_stats(ctx.var[(b, "couplers")], b, ic)
            at_once = table_stats(ctx.var[(b, "couplers_at_once")], b, ic)
            cells.append(f"Table {TABLE_OF[(b, ic)]} median / worst {f2(without[0])} / {f2(without[1])} without, "
                         f"{f2(coupled[0])} / {f2(coupled[1])} with ({f2(at_once[0])} / {f2(at_once[1])} taking the "
                         f"jump at once)")
            if ic == "bounce_roll":
                soft.append(f"Table {TABLE_OF[(b, ic)]} {f2(table_stats(ctx.var[(b, 'couplers_soft')], b, ic)[0])}")
        hangers = ", ".join(f"{f2(ctx.var[(b, 'couplers')].impact('bounce_roll', 70, 'member', i))} %"
                            for i in REPORT_MEMBERS[b]["hanger"])
        parts.append(f"{BRIDGE_NAMES[b]}: " + "; ".join(cells) + f" (hangers at 70 mph with couplers: {hangers})")
    return ("Couplers (§2.2: the report joins adjacent vehicles by universal joints; `couplers: universal_joint`, "
            "bridge_sim/couplers.py, a stiff vertical spring at the coupler points midway in each gap; each car gets "
            "the initial condition when its own first axle enters, as §5 says, and the joint between it and the car "
            "ahead takes up the jump of its stretch over `solver.coupler_ramp`, 1.5 m by default, docs/scenarios.md). "
            + "; ".join(parts) + ". A joint of 1 N/m, which carries next to nothing, gives the uncoupled medians, as "
            "it must: " + ", ".join(soft) + f". On main 03d72bb every car of a coupled train got its initial condition "
            f"when the first of them entered: Tables 4 and 6 had medians {ALL_AT_FIRST_ENTRY['stiff'][0]:.2f} and "
            f"{ALL_AT_FIRST_ENTRY['stiff'][1]:.2f} with the stiff joint, {ALL_AT_FIRST_ENTRY['soft'][0]:.2f} and "
            f"{ALL_AT_FIRST_ENTRY['soft'][1]:.2f} with the 1 N/m one. The primary scenarios stay uncoupled, as they "
            "were calibrated; the rows 'couplers' in the table above are the same model with the joints.")


def geometry_paragraph(ctx):
    """The geometry readings tried: statics and impacts."""
    from bridge_sim.static import static_pass
    from bridge_sim.coupling import travel_distance
    from bridge_sim.vehicles import build_fleet
    out = []
    for b in BRIDGES:
        o_p, o_v = ctx.ours[b], ctx.var[(b, "geometry_variant")]
        worst = []
        for o in (o_p, o_v):
            fleet, layout = build_fleet(o.sc)
            st = static_pass(o.model, fleet, layout, travel_distance(layout, o.model.deck_x))
            members, nodes = r447_data.statics(b)
            dev = [abs(st.joint_max[o.model.joint_ids.index(j)] / 0.0254 / v - 1) * 100 for j, v in nodes.items()]
            rev = [(m, st.member_min[o.model.member_ids.index(m)] / o.model.member_area[o.model.member_ids.index(m)]
                    / 6894.757293168361, opp) for m, (_, opp) in members.items() if opp is not None
                   and int(m) < FAR_MEMBER_OFFSET[b]]
            worst.append((max(dev), rev))
        out.append(f"{BRIDGE_NAMES[b]}: the primary model's designated deflections are within {worst[0][0]:.2f} % of "
                   f"Table {TABLE_OF[(b, 'none')]}, the variant's ({GEOMETRY_VARIANT[b]}) within {worst[1][0]:.2f} %; "
                   "the diagonal's reversal " + ", ".join(f"member {m}: {v:.0f} psi (report {opp:g})" for m, v, opp
                                                          in worst[0][1]) + " against "
                   + ", ".join(f"{v:.0f} psi" for _, v, _ in worst[1][1]))
    return ("Geometry readings (scripts/calibrate_r447.py, the bridge files' notes). " + "; ".join(out) + ". Priest "
            "River read as the 18-joint, 33-member Warren with vertical end posts that the far-truss offsets imply "
            "cannot carry the diagonal's small reversal (it depends on the train and the truss layout alone) nor, with "
            "one section per kind, the deflections at any depth, and its impacts move away from the report's: the "
            "16-joint reading stays. Devil's River on ten equal panels of a 301.5 ft span gives Table 7's rounded "
            "22.8 and 42.8 % as the 28 + 8 × 30.5 + 28 ft layout does, fits the deflections better and the impact "
            "tables as well (table above): it is the primary model now, the other layout a variant.")


def condensation_paragraph(ctx):
    """Condensation: frequencies and statics of the R-447 bridges under each reduction."""
    from bridge_sim.bridge import BridgeModel
    from bridge_sim.static import static_pass
    from bridge_sim.coupling import travel_distance
    from bridge_sim.vehicles import build_fleet
    parts = []
    for b in BRIDGES:
        sc = ctx.ours[b].sc
        fleet, layout = build_fleet(sc)
        base = None
        cells = []
        for c in ("none", "vertical", "vertical_irs"):
            m = BridgeModel(sc.bridge, condense=c)
            f = m.modes(8).frequencies[::2][:4]
            st = static_pass(m, fleet, layout, travel_distance(layout, m.deck_x))
            k = m.member_ids.index(str(REPORT_MEMBERS[b]["hanger"][0]))
            vals = (f, st.member_max[k])
            if base is None:
                base = vals
                continue
            cells.append(f"{'Guyan' if c == 'vertical' else 'IRS'}: modes 1–4 "
                         + ", ".join(f"{(x / y - 1) * 100:+.1f}" for x, y in zip(f, base[0]))
                         + f" %, hanger static force {(vals[1] / base[1] - 1) * 100:+.1f} %")
        parts.append(f"{BRIDGE_NAMES[b]}: " + "; ".join(cells))
    return ("Condensation (R-447 §3: the longitudinal DOFs \"were accounted for by employing the dynamic condensation "
            "scheme\"; bridge_sim.condensation). Against the full model: " + "; ".join(parts) + ". Static (Guyan) "
            "condensation keeps the statics exact but makes the modes that carry longitudinal inertia much too stiff; "
            "the dynamic reduction (iterated IRS, or the modal SEREP one) keeps the frequencies, and its own stiffness "
            "would lose the statics of members whose stretching lives in the high modes, such as the hangers (IRS: "
            "−3.4 % before issue 20): bridge_sim takes a reduced model's statics from the static condensation on the "
            "same DOFs and corrects its dynamic responses to them (mode acceleration, docs/scenarios.md), so that IRS "
            f"moves the main-sign impacts by {ctx.S['sens']['irs']:.2f} points on average (section 10) and every "
            f"figure of the table above by at most {irs_vs_final(ctx):.2f} points. The full model is exact in both: it "
            "is what a dynamic condensation converges to, so the R-447 scenarios keep it (`condense: none`), and the "
            "table above shows that neither reduction brings the impacts materially closer to the report.")


def irs_vs_final(ctx):
    """The largest difference (points) between the IRS and the final model's median, worst and mean
    |bridge_sim − R-447| of any table (sec_changes' figures)."""
    out = 0.0
    for b in BRIDGES:
        for ic in ICS:
            rows = ctx.S[("stage", b, ic)]
            irs = next(r for r in rows if r[0] == "condensation" and "IRS" in r[1])
            final = next(r for r in rows if r[0] == "final")
            out = max(out, *(abs(x - y) for x, y in zip(irs[2:], final[2:])))
    return out


ROOT_CAUSES = (
    ("OCR misreading", r"^Table 5, member 48, 30 mph",
     "one digit of the scanned table read wrong: member 48's dynamic stress prints −4151 where its twin, member 11 of "
     "the other truss, prints −4157 with the same 2.119 % (Table 5 has both trusses equal everywhere else)."),
    ("error in the report", r"^Table [56], node|^§5\.1\.2 Devil's River, node 2",
     "a misprinted % IMPACT column: three node cells print an impact their own dynamic and static values do not give "
     "(two of them the same 2.487 as node 7 at 50 mph); §5.1.2's ranges were computed from the right values."),
    ("error in the report", r"^§5\.1\.1 Priest River",
     "§5.1.1 A's ranges pick the wrong cell: the bottom chord's minimum (0.78 % at 30 mph, whereas 60 mph has 0.52 %) "
     "and the hangers' minimum speed (4.76 % is at 60 mph, not 50)."),
    ("error in the report", r"^§5\.1\.1 Devil's River, no initial conditions, diagonals|^Conclusion 1 \(no initial "
                            r"conditions\), Devil's River diagonals",
     "the Devil's River diagonals without initial conditions: §5.1.1 B1 (7.25 % at 50 mph, median 4.18 %) and "
     "conclusion 1 (maximum at 50 mph) agree with each other but not with Table 5, whose largest value is 4.22 % at "
     "70 mph: the text used other results than the table."),
    ("error in the report", r"^§5\.1\.1 B1",
     "a copied line: §5.1.1 B1 repeats the end posts' range for the top chord."),
    ("error in the report", r"^Table 5 labels", "a column label (nodal columns headed DYNAMIC STRESS)."),
    ("not an error", r"^Conclusion 1 \(bounce",
     "conclusion 1 ii names local maxima and says so (\"with comparable value at 50 mph\", \"impact value at 70 mph "
     "being greater\")."),
    ("not an error", r"^§5\.2\.|^Conclusion 3",
     "§5.2 (and conclusion 3) compare the diagonals on the tension side: 68 % and 171 % are member 55's 16.80 % "
     "at 70 mph (section 6); on that side the Priest River diagonals' test maximum (6.2 %) lies between the model's "
     "without and with initial conditions, as conclusion 3 says."),
    ("not an error", r"^Table 7, Devil's River hangers",
     "Table 7's 42.8 % is a rounded figure: any panel from 30.07 to 30.94 ft gives it (ten equal panels of a 301.5 ft "
     "span do); only the 300 ft ÷ 10 reading gives 42.9."),
    ("not an error", r"^§5\.1's \"median", "\"median (average)\" is the report's own wording: its medians are means."),
)


def root_cause_lines(findings, S):
    """The findings grouped by root cause (ROOT_CAUSES), numbered; any unclassified one is listed last."""
    import re as _re
    groups = {k: [] for k in range(len(ROOT_CAUSES))}
    left = []
    for f in findings:
        k = next((k for k, (_, pat, _) in enumerate(ROOT_CAUSES) if _re.search(pat, f)), None)
        (groups[k] if k is not None else left).append(f)
    lines = []
    n = 0
    for k, (label, _, why) in enumerate(ROOT_CAUSES):
        if not groups[k]:
            continue
        n += 1
        lines.append(f"{n}. **{label}**: {why}")
        lines += [f"   * {f}" for f in groups[k]]
    if left:
        n += 1
        lines.append(f"{n}. **not classified**:")
        lines += [f"   * {f}" for f in left]
    kinds = [ROOT_CAUSES[k][0] for k in groups if groups[k]]
    S["n_findings"] = len(findings)
    S["root_causes"] = {kind: kinds.count(kind) for kind in ("OCR misreading", "error in the report", "not an error")}
    S["unclassified"] = len(left)
    return lines


# =====================================================================================================
# Pieces of text that depend on the numbers
def _yaml_notes(path):
    import yaml
    return (yaml.safe_load(Path(path).read_text()) or {}).get("notes", "") or ""


def solver_text(ours):
    from bridge_sim.config import load_scenario
    parts = []
    for b in BRIDGES:
        for name in SCENARIOS[b]:
            sc = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml")
            v = sc.solver
            parts.append((v.coupling, v.integrator, v.dt, v.condense, sc.damping.model))
    kinds = sorted(set(parts), key=str)
    return "; ".join(f"{c} coupling, {'Newmark average acceleration' if i == 'newmark' else i}, "
                     f"dt = {'default' if dt is None else f'{dt * 1e3:g} ms'}, "
                     f"{'full (uncondensed)' if cd == 'none' else 'condensed'} bridge model, damping: {dm}"
                     for c, i, dt, cd, dm in kinds)


def far_static_check(o, b):
    r = o.result("none", SPEEDS[0])
    dev = 0.0
    for kind, (near, far) in REPORT_MEMBERS[b].items():
        i, j = o.index("member", near), o.index("member", far)
        for key in ("member_max", "member_min"):
            a, c = float(r.static[key][i]), float(r.static[key][j])
            dev = max(dev, abs(a - c) / max(abs(a), abs(c), 1e-30) if max(abs(a), abs(c)) > 1e-6 * abs(
                float(r.static["member_max"][i])) else 0.0)
    for g, ids in NODE_GROUPS[b].items():
        off = FAR_JOINT_OFFSET[b]
        for n in ids:
            if n < off:
                i, j = o.index("joint", n), o.index("joint", n + off)
                a, c = float(r.static["joint_max"][i]), float(r.static["joint_max"][j])
                dev = max(dev, abs(a - c) / max(abs(a), abs(c)))
    ids = ", ".join(str(x[1]) for x in REPORT_MEMBERS[b].values())
    nodes = sorted({n for g in NODE_GROUPS[b].values() for n in g if n > FAR_JOINT_OFFSET[b]})
    return {"dev": dev, "ids": f"members {ids}; nodes {', '.join(map(str, nodes))}"}


def range_text(r):
    if r is None:
        return "—"
    return (f"{f2(r['min'])} ({speeds_text(r['min_at'])}) / {f2(r['max'])} ({speeds_text(r['max_at'])}) / "
            f"{f2(r['mean'])}")


def check_range(txt, rep):
    """Which of the text's numbers the recomputed range does not give."""
    (lo, lo_at), (hi, hi_at), med = txt
    bad = []
    flags = {"min": "", "max": "", "mean": ""}
    if not close_as_printed(lo, rep["min"]) or not set(lo_at) & set(rep["min_at"]):
        bad.append(f"minimum {lo:g} % at {speeds_text(lo_at)}")
        flags["min"] = " ✗"
    if not close_as_printed(hi, rep["max"]) or not set(hi_at) & set(rep["max_at"]):
        bad.append(f"maximum {hi:g} % at {speeds_text(hi_at)}")
        flags["max"] = " ✗"
    if not close_as_printed(med, rep["mean"]):
        bad.append(f"median {med:g} %")
        flags["mean"] = " ✗"
    return {"bad": bad, "flags": flags}


def range_finding(where, txt, marks, rep, b, ic, what, ids):
    """One finding for a range of the text that the table does not give, with the explanation if the
    table's inconsistent cells (recomputed from their own dynamic values) account for it."""
    tn = TABLE_OF[(b, ic)]
    msg = f"{where}: the text's {' and '.join(marks['bad'])}, whereas Table {tn} gives {range_text(rep)}"
    fixed = series_range([list(x) for x in zip(*corrected_impacts(b, ic, what, ids))], SPEEDS)
    if not check_range(txt, fixed)["bad"]:
        bad = inconsistent_cells()
        cells = [f"{what[:-1]} {i} at {s} mph" for i in ids for s in SPEEDS if (tn, what, str(i), s) in bad]
        msg += (f". With the inconsistent cell{'s' if len(cells) > 1 else ''} ({', '.join(cells)}) recomputed from "
                f"{'their' if len(cells) > 1 else 'its'} own dynamic value{'s' if len(cells) > 1 else ''} the table "
                f"gives {range_text(fixed)}, as the text: the text was computed from the right values and the "
                "table's % column is misprinted")
    return msg + "."


def range_text_printed(txt, marks):
    (lo, lo_at), (hi, hi_at), med = txt
    f = marks["flags"]
    return f"{lo:g} ({speeds_text(lo_at)}){f['min']} / {hi:g} ({speeds_text(hi_at)}){f['max']} / {med:g}{f['mean']}"


def monotonic_count(fine_env):
    import numpy as np
    n = mono = 0
    peaks = []
    for (b, ic, kind), (fs, fy) in fine_env.items():
        if kind.endswith("_main"):
            continue
        y = np.asarray(fy, float)
        n += 1
        mono += bool(np.all(np.diff(y) > -1.0))
        k = 0
        for i in range(1, y.size - 1):
            if y[i] >= y[i - 1] and y[i] >= y[i + 1]:
                lo_l = y[max(0, i - 5):i].min()
                lo_r = y[i + 1:i + 6].min()
                if y[i] - max(lo_l, lo_r) >= 1.0:
                    k += 1
        peaks.append(k)
    return {"n": n, "mono": mono, "med_peaks": int(np.median(peaks))}


def five_vs_fine(ours, fine):
    worst = 0.0
    for b in BRIDGES:
        for ic in ICS:
            for s in SPEEDS:
                for ids in REPORT_MEMBERS[b].values():
                    for i in ids:
                        worst = max(worst, abs(ours[b].impact(ic, s, "member", i) - fine[b].impact(ic, s, "member", i)))
    return worst


def ranges_commentary(ours, kind_vals, rep_kind_vals, S):
    import numpy as np
    lines = []
    for b in BRIDGES:
        for ic in ICS:
            r = {k: series_range(rep_kind_vals(b, ic, k), SPEEDS)["mean"] for k in KINDS}
            o = {k: series_range(kind_vals(ours[b], b, ic, k), SPEEDS)["mean"] for k in KINDS}
            S[("means", b, ic)] = (float(np.mean(list(r.values()))), float(np.mean(list(o.values()))))
            rk = sorted(KINDS, key=r.get)
            ok = sorted(KINDS, key=o.get)
            lines.append(f"{BRIDGE_NAMES[b]}, {IC_LABEL[ic]}: {S[('means', b, ic)][0]:.2f} % (R-447) against "
                         f"{S[('means', b, ic)][1]:.2f} % (ours); largest mean impact in the {KIND_NAMES[rk[-1]]} "
                         f"(R-447) and the {KIND_NAMES[ok[-1]]} (ours), smallest in the {KIND_NAMES[rk[0]]} (R-447) and "
                         f"the {KIND_NAMES[ok[0]]} (ours)")
    return "Averaged over the five kinds, the \"median\" (mean) impacts compare as follows. " + "; ".join(lines) + "."


def arema_paragraph(ours, findings):
    from bridge_sim import arema
    FT = 0.3048
    out = []
    for b in BRIDGES:
        spec = ours[b].sc.bridge
        model = ours[b].model
        dx = [x2 - x1 for x1, x2 in zip(model.deck_x[:-1], model.deck_x[1:])]
        n = len(dx)
        span = float(model.deck_x[-1] - model.deck_x[0])
        equal = arema.limit_percent("hanger", span, span / n, spec.plane_spacing)
        main = arema.limit_percent("bottom_chord", span, span / n, spec.plane_spacing)
        ours_h = ours[b].limit(REPORT_MEMBERS[b]["hanger"][0])
        rep_h = TABLE7[b]["hanger"][1]
        # the panel length that gives the report's value
        import math as _m
        s_ft = spec.plane_spacing / FT
        L = _m.sqrt(max(0.0, (40 + 100 / s_ft - rep_h) * 1600 / 3))
        panels = sorted({round(x / FT, 2) for x in dx})
        out.append(f"{BRIDGE_NAMES[b]}: span {round(span / FT, 2):g} ft, trusses {s_ft:.2f} ft apart: main members "
                   f"16 + 600/(L − 30) + 100/S = {main:.2f} % (R-447 {TABLE7[b]['bottom_chord'][1]:.1f}); hangers "
                   f"40 − 3L²/1600 + 100/S on the panel length: {equal:.2f} % for {n} equal panels of "
                   f"{round(span / n / FT, 2):g} ft, R-447 {rep_h:.1f} %"
                   + (f", which needs L = {L:.2f} ft" if round(equal, 1) != rep_h else "")
                   + "; our model's panels are "
                   f"{', '.join(f'{p:g}' for p in panels)} ft, giving {ours_h:.2f} % for the designated hanger")
        if round(equal, 1) != rep_h:
            findings.append(f"Table 7, {BRIDGE_NAMES[b]} hangers: the AREA limit is printed {rep_h:.1f} %, whereas the "
                            f"formula on {n} equal panels of {round(span / n / FT, 2):g} ft gives {equal:.2f} % "
                            f"({equal:.1f}); {rep_h:.1f} % needs a {L:.2f} ft panel (or truncation of {equal:.2f}, "
                            "though the report rounds elsewhere). The report gives no panel lengths for this bridge; "
                            "the bridge notes say which reading the model takes.")
    return "AREA limits. " + ". ".join(out) + "."


def hanger_paragraph(ours, fine_env, rep_kind_vals, S):
    import numpy as np
    parts = []
    S["hanger_drops"] = []
    for b in BRIDGES:
        for ic in ICS:
            renv = envelope(rep_kind_vals(b, ic, "hanger"))
            k = int(np.nanargmax(renv))
            after = [v for v in renv[k + 1:]]
            fs, fy = fine_env[(b, ic, "hanger")]
            fy = np.asarray(fy)
            j = int(np.nanargmax(fy))
            nxt = fy[j + 1:j + 11]
            drop = (fy[j] - np.nanmin(nxt)) if nxt.size else float("nan")
            S["hanger_drops"].append(drop)
            parts.append(f"{BRIDGE_NAMES[b]}, {IC_LABEL[ic]}: R-447 peak {f2(renv[k])} % at {SPEEDS[k]} mph, then "
                         + (", ".join(imp_cell(v) for v in after) if after else "no higher speed")
                         + f"; ours (fine sweep) peak {f2(fy[j])} % at {fs[j]:g} mph"
                         + (f", falling to {f2(np.nanmin(nxt))} % within the next {nxt.size} mph (−{f2(drop)} points)"
                            if nxt.size else " (the end of the sweep)"))
    return ("\"At speeds beyond the maximum-value-speeds, the hanger impacts ... have a tendency to sharply "
            "decrease\": " + "; ".join(parts) + ". In the fine sweep a drop after the peak is the rule rather than "
            "something special to the hangers: every kind's curve consists of narrow peaks (section 8), so the "
            "report's observation, based on one speed step past the peak, is borne out as a drop but not as a trend.")


def env_name(kind):
    if kind.startswith("node"):
        return f"node {kind[4:]}"
    if kind.endswith("_main"):
        return KIND_NAMES[kind[:-5]] + " (main sign)"
    return KIND_NAMES[kind]


def convergence_rows(ctx):
    rows = []
    for b in BRIDGES:
        f = ctx.fine[b]
        _, mph, ic = max(((f.impact(ic, sp, "member", i), sp, ic) for ic in ICS for sp in f.speeds
                          for i in REPORT_MEMBERS[b]["diagonal"]), key=lambda x: x[0])
        best = max(REPORT_MEMBERS[b]["diagonal"], key=lambda i: f.impact(ic, mph, "member", i))
        cells = []
        for src in [f] + [Ours(b, ctx.runs[f"{b}_dt_{dt:g}"], ctx.paths[f"{b}_dt_{dt:g}"]) for dt in CONVERGENCE_DT]:
            r = src.result(ic, mph)
            i = src.index("member", best)
            stress = float(r.dynamic["member_min"][i]) / float(r.member_divisor[i]) / 6894.757293168361
            cells.append(f"{stress:.0f} psi, {f2(float(r.impact['member_neg'][i]) * 100)} %")
        r0 = f.result(ic, mph)
        i0 = f.index("member", best)
        smin = float(r0.static["member_min"][i0]) / float(r0.member_divisor[i0]) / 6894.757293168361
        rows.append([BRIDGE_NAMES[b], f"{mph:g} mph, {ic}", best, f"{smin:.0f}", *cells])
    return rows


def convergence_text(rows):
    parts = []
    for r in rows:
        vals = [float(c.split(",")[1].strip().rstrip(" %")) for c in r[4:]]
        parts.append(f"{r[0]}: {vals[0]:.1f} % at 1 ms, {vals[-1]:.1f} % at the finest step "
                     f"({(vals[0] - vals[-1]) / vals[-1] * 100:+.0f} % of the value)")
    return ("; ".join(parts) + ". The reversal-side peaks are a property of the model (they persist as dt → 0), "
            "though less well converged at 1 ms than the main-sign impacts (section 10).")


def conclusion4_paragraph(c4, S):
    def names(lst):
        return ", ".join(f"the {BRIDGE_NAMES[b]} {KIND_NAMES[k]} ({p:.0f} %)" for b, k, p in lst) or "none"
    txt = "Verdict. At the report's five speeds "
    if not c4["five"]:
        txt += "every kind is within its AREA limit in bridge_sim, as in the report. "
    else:
        txt += f"bridge_sim exceeds the limit for {names(c4['five'])}"
        txt += (" — on the reversal side only; against the main extreme every kind is within its limit. "
                if not c4["five_main"] else f"; on the main sign for {names(c4['five_main'])}. ")
    txt += (f"Between the five speeds (30–70 mph, every 1 mph), main sign: {names(c4['fine_in_main'])} exceed "
            f"it; over 20–80 mph, main sign: {names(c4['fine_main'])}. ")
    share = "; ".join(f"{BRIDGE_NAMES[b]} {S['tension_share_ours'][b]:.0f} % of the limit (R-447 "
                      f"{S['tension_share'][b]:.0f} %, §5.2 {SEC52[b]['model_of_limit']} %)" for b in BRIDGES)
    if not c4["five_main"]:
        txt += (f"So conclusion 4 holds in bridge_sim at the report's speeds on the main sign, the side §5.2 compares "
                f"on (largest share: {share})")
        txt += (", and, as §5.1 warned, the speeds in between can close the margin. " if c4["fine_in_main"] else
                ", and between them too. ")
    else:
        txt += f"So conclusion 4 does not hold in bridge_sim on the main sign at the report's speeds ({share}). "
    txt += ("A percentage impact on a small reversal stress (the diagonals' governing sign) is no test of AREA's "
            "limits, which are percentages of the live-load stress.")
    return txt


def numerics_paragraph(S):
    dt = S["sens"]["dt_0.5ms"]
    cd = S["sens"]["cd_condensed"]
    inputs = max(S["sens"][n] for n in PERTURBATIONS)
    return (f"Halving the time step changes the impacts by {dt:.2f} points on average: the runs are converged. "
            f"R-447's numerics (central differences on the condensed model) change them by {cd:.2f}, mostly through "
            "the condensation (the longitudinal inertia enters only through the static reduction); a modest change "
            f"of one unknown input changes them by up to {inputs:.2f}. Both are "
            + ("of the same order as" if max(cd, inputs) > 0.4 * S["spread"] else "well below")
            + " the difference to the report: impacts of a few per cent at fixed speeds are sensitive to details "
            "that the report does not give, so a cell-by-cell agreement could not be expected.")


def differences_section(S, diffs_all):
    import numpy as np
    lines = []
    mean_none = np.mean([abs(x) for b in BRIDGES for x in diffs_all[(b, "none")]])
    mean_ic = np.mean([abs(x) for b in BRIDGES for x in diffs_all[(b, "bounce_roll")]])
    lines.append(f"* **How far apart.** Statics: within {max(S[('static', b)] for b in BRIDGES):.1f} % (deflections) "
                 f"and {max(S[('static_m', b)] for b in BRIDGES):.2f} % (stresses), by calibration (section 3). Impacts, "
                 f"cell by cell (section 4): mean |bridge_sim − R-447| = {mean_none:.2f} points without initial "
                 f"conditions and {mean_ic:.2f} with them, of the order of the impacts themselves: individual cells do "
                 "not agree. Means over speeds, maxima per kind and the qualitative findings (sections 5–7) agree "
                 "much better.")
    lines.append("* **Unknown inputs** (section 2; the `notes:` of config/bridges/priest_river.yaml, devils_river.yaml, "
                 "config/trains/priest_river_analysis.yaml, devils_river_analysis.yaml). The impact at a given speed is "
                 "set by how the passages of the axle groups over the panels and the span line up with the bridge modes "
                 "and the vehicle bounce, pitch and roll modes. Every input that sets those frequencies or the forcing is "
                 "chosen here: the truss depth (Priest River) and chord curve and panel lengths (Devil's River); the "
                 "member areas (from the static stresses, one section per kind: right for the stiffness of the "
                 "designated members, approximate for the rest and for the steel mass); the floor and ballast masses; "
                 "the analysis train's axle spacings, gaps and car weight; the unsprung masses, body inertias and the "
                 "lateral wheel spacing b. Even the truss may differ: R-447's far-truss numbering implies an 18-joint, "
                 "33-member near truss for Priest River, ours has 16 and 29 (the 18-joint reading with vertical end "
                 "posts was tried and fits the tables worse, section 10). Section 10 shows what a modest change of "
                 f"just one of these does: {max(S['sens'][n] for n in PERTURBATIONS):.2f} points on average, against "
                 f"{S['spread']:.2f} to the report. The peaks are a few mph wide (section 8), so a few per cent in a "
                 "frequency moves them past a fixed speed.")
    st = {ic: [x for x in S[("stage", "priest_river", ic)] + S[("stage", "devils_river", ic)]] for ic in ICS}
    before = [x[4] for x in st["bounce_roll"] if x[0] == "before"]
    after = [x[4] for x in st["bounce_roll"] if x[0] == "final"]
    lines.append("* **Initial conditions.** The report imposes the bounce and roll \"at the time of the entry of each "
                 "vehicle\"; its eq. (5) fixes the bounce's sign (down), its Tables 4 and 6 the roll's (lowering the near "
                 "truss side, section 1), and it gives no phases: ours are in phase for every vehicle. Applied in the "
                 "report's sense, the with-initial-condition tables' mean cell difference went from "
                 + " and ".join(f"{a:.2f}" for a in before) + " to " + " and ".join(f"{a:.2f}" for a in after)
                 + " points (Tables 4 and 6, section 10). The roll's effect on the wheel forces scales with b and with the "
                 "roll inertia, both chosen (section 2).")
    lines.append(f"* **The report's numerical choices** (section 10): central differences on the condensed vertical "
                 f"system, time step unknown. Ours are converged (dt = 0.5 ms moves impacts by "
                 f"{S['sens']['dt_0.5ms']:.2f} points on average); R-447's scheme on our model moves them by "
                 f"{S['sens']['cd_condensed']:.2f}: a part of the difference, not most of it.")
    lines.append("* **How the report picks its numbers** (reproduced the same way here, section 1): the larger value "
                 "of the two trusses for its curves and Table 7, the extremes over symmetric nodes for the nodal "
                 "ranges, the larger of the tension and compression impacts in its tables. Its text's minima are "
                 "minima over both trusses. Without initial conditions both trusses respond alike (track on the "
                 "centreline), in the report as here.")
    rep_rev = [imp for t in TABLES.values() for iid, st, opp, cells in t["members"] if opp is not None
               for dyn, imp in cells if imp is not None and reversal_governs(st, dyn)]
    lines.append("* **Reversal-side impacts.** The diagonals' compression extreme is small (−166 and −323 psi "
                 "static), so any dynamic oscillation of the member force while it is near that extreme is a large "
                 f"percentage of it. Where the reversal side governs, the report prints {min(rep_rev):.1f}–"
                 f"{max(rep_rev):.1f} %; ours reach {S['rev5']:.1f} % at the report's five speeds and "
                 f"{S['rev_max']:.0f} % between them (section 8). This is the largest single difference; it comes from "
                 "the definition of I applied to a small static value, and the main-sign impacts of the same members "
                 "agree far better (section 6).")
    lines.append("* **Shared model scope**: no damping (bridge or suspension), no track irregularities, wheels never "
                 "leave the rail, hangers without bending (conclusion 3), linear interpolation between joints "
                 "(eqs. 7–12). These limit both models alike and do not explain the differences between them.")
    lines.append("* **The Table 2 totals** (2764.8 kip, 449 ft 11 in) fit no reading of the Southern Pacific test train "
                 "(config/trains/sp_test_train_300ft_runs53_86.yaml notes: that reading gives 3210 kip, 487 ft 0 in); "
                 "they play no part here (config/trains/devils_river_analysis.yaml uses the Great Northern vehicles, as "
                 "the asymmetry of Table 5's deflections suggests).")
    return lines


def summary_section(S, t7, ours):
    out = ["## Summary", ""]
    rows = []
    for b in BRIDGES:
        for kind in KINDS:
            ra, rl, rt = TABLE7[b][kind]
            o = t7[(b, kind)]
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], rnum(ra), f4(o["max"]) + (" (c)" if o["reversal"] else ""),
                         f4(o["main"]), f"{rl:.1f}", f"{o['limit']:.2f}", f"{rt:g}"])
    out += ["Table 7 (maximum analytical impact over both initial conditions, the five speeds and both trusses): "
            "R-447 beside bridge_sim. (c): the maximum is on the compression (reversal) side of a diagonal; \"main "
            "sign\": against the larger static extreme only.", "",
            table(["bridge", "kind", "R-447 max %", "bridge_sim max %", "bridge_sim main sign %", "AREA % (R-447)",
                   "AREA % (ours)", "field test max %"], rows)]
    rows = []
    for b in BRIDGES:
        for ic in ICS:
            m, a, n = S[("cells", b, ic)]
            r, o = S[("means", b, ic)]
            rows.append([BRIDGE_NAMES[b], IC_LABEL[ic], f"{r:.2f}", f"{o:.2f}", f"{a:.2f}", f"{m:+.2f}"])
    out += ["Ranges (§5.1, five speeds): mean impact of the five kinds, and the cell-by-cell agreement of Tables 3–6.", "",
            table(["bridge", "initial conditions", "R-447 mean %", "bridge_sim mean %", "mean abs. difference per cell",
                   "mean difference"], rows)]
    rows = []
    for b in BRIDGES:
        for ic in ICS:
            for stage, what, med, worst, mean in S[("stage", b, ic)]:
                if stage in ("before", "final"):
                    rows.append([BRIDGE_NAMES[b], f"Table {TABLE_OF[(b, ic)]}", stage, what, f2(med), f2(worst),
                                 f2(mean)])
    out += ["Issue 9, before and after (|bridge_sim − R-447| per cell, points of impact; every step in section 10):",
            "", table(["bridge", "table", "", "model", "median", "worst", "mean"], rows)]
    c1, c2, c3 = S["c1"], S["c2"], S["c3"]
    out.append(f"* **Statics** agree within {max(S[('static', b)] for b in BRIDGES):.1f} % (deflections) and "
               f"{max(S[('static_m', b)] for b in BRIDGES):.2f} % (stresses), by calibration of the unknown geometry "
               "and areas (section 3).")
    out.append(f"* **Dynamics** agree in magnitude and in the report's qualitative findings, not cell by cell "
               f"(section 4). Conclusion 1 (no steady growth with speed) holds in bridge_sim, but the speed of the "
               f"maximum matches the report's tables in {c1[0]} of {c1[1]} (bridge, initial condition, kind) series. "
               f"Conclusion 2 (initial conditions magnify impact) holds in {c2['ours']} of {c2['n']} kinds "
               f"(report {c2['report']} of {c2['n']}). Conclusion 3's pattern (test maxima between the two model "
               f"cases) comes out the same as from the report's numbers for {c3[0]} of {c3[1]} kinds; "
               + ("the hangers drop sharply after their peak speed, as the report says, "
                  if min(S["hanger_drops"]) > 5 else
                  f"the hangers' drop after their peak speed ranges from {min(S['hanger_drops']):.1f} to "
                  f"{max(S['hanger_drops']):.1f} points within 10 mph, ")
               + "but so do the other kinds. Conclusion 4 (within AREA): see section 7 — "
               + ("it holds at the five speeds on the main sign" if not S["c4"]["five_main"] else
                  "exceeded at the five speeds by " + ", ".join(f"{BRIDGE_NAMES[b]} {KIND_NAMES[k]}" for b, k, _ in
                                                                S["c4"]["five_main"]))
               + (", but not everywhere between them (" + ", ".join(f"{BRIDGE_NAMES[b]} {KIND_NAMES[k]} {p:.0f} %" for
                                                                     b, k, p in S["c4"]["fine_in_main"]) + " of the limit)"
                  if S["c4"]["fine_in_main"] else "") + ".")
    out.append(f"* **Between the report's speeds** (fine sweep, section 8) the maxima are higher by "
               f"{S['fine_gain_median']:.2f} points (median), by more than 1 point in {S['fine_gain_big'][0]} of "
               f"{S['fine_gain_big'][1]} curves: §5.1's warning is borne out.")
    out.append(f"* **Why they differ** (sections 10, 11): the inputs the report does not give (geometry, masses, "
               f"inertias, axle layout; a modest change of one moves impacts by up to "
               f"{max(S['sens'][n] for n in PERTURBATIONS):.2f} points on average), R-447's numerics (central "
               f"differences on the condensed model: {S['sens']['cd_condensed']:.2f} points), and the phases of the "
               f"initial conditions, which the report does not give; against a mean cell difference of "
               f"{S['spread']:.2f} points. The initial conditions' signs were the largest single cause until they "
               "were applied in the report's sense (section 1). Nothing was tuned to the report's dynamic results.")
    rc = S["root_causes"]
    out.append(f"* **R-447 itself** (section 11): {S['n_findings']} apparent inconsistencies, from "
               f"{sum(rc.values())} root causes: {rc['OCR misreading']} OCR misreading of the scanned text, "
               f"{rc['error in the report']} errors in the report (a misprinted % column, ranges and a line of the "
               f"text that do not follow from the tables), and {rc['not an error']} that are not errors (§5.2's "
               "tension-side comparison, rounded AREA figures, local maxima named as such, \"median (average)\").")
    return out


def inconsistent_cells():
    """{(table, 'members'|'nodes', id, speed): (printed %, % from its DYNAMIC / MAX. STATIC)} for the cells
    whose printed impact does not follow from their own values (beyond the rounding of both)."""
    out = {}
    for n, t in TABLES.items():
        for key in ("members", "nodes"):
            for iid, st, opp, cells in t[key]:
                for s, (dyn, imp) in zip(SPEEDS, cells):
                    ref = st if (dyn > 0) == (st > 0) else opp
                    calc = (dyn / ref - 1) * 100
                    tol = (0.5 * 10 ** -printed_decimals(dyn) * (1 + abs(dyn / ref))) / abs(ref) * 100
                    if imp is None:
                        if calc > tol:
                            out[(n, key, str(iid), s)] = (None, calc)
                        continue
                    tol += 0.5 * 10 ** -printed_decimals(imp)
                    if abs(imp - calc) > 1.01 * tol:
                        out[(n, key, str(iid), s)] = (imp, calc)
    return out


def corrected_impacts(bridge, ic, what, ids):
    """report_impacts with the inconsistent cells recomputed from their dynamic and static values."""
    bad = inconsistent_cells()
    n = TABLE_OF[(bridge, ic)]
    out = []
    for i in ids:
        row = []
        for s, v in zip(SPEEDS, report_impacts(bridge, ic, what, [i])[0]):
            c = bad.get((n, what, str(i), s))
            row.append(c[1] if c is not None else v)
        out.append(row)
    return out


def internal_consistency_findings():
    out = []
    for (n, key, iid, s), (imp, calc) in sorted(inconsistent_cells().items(), key=lambda x: (x[0][0], x[0][1], int(x[0][2]), x[0][3])):
        st, opp, cells = report_rows(TABLES[n]["bridge"], TABLES[n]["ic"], key)[iid]
        dyn = cells[SPEEDS.index(s)][0]
        ref = st if (dyn > 0) == (st > 0) else opp
        shown = "'---'" if imp is None else f"{imp:g}"
        msg = (f"Table {n}, {key[:-1]} {iid}, {s} mph: % impact printed {shown}, but its own dynamic value {dyn:g} "
               f"against {ref:g} gives {calc:.3f} %")
        # a row of the other truss printing the same impact with a consistent dynamic value
        k = SPEEDS.index(s)
        twins = [r for r in TABLES[n][key] if str(r[0]) != iid and r[3][k][1] == imp and r[1] == st
                 and (n, key, str(r[0]), s) not in inconsistent_cells()]
        if twins and imp is not None:
            msg += (f"; {key[:-1]} {twins[0][0]} (the other truss) prints the same {imp:g} with {twins[0][3][k][0]:g}, "
                    "so the dynamic value is the likelier misprint")
        out.append(msg + ".")
    return out


def extra_findings(ours):
    """Statements of §5.2 and §5.1.1 recomputed from Table 7 and Tables 3-6."""
    out = []
    # §5.1.1 B1: top chord numbers = end post (member 11) numbers
    txt_tc, txt_ep = RANGES[("devils_river", "none")]["top_chord"], RANGES[("devils_river", "none")]["end_post"]
    tab = report_impacts("devils_river", "none", "members", [14, 11])
    if txt_tc == txt_ep:
        r14 = series_range([[v] for v in tab[0]], SPEEDS)
        out.append(f"§5.1.1 B1 (Devil's River, no initial conditions) prints the same range for the top chord as for the "
                   f"end posts (1.61 % at 40 mph to 5.3 % at 60 mph, median 3.1 %): member 11's (end post) numbers. The "
                   f"top chord, member 14, has {range_text(r14)} in Table 5 — which matches conclusion 1's \"gradually "
                   "increase to a maximum value at 70 mph\".")
    for b in BRIDGES:
        s = SEC52[b]
        ratios = {k: TABLE7[b][k][0] / TABLE7[b][k][1] * 100 for k in KINDS}
        top = max(ratios, key=ratios.get)
        if abs(ratios[top] - s["model_of_limit"]) > 1.0:
            out.append(f"§5.2.{1 if b == 'priest_river' else 2}: \"the model values were only {s['model_of_limit']} % (or "
                       f"lower) of the specified AREA limits\", but Table 7's {KIND_NAMES[top]} are at "
                       f"{TABLE7[b][top][0]:g} / {TABLE7[b][top][1]:g} = {ratios[top]:.0f} %.")
        for k, v in s["test_of_model"].items():
            calc = TABLE7[b][k][2] / TABLE7[b][k][0] * 100
            if abs(calc - v) > 1.0:
                out.append(f"§5.2: {BRIDGE_NAMES[b]} {KIND_NAMES[k]} test {v} % of the model; Table 7 gives {calc:.0f} %.")
        for k, v in s["differences"].items():
            ra, _, rt = TABLE7[b][k]
            calc = (ra - rt) / rt * 100
            if abs(calc - v) > 1.0:
                implied = rt * (1 + v / 100)
                out.append(f"§5.2.{1 if b == 'priest_river' else 2}: the {BRIDGE_NAMES[b]} {KIND_NAMES[k]} \"difference "
                           f"was {v} %\", read like the others as (model − test) / test; Table 7 gives "
                           f"({ra:g} − {rt:g}) / {rt:g} = {calc:.0f} %. {v} % would need a model value of {implied:.2f} %"
                           + (" — member 55's 16.80 % at 70 mph in Table 4" if b == "priest_river" and k == "diagonal"
                              else "") + ".")
    # Table 7's hanger limit against the obvious reading of a 300 ft span, ten 30 ft panels
    from bridge_sim import arema
    FT = 0.3048
    rep_h = TABLE7["devils_river"]["hanger"][1]
    h30 = arema.limit_percent("hanger", 300 * FT, 30 * FT, 22 * FT)
    if round(h30, 1) != rep_h:
        out.append(f"Table 7, Devil's River hangers: the AREA limit is printed {rep_h:.1f} %, whereas ten equal panels of "
                   f"the 300 ft span (30.0 ft) give {h30:.2f} % ({h30:.1f}); {rep_h:.1f} % needs a panel of 30.07 to "
                   "30.94 ft. The report gives no panel lengths for this bridge; the bridge notes say which reading the "
                   "model takes.")
    # "median" is the mean
    txt = RANGES[("priest_river", "none")]["bottom_chord"][2]
    vals = [v for v in report_impacts("priest_river", "none", "members", [3])[0]]
    out.append(f"§5.1's \"median (average)\" values are means, not medians (e.g. Priest River bottom chord without "
               f"initial conditions: printed {txt:g}, mean {sum(vals) / len(vals):.2f}, median "
               f"{statistics.median(vals):.2f}); that is how the ranges are recomputed here.")
    out.append("Table 5 labels its nodal columns \"DYNAMIC STRESS\" (for displacements). (Read from the text.)")
    return out


# =====================================================================================================
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reuse", action="store_true", help="rebuild the document from results/validation/*/entries.pkl")
    ap.add_argument("--resume", action="store_true", help="keep the runs an interrupted run finished, make the others")
    ap.add_argument("--out", default=str(ROOT / "results" / "validation"))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    out_root = Path(args.out)
    out_root.mkdir(parents=True, exist_ok=True)
    print(f"sweeps into {out_root} ({args.workers} workers)" if not args.reuse else f"reusing {out_root}", flush=True)
    runs, paths = run_all(out_root, args.workers, "resume" if args.resume else args.reuse)
    t1 = time.perf_counter()
    size = build(runs, paths, ROOT / "docs" / "img" / "validation", ROOT / "docs" / "validation.md")
    t2 = time.perf_counter()
    print(f"wrote docs/validation.md and docs/img/validation/ ({size / 1e6:.2f} MB of PNG); "
          f"simulation {t1 - t0:.0f} s, document {t2 - t1:.0f} s, total {t2 - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
