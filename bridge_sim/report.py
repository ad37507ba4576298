"""The sweep report in R-447's own layout (Appendix C and D).

* Tables 3-6: per initial condition, one row per designated member (near plane, then its far-plane
  counterpart) with MAX. STATIC STRESS - written "3970(-166)" when the static range has both
  signs - and, per speed, the DYNAMIC STRESS of the governing sign and its % IMPACT; then the
  designated nodes with MAX. STATIC DISPL. The impact is the larger of the two signs' (§5); where it
  is negative or undefined the report prints '---', here "—". -> tables.md, table_<ic>.csv
* Table 7: per member kind, the maximum analytical impact over all speeds, initial conditions and
  both planes, beside the AREMA limit and the field-test maximum if known. -> table7.md, table7.csv
* Figures 6-17: impact against speed per member kind (maximum over the kind's designated members of
  both planes, §5.1) and per designated node, with the AREMA limit; and time histories of one
  member and one node against the static influence line (t = s / v). -> plots/*.png

Values are in the scenario's `outputs.units`. The CSVs keep full precision and the signed impact
(negative included); the Markdown rounds as the report does (4 significant figures, whole numbers
from 100 up).
"""
import csv
import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from . import analysis, arema, plotting, results
from .bridge import BridgeModel
from .config import MEMBER_KINDS
from .errors import InputError
from .results import case_name
from .units import to_unit

KIND_ORDER = ("bottom_chord", "top_chord", "hanger", "diagonal", "end_post") + tuple(
    k for k in MEMBER_KINDS if k not in ("bottom_chord", "top_chord", "hanger", "diagonal", "end_post"))
KIND_NAMES = {"bottom_chord": "bottom chord", "top_chord": "top chord", "chord": "chords", "hanger": "hangers",
              "diagonal": "diagonals", "end_post": "end posts", "vertical": "verticals", "floor_beam": "floor beams",
              "stringer": "stringers", "girder": "girder", "other": "other members"}
DASH = "—"


# ---------------------------------------------------------------- numbers
def fmt(x):
    """As R-447 prints: 4 significant figures, whole numbers from 100 up ('' for NaN)."""
    if x is None or not np.isfinite(x):
        return ""
    if abs(x) >= 99.995:
        s = f"{x:.0f}"
    else:
        s = f"{x:#.4g}"
        if "e" not in s:
            s = s.rstrip(".")
    return "0" if re.fullmatch(r"-?0(\.0*)?", s) else s


def num(x):
    """A speed or a size in a label: 4 significant figures, no trailing zeros (40 mph, 0.5 in)."""
    return f"{float(f'{x:.4g}'):g}"


def full(x):
    """Full precision for the CSVs ('' for NaN)."""
    return "" if x is None or not np.isfinite(x) else repr(float(x))


def governing(pos, neg, st_max, st_min):
    """+1 or -1: the sign whose impact governs (§5: the larger); where neither is defined, the sign
    of the larger static extreme."""
    if np.isnan(pos) and np.isnan(neg):
        return 1 if abs(st_max) >= abs(st_min) else -1
    if np.isnan(neg) or (not np.isnan(pos) and pos >= neg):
        return 1
    return -1


def static_extremes(st_max, st_min, rel_tol=1e-6):
    """(primary, opposite): the larger-magnitude static extreme and, if the range has both signs,
    the other one (None otherwise). Same zero threshold as impact.impact."""
    big, other = (st_max, st_min) if abs(st_max) >= abs(st_min) else (st_min, st_max)
    tiny = rel_tol * max(abs(st_max), abs(st_min))
    both = st_max > tiny and st_min < -tiny
    return big, (other if both else None)


# ---------------------------------------------------------------- the case grid
@dataclasses.dataclass
class Grid:
    """Successful results by (initial condition, speed), in sweep order."""
    ics: list                   # names
    speeds: list                # m/s
    labels: list
    results: dict               # (ic, k) -> CaseResult
    errors: dict                # (ic, k) -> message

    @classmethod
    def of(cls, entries):
        ics, speeds, labels, results, errors = [], [], [], {}, {}
        for e in entries:
            if e["ic"] not in ics:
                ics.append(e["ic"])
            if e["label"] not in labels:
                labels.append(e["label"])
                speeds.append(float(e["speed"]))
            key = (e["ic"], labels.index(e["label"]))
            if e.get("result") is not None:
                results[key] = e["result"]
            else:
                errors[key] = e.get("error", "failed")
        return cls(ics, speeds, labels, results, errors)

    def any(self):
        return next(iter(self.results.values()), None)

    def tensile_shares(self):
        """results.tensile_shares of every successful case, per speed in sweep order."""
        return results.tensile_shares(list(self.results.values()), self.speeds)

    def tensile_share(self, ics, k):
        """Share of the successful cases of initial conditions `ics` at speed index k in which a
        contact force went below zero (NaN: none ran, or none is known)."""
        rows = results.tensile_shares([self.results[(ic, k)] for ic in ics if (ic, k) in self.results])
        return results.share_of(rows[0]) if rows else float("nan")


def designated(model, scenario):
    """Member and joint indices of the report's designated items (bridge `report:` plus far-plane
    counterparts); the scenario's own output selection where the bridge designates none."""
    out = scenario.outputs
    rep = dataclasses.replace(scenario, outputs=dataclasses.replace(out, members="report", joints="report"))
    msel, jsel = analysis.selection(model, rep)
    if not len(msel) or not len(jsel):
        m2, j2 = analysis.selection(model, scenario)
        msel = msel if len(msel) else m2
        jsel = jsel if len(jsel) else j2
    return list(map(int, msel)), list(map(int, jsel))


class Quantities:
    """SI -> user units for one bridge: member stress (or moment), joint deflection."""

    def __init__(self, result, msel, units, girder):
        div = np.asarray(result.member_divisor, float)
        # girders report moments unless every designated member has a section modulus
        self.use_stress = not girder or bool(np.all(np.isfinite(div[msel])))
        self.div = div
        self.units = units
        if self.use_stress:
            self.mname, self.munit = "stress", units["stress"]
        else:
            self.mname, self.munit = "moment", units["moment"]
        self.jname, self.junit = "displ", units["deflection"]

    def member(self, v, i):
        """Member force (SI, scalar or array) of member index i in user units."""
        if self.use_stress:
            return _scaled(np.asarray(v, float) / self.div[i], "stress", self.munit)
        return _scaled(v, "moment", self.munit)

    def joint(self, v, i=None):
        return _scaled(v, "length", self.junit)


def _scaled(v, dimension, unit):
    out = to_unit(np.asarray(v, float), dimension, unit)
    return float(out) if out.ndim == 0 else out


def cell(result, what, i, conv):
    """One item of one case: dict(primary, opposite, dynamic, impact %, sign) in user units."""
    st, dy, im = result.static, result.dynamic, result.impact
    smax, smin = float(st[f"{what}_max"][i]), float(st[f"{what}_min"][i])
    pos, neg = float(im[f"{what}_pos"][i]), float(im[f"{what}_neg"][i])
    sign = governing(pos, neg, smax, smin)
    dyn = float(dy[f"{what}_max"][i]) if sign > 0 else float(dy[f"{what}_min"][i])
    big, other = static_extremes(smax, smin)
    gov = float(im[f"{what}_gov"][i])
    return {"primary": conv(big, i), "opposite": None if other is None else conv(other, i),
            "dynamic": conv(dyn, i), "impact": gov * 100.0, "sign": sign}


def _ic_text(ic_spec, units):
    if ic_spec is None:
        return ""
    if not (ic_spec.bounce or ic_spec.pitch or ic_spec.roll):
        return "NO INITIAL CONDITIONS"
    parts = []
    if ic_spec.bounce:
        parts.append(f"BOUNCE (EACH VEHICLE) = {num(to_unit(ic_spec.bounce, 'length', units['deflection']))} {units['deflection']}")
    if ic_spec.pitch:
        parts.append(f"PITCH (EACH VEHICLE) = {num(ic_spec.pitch)} rad")
    if ic_spec.roll:
        parts.append(f"ROLL (EACH VEHICLE) = {num(ic_spec.roll)} rad")
    return "INITIAL CONDITIONS: " + ", ".join(parts)


def tensile_text(grid, units):
    """Markdown: the share of the cases per speed in which a contact force went below zero, and the
    warning that the results assume a wheel that cannot leave the rail (if any did)."""
    return results.tensile_markdown(grid.tensile_shares(), lambda v: f"{num(to_unit(v, 'speed', units['speed']))} {units['speed']}")


def _speed_heads(grid, units):
    u = units["speed"]
    return [f"{num(to_unit(v, 'speed', u))} {u}" for v in grid.speeds]


# ---------------------------------------------------------------- Tables 3-6
def _items(model, msel, jsel):
    return ([("member", i, model.member_ids[i], model.member_kinds[i], model.member_planes[i]) for i in msel]
            + [("joint", j, model.joint_ids[j], "node", model.joint_planes[j]) for j in jsel])


def ic_table_markdown(grid, ic, ic_spec, items, q, units):
    heads = _speed_heads(grid, units)
    lines = [f"## Initial condition `{ic}`", "", _ic_text(ic_spec, units), ""]
    r0 = next((grid.results[(ic, k)] for k in range(len(grid.speeds)) if (ic, k) in grid.results), None)
    if r0 is None:
        return "\n".join(lines + ["_no successful case for this initial condition_", ""])
    for what, word, label, unit, conv in (("member", "MEMBER", f"{q.mname.upper()}", q.munit, q.member),
                                          ("joint", "NODE", "DISPL.", q.junit, q.joint)):
        rows = [it for it in items if it[0] == what]
        if not rows:
            continue
        head = [word, "KIND", "PLANE", f"MAX. STATIC {label} [{unit}]"]
        for h in heads:
            head += [f"{h}: DYNAMIC {label} [{unit}]", f"{h}: % IMPACT"]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for _, i, iid, kind, plane in rows:
            c0 = cell(r0, what, i, conv)
            static = fmt(c0["primary"]) + (f"({fmt(c0['opposite'])})" if c0["opposite"] is not None else "")
            row = [iid, kind.replace("_", " ") if what == "member" else "", plane, static]
            for k in range(len(grid.speeds)):
                r = grid.results.get((ic, k))
                if r is None:
                    row += ["failed", "failed"]
                    continue
                c = cell(r, what, i, conv)
                row += [fmt(c["dynamic"]), fmt(c["impact"]) if c["impact"] >= 0 else DASH]
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


def ic_table_csv(path, grid, ic, items, q, units):
    heads = _speed_heads(grid, units)
    cols = ["item", "id", "kind", "plane",
            f"max_static_{q.mname} [{q.munit}]", f"opposite_static_{q.mname} [{q.munit}]",
            f"max_static_displ [{q.junit}]", f"opposite_static_displ [{q.junit}]"]
    for h in heads:
        cols += [f"dynamic_{q.mname} @ {h} [{q.munit}]", f"dynamic_displ @ {h} [{q.junit}]", f"impact @ {h} [%]",
                 f"governing_sign @ {h}"]
    cols += [f"tensile_contact_share @ {h} [-]" for h in heads]
    # this table's case at each speed: 1 if a contact force went below zero, 0 if not ('' failed or not known)
    tensile = [grid.tensile_share([ic], k) for k in range(len(grid.speeds))]
    r0 = next((grid.results[(ic, k)] for k in range(len(grid.speeds)) if (ic, k) in grid.results), None)
    with results.atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        if r0 is None:
            return path
        for what, i, iid, kind, plane in items:
            conv = q.member if what == "member" else q.joint
            c0 = cell(r0, what, i, conv)
            st = [full(c0["primary"]), full(c0["opposite"])]
            row = [what if what == "member" else "node", iid, kind, plane] + (st + ["", ""] if what == "member" else ["", ""] + st)
            for k in range(len(grid.speeds)):
                r = grid.results.get((ic, k))
                if r is None:
                    row += ["", "", "", "failed"]
                    continue
                c = cell(r, what, i, conv)
                dyn = [full(c["dynamic"]), ""] if what == "member" else ["", full(c["dynamic"])]
                row += dyn + [full(c["impact"]), "+" if c["sign"] > 0 else "-"]
            w.writerow(row + [full(t) for t in tensile])
    return path


# ---------------------------------------------------------------- Table 7
def kinds_of(model, msel):
    present = {model.member_kinds[i] for i in msel}
    return [k for k in KIND_ORDER if k in present]


def table7_rows(grid, model, msel, limits, field_tests):
    """Per kind: (kind, max impact %, member id, speed index, ic, AREMA limit % of that member, test %)."""
    rows = []
    for kind in kinds_of(model, msel):
        best = (-math.inf, None, None, None)
        members = [i for i in msel if model.member_kinds[i] == kind]
        for (ic, k), r in grid.results.items():
            for i in members:
                g = float(r.impact["member_gov"][i]) * 100.0
                if np.isfinite(g) and g > best[0]:
                    best = (g, i, k, ic)
        g, i, k, ic = best
        lim_members = [i] if i is not None else members
        lim = max(float(limits[m]) * 100.0 for m in lim_members)
        rows.append((kind, g if i is not None else float("nan"), None if i is None else model.member_ids[i], k, ic, lim,
                     field_tests.get(kind)))
    return rows


def write_table7(out_dir, scenario, grid, rows, units, reduced):
    heads = _speed_heads(grid, units)
    md = [f"# Table 7. Impact percentages: analytical results, test values and AREMA limits", "",
          f"{scenario.bridge.name} — {scenario.name}", "", results.warning_note(scenario) +
          "| MEMBER | MAXIMUM ANALYTICAL IMPACT - PERCENT | TOTAL AREMA SPECIFICATION IMPACT - PERCENT | "
          "MAXIMUM TEST (RECORDED) IMPACT - PERCENT | WHERE |", "|---|---|---|---|---|"]
    with results.atomic(Path(out_dir) / "table7.csv", newline="") as f:
        w = csv.writer(f)
        w.writerow(["kind", "max_analytical_impact [%]", "arema_limit [%]", "test_max_impact [%]", "member",
                    f"speed [{units['speed']}]", "initial_condition", "tensile_contact_share_at_speed [-]",
                    "speed_si [m/s]"])
        for kind, g, mid, k, ic, lim, test in rows:
            where = f"member {mid}, {heads[k]}, {ic}" if mid is not None else ""
            shown = fmt(g) if np.isfinite(g) and g >= 0 else DASH
            tested = f"{test:g}" if test is not None else DASH          # as given
            md.append(f"| {KIND_NAMES.get(kind, kind).upper()} | {shown} | {lim:.1f} | {tested} | {where} |")
            w.writerow([kind, full(g), full(lim), full(test) if test is not None else "", mid or "",
                        results.report_speed(grid.speeds[k], units["speed"]) if k is not None else "", ic or "",
                        full(grid.tensile_share(grid.ics, k)) if k is not None else "",
                        repr(float(grid.speeds[k])) if k is not None else ""])
    md += ["", "Maximum over the designated members of each kind, both planes, every speed and initial condition "
           "(the larger of the tension and compression impacts, §5). AREMA: Chapter 15 §1.3.5, of the member "
           "where the maximum occurs" + (", reduced to 90 % for the ballasted deck." if reduced else
                                         "; not reduced for a ballasted deck, as R-447 §5.2 compares undamped results "
                                         "with the full values." if scenario.bridge.deck == "ballasted" else "."), "",
           tensile_text(grid, units)]
    results.write_text(Path(out_dir) / "table7.md", "\n".join(md))


# ---------------------------------------------------------------- plots
def _history_file(out_dir, label, ic):
    p = Path(out_dir) / f"history_{case_name(label, ic)}.npz"
    return p if p.is_file() else None


def _impact_percent(grid, ic, key, which):
    """Per speed of the grid, the largest impact (%) of the members or joints `which` (NaN where
    the case failed or nothing is finite)."""
    y = [np.nan] * len(grid.speeds)
    for k in range(len(grid.speeds)):
        r = grid.results.get((ic, k))
        if r is not None:
            v = np.asarray(r.impact[key], float)[which]
            y[k] = float(np.nanmax(v)) * 100.0 if np.any(np.isfinite(v)) else np.nan
    return y


def plot_kinds(plots, scenario, grid, model, msel, limits, field_tests, units):
    x = [to_unit(v, "speed", units["speed"]) for v in grid.speeds]
    out = []
    for kind in kinds_of(model, msel):
        members = [i for i in msel if model.member_kinds[i] == kind]
        series = [(f"analytical, {ic}", _impact_percent(grid, ic, "member_gov", members)) for ic in grid.ics]
        lims = sorted({round(float(limits[i]) * 100.0, 6) for i in members})
        lim_lines = [(f"AREMA limit {v:.1f} %", v) for v in lims]
        tests = [(f"field test max {field_tests[kind]:g} %", field_tests[kind])] if kind in field_tests else []
        ids = ", ".join(model.member_ids[i] for i in members)
        path = plots / f"impact_{kind}.png"
        plotting.impact_vs_speed(path, x, series, f"{scenario.bridge.name}\nimpact in the {KIND_NAMES.get(kind, kind)} "
                                 f"(members {ids}; max of both planes)", units["speed"], lim_lines, tests)
        out.append(path)
    return out


def plot_nodes(plots, scenario, grid, model, jsel, units):
    if not jsel:
        return []
    nj = len(model.joint_ids) // 2
    groups = {}
    for j in jsel:
        groups.setdefault(j % nj, []).append(j)
    x = [to_unit(v, "speed", units["speed"]) for v in grid.speeds]
    series = []
    for near, js in groups.items():
        for ic in grid.ics:
            series.append((f"node {'/'.join(model.joint_ids[j] for j in js)}, {ic}",
                           _impact_percent(grid, ic, "joint_gov", js)))
    path = plots / "impact_nodes.png"
    plotting.impact_vs_speed(path, x, series, f"{scenario.bridge.name}\ndeflection impact at the designated nodes "
                             "(max of both planes)", units["speed"])
    return [path]


def _pick(grid, out_dir, what, candidates, ids, wanted):
    """(index, ic, k, file) of the item and case to plot: the named item (or the candidate with the
    largest impact) at the case where its impact is largest, among cases with a history file."""
    best = None
    for (ic, k), r in grid.results.items():
        f = _history_file(out_dir, grid.labels[k], ic)
        if f is None:
            continue
        for i in candidates:
            if wanted is not None and ids[i] != str(wanted):
                continue
            g = float(r.impact[f"{what}_gov"][i])
            g = g if np.isfinite(g) else -math.inf
            if best is None or g > best[0]:
                best = (g, i, ic, k, f)
    return None if best is None else best[1:]


def plot_histories(plots, out_dir, scenario, grid, model, msel, jsel, q, units, member=None, node=None):
    out = []
    for what, sel, ids, wanted in (("member", msel, model.member_ids, member), ("joint", jsel, model.joint_ids, node)):
        if wanted is not None and str(wanted) not in ids:
            key = "member" if what == "member" else "node"
            raise InputError(scenario.bridge.file, f"report history {key}", f"no {key} {wanted!r} in bridge {scenario.bridge.name!r}")
        cands = sel if wanted is None else [ids.index(str(wanted))]
        pick = _pick(grid, out_dir, what, cands, ids, wanted)
        if pick is None:
            continue
        i, ic, k, f = pick
        h = np.load(f)
        hid = [str(x) for x in h["member_ids" if what == "member" else "joint_ids"]]
        if ids[i] not in hid:
            continue                        # this item's history was not kept (outputs selection)
        col = hid.index(ids[i])
        v = grid.speeds[k]
        if what == "member":
            key = results.member_history_key(model.kind == "girder")
            dyn = q.member(h[key][:, col], i)
            stat = q.member(h[f"static_{key}"][:, col], i)
            ylabel, name = f"{q.mname} [{q.munit}]", f"member {ids[i]} ({model.member_kinds[i].replace('_', ' ')}, {model.member_planes[i]} plane)"
        else:
            dyn = q.joint(h["joint_deflection_m"][:, col])
            stat = q.joint(h["static_joint_deflection_m"][:, col])
            ylabel, name = f"deflection, down + [{q.junit}]", f"node {ids[i]} ({model.joint_planes[i]} plane)"
        imp = float(grid.results[(ic, k)].impact[f"{what}_gov"][i]) * 100.0
        title = f"{scenario.bridge.name}\n{name}, {_speed_heads(grid, units)[k]}, {ic}: impact {fmt(imp) or DASH} %"
        path = plots / f"history_{what if what == 'member' else 'node'}_{ids[i]}_{case_name(grid.labels[k], ic)}.png"
        plotting.history_vs_static(path, h["t_s"], dyn, h["static_travel_m"] / v, stat, title, ylabel)
        out.append(path)
    return out


# ---------------------------------------------------------------- entry point
def field_test_values(scenario, field_tests):
    """Field-test maxima per member kind (%): the argument, else the bridge's report.test_max_impact."""
    src = field_tests if field_tests is not None else (getattr(scenario.bridge, "test_max_impact", None) or {})
    out = {}
    for k, v in src.items():
        if k not in MEMBER_KINDS:
            raise InputError(scenario.bridge.file, f"report.test_max_impact.{k}",
                             f"unknown member kind (kinds: {', '.join(MEMBER_KINDS)})")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise InputError(scenario.bridge.file, f"report.test_max_impact.{k}", f"expected a percentage, got {v!r}")
        out[k] = float(v)
    return out


def write_report(scenario, entries, out_dir, field_tests=None, history_member=None, history_node=None):
    """Write tables.md, table_<ic>.csv, table7.md/.csv and plots/*.png; returns the paths written."""
    out_dir = Path(out_dir)
    plots = out_dir / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    units = scenario.outputs.units
    tests = field_test_values(scenario, field_tests)
    grid = Grid.of(entries)
    written = []
    r0 = grid.any()
    if r0 is None:
        results.write_text(out_dir / "tables.md", f"# {scenario.name}\n\n_no successful cases_\n")
        return [out_dir / "tables.md"]
    model = BridgeModel(scenario.bridge, condense=scenario.solver.condense)
    msel, jsel = designated(model, scenario)
    girder = scenario.bridge.kind == "girder"
    q = Quantities(r0, msel, units, girder)
    reduced = arema.ballasted_reduction(scenario)
    limits = arema.scenario_limits(model, scenario)
    items = _items(model, msel, jsel)
    ic_specs = {c.name: c for c in scenario.initial_conditions}

    md = [f"# {scenario.name}: analytical impact percentages", "", results.warning_note(scenario) +
          f"Bridge: {scenario.bridge.name}. Member {q.mname} in {q.munit}, nodal deflection (down +) in {q.junit}, "
          f"speed in {units['speed']}.", "",
          f"MAX. STATIC: the larger static extreme, with the other sign's in parentheses where the range has both; "
          f"DYNAMIC: the dynamic extreme of the governing sign; % IMPACT: the larger of the two signs' impacts (§5), "
          f"{DASH} where it is negative or undefined.", "", tensile_text(grid, units)]
    for ic in grid.ics:
        md.append(ic_table_markdown(grid, ic, ic_specs.get(ic), items, q, units))
        written.append(ic_table_csv(out_dir / f"table_{case_name('', ic)}.csv", grid, ic, items, q, units))
    failed = sorted(grid.errors.items())
    if failed:
        md += ["## Failed cases", ""] + [f"- {grid.labels[k]} / {ic}: {msg}" for (ic, k), msg in failed] + [""]
    results.write_text(out_dir / "tables.md", "\n".join(md))
    written.append(out_dir / "tables.md")

    rows = table7_rows(grid, model, msel, limits, tests)
    write_table7(out_dir, scenario, grid, rows, units, reduced)
    written += [out_dir / "table7.md", out_dir / "table7.csv"]

    written += plot_kinds(plots, scenario, grid, model, msel, limits, tests, units)
    written += plot_nodes(plots, scenario, grid, model, jsel, units)
    written += plot_histories(plots, out_dir, scenario, grid, model, msel, jsel, q, units, history_member, history_node)
    return written
