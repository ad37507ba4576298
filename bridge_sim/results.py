"""Writing results: impact tables (CSV and Markdown), per-case summaries and time histories.

Every CSV column names its unit; values are in the units the scenario's `outputs.units` chose.
"""
import contextlib
import csv
import math
import os
import re
from pathlib import Path

import numpy as np

from .impact import STATIC_FLOOR, undefined_reasons
from .units import to_unit


@contextlib.contextmanager
def atomic(path, mode="w", **kw):
    """Open a temporary file beside `path` and rename it onto `path` when the block ends without an
    error: a reader (or an interruption) never sees a half-written file under the final name."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, mode, **kw) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path, text):
    """Path.write_text through ``atomic``: the file appears whole under its name, or not at all."""
    with atomic(path) as f:
        f.write(text)


def case_name(speed_label, ic_name):
    safe = re.sub(r"[^A-Za-z0-9.]+", "_", f"{speed_label}_{ic_name}").strip("_")
    return safe


def _fmt(x, digits=6):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    return f"{x:.{digits}g}"


# ---------------------------------------------------------------- contact in tension
TENSILE_ASSUMPTION = ("these results assume a wheel that cannot leave the rail (R-447 §2.2: wheels and rails always "
                      "in contact, no wheel lift): where a contact force went below zero the wheel pulled on the rail, "
                      "a real wheel would have lifted, and the impacts of those cases are not those of the real train")


def tensile_contact(result):
    """1 if a contact force of the case went below zero (a wheel pulled on the rail), 0 if none did,
    None where the contact forces are not known (a ROS run whose vehicle states were not all collected)."""
    if not getattr(result, "tensile_known", True):
        return None
    return int(result.tensile_steps > 0)


def tensile_shares(cases, speeds=None):
    """Per speed: (speed m/s, cases, cases in which a contact force went below zero, cases whose
    contact forces are not known), over the CaseResults `cases`; in the order of `speeds` (speeds
    without a case left out), or in the order first met."""
    rows = {}
    for r in cases:
        row = rows.setdefault(float(r.speed), [0, 0, 0])
        t = tensile_contact(r)
        row[0] += 1
        if t is None:
            row[2] += 1
        else:
            row[1] += t
    first = [] if speeds is None else [float(v) for v in speeds if float(v) in rows]
    order = list(dict.fromkeys(first + list(rows)))           # a speed not in `speeds` is never dropped
    return [(v, *rows[v]) for v in order]


def share_of(row):
    """The share (0-1) of a tensile_shares row's known cases that went tensile; NaN if none is known."""
    _, n, k, unknown = row
    return k / (n - unknown) if n > unknown else float("nan")


def tensile_line(shares, speed_text):
    """One line: per speed (`speed_text(v)`: '40 mph'), the cases in which a contact force went below zero."""
    parts = []
    for row in shares:
        v, n, k, unknown = row
        known = n - unknown
        text = f"{speed_text(v)} {k} of {known} ({100.0 * share_of(row):.3g} %)" if known else f"{speed_text(v)} not known"
        parts.append(text + (f", {unknown} case(s) not known" if unknown and known else ""))
    return "Contact in tension (cases in which a wheel's contact force went below zero, per speed): " + "; ".join(parts) + "."


def tensile_warning(shares):
    """The warning that the results assume a wheel that cannot leave the rail, naming how many cases
    went tensile; '' when none did."""
    k = sum(row[2] for row in shares)
    if not k:
        return ""
    known = sum(row[1] - row[3] for row in shares)
    return f"a contact force went below zero in {k} of {known} cases; {TENSILE_ASSUMPTION}."


def tensile_markdown(shares, speed_text):
    """The tensile line and, if any case went tensile, the warning, as Markdown paragraphs."""
    warning = tensile_warning(shares)
    return f"{tensile_line(shares, speed_text)}\n\n" + (f"**Warning:** {warning}\n\n" if warning else "")


def report_speed(v, unit):
    """A speed (m/s) in the report's unit, rounded to 9 significant figures: the float noise of a
    unit conversion or a speed range (50.00000000000001 mph) goes, any speed a scenario can state
    stays. Machine columns keep the SI value in full (repr)."""
    x = to_unit(float(v), "speed", unit)
    return f"{float(f'{x:.9g}'):.15g}"


def impact_columns(units, girder, tensile=False):
    """Columns of impact.csv; `tensile`: with the case's tensile_contact_steps (run and sweep; not the
    ROS monitor's file, which sees only the bridge's response)."""
    mq = ("moment", units["moment"]) if girder else ("force", units["force"])
    cols = ["case", f"speed [{units['speed']}]", "initial_condition", "item", "id", "kind", "plane"]
    for q, u in (mq, ("stress", units["stress"]), ("deflection", units["deflection"])):
        cols += [f"{w}_{q} [{u}]" for w in ("static_max", "static_min", "dynamic_max", "dynamic_min")]
    cols += ["impact_positive [%]", "impact_negative [%]", "impact [%]", "arema_limit [%]", "impact_undefined"]
    return cols + (["tensile_contact_steps [-]"] if tensile else [])


def _tensile_steps(result):
    return "" if tensile_contact(result) is None else result.tensile_steps


def impact_rows(result, units, girder, arema_limits=None, tensile=False):
    """One row per member and per joint of one case (`tensile`: as impact_columns)."""
    extra = [_tensile_steps(result)] if tensile else []
    rows = []
    name = case_name(result.speed_label, result.initial_condition)
    speed = to_unit(result.speed, "speed", units["speed"])
    fq, fu = ("moment", units["moment"]) if girder else ("force", units["force"])
    st, dy, imp = result.static, result.dynamic, result.impact
    why_m = undefined_reasons(st["member_max"], st["member_min"], result.member_kinds)
    why_j = undefined_reasons(st["joint_max"], st["joint_min"])
    for i, mid in enumerate(result.member_ids):
        vals = [st["member_max"][i], st["member_min"][i], result.dynamic["member_max"][i], dy["member_min"][i]]
        div = result.member_divisor[i]
        force = [to_unit(v, fq, fu) for v in vals]
        stress = [to_unit(v / div, "stress", units["stress"]) if np.isfinite(div) else float("nan") for v in vals]
        lim = arema_limits[i] * 100 if arema_limits is not None else float("nan")
        rows.append([name, _fmt(speed), result.initial_condition, "member", mid, result.member_kinds[i], result.member_planes[i],
                     *map(_fmt, force), *map(_fmt, stress), "", "", "", "",
                     _fmt(imp["member_pos"][i] * 100), _fmt(imp["member_neg"][i] * 100), _fmt(imp["member_gov"][i] * 100), _fmt(lim, 4), why_m[i],
                     *extra])
    for i, jid in enumerate(result.joint_ids):
        vals = [st["joint_max"][i], st["joint_min"][i], dy["joint_max"][i], dy["joint_min"][i]]
        defl = [to_unit(v, "length", units["deflection"]) for v in vals]
        rows.append([name, _fmt(speed), result.initial_condition, "joint", jid, "joint", result.joint_planes[i],
                     "", "", "", "", "", "", "", "", *map(_fmt, defl),
                     _fmt(imp["joint_pos"][i] * 100), _fmt(imp["joint_neg"][i] * 100), _fmt(imp["joint_gov"][i] * 100), "", why_j[i],
                     *extra])
    return rows


def write_impact_csv(path, results, units, girder, arema_limits=None, only=None, tensile=False):
    """impact.csv: one row per case × member or joint. ``only``: (member ids, joint ids) to keep, or None;
    ``tensile``: with each case's tensile_contact_steps."""
    with atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(impact_columns(units, girder, tensile))
        for r in results:
            for row in impact_rows(r, units, girder, arema_limits, tensile):
                if only is None or row[4] in (only[0] if row[3] == "member" else only[1]):
                    w.writerow(row)


def write_cases_csv(path, entries, units):
    """cases.csv: one row per case with its status (ok, failed, or not run: the sweep was
    interrupted), dt, steps and tensile contacts, and the share of the speed's cases that went tensile."""
    shares = {row[0]: row for row in tensile_shares([e["result"] for e in entries if e.get("result") is not None])}
    with atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(cases_columns(units))
        for e in entries:
            row = shares.get(float(e["speed"]))
            w.writerow(case_row(e, units) + [_share(row)])


def _share(row):
    return "" if row is None or row[1] == row[3] else repr(share_of(row))


def cases_columns(units):
    return ["case", f"speed [{units['speed']}]", "initial_condition", "status", "dt [s]", "n_steps [-]",
            "tensile_contact_steps [-]", "tensile_wheels [-]", "message", "track_irregularity",
            "tensile_contact_share_at_speed [-]"]


def case_row(e, units):
    """A row of cases.csv but its last column (the speed's tensile share, known when the sweep ends)."""
    r = e.get("result")
    status = "ok" if r is not None else "failed" if "error" in e else "not run (interrupted)"
    return [case_name(e["label"], e["ic"]), _fmt(to_unit(e["speed"], "speed", units["speed"])), e["ic"], status,
            _fmt(r.dt) if r else "", r.n_steps if r else "", _tensile_steps(r) if r else "",
            (r.tensile_wheels if tensile_contact(r) is not None else "") if r else "", e.get("error", ""),
            r.irregularity if r else ""]


def markdown_table(results, units, girder, members, joints, arema_limits=None):
    """A Markdown table: per member/joint, % impact (governing sign) at each case."""
    if not results:
        return "_no successful cases_\n"
    heads = [f"{_fmt(to_unit(r.speed, 'speed', units['speed']), 4)} {units['speed']} / {r.initial_condition}" for r in results]
    r0 = results[0]
    out = []
    qname = "moment" if girder else "stress"
    qunit = units["moment"] if girder else units["stress"]
    out.append(f"| item | kind | max static {qname if not girder else 'moment'} / deflection | " + " | ".join(heads) + " | AREMA limit |")
    out.append("|" + "---|" * (len(heads) + 4))
    for i, mid in enumerate(r0.member_ids):
        if members is not None and mid not in members:
            continue
        smax, smin = r0.static["member_max"][i], r0.static["member_min"][i]
        conv = (lambda v: to_unit(v, "moment", qunit)) if girder else (lambda v: to_unit(v / r0.member_divisor[i], "stress", qunit))
        static = f"{_fmt(conv(smax), 5)} ({_fmt(conv(smin), 4)}) {qunit}" if smin < 0 < smax else f"{_fmt(conv(smax if abs(smax) >= abs(smin) else smin), 5)} {qunit}"
        cells = [_fmt(r.impact["member_gov"][i] * 100, 4) or "—" for r in results]
        lim = _fmt(arema_limits[i] * 100, 3) + " %" if arema_limits is not None else ""
        out.append(f"| member {mid} | {r0.member_kinds[i]} | {static} | " + " | ".join(cells) + f" | {lim} |")
    for i, jid in enumerate(r0.joint_ids):
        if joints is not None and jid not in joints:
            continue
        static = f"{_fmt(to_unit(r0.static['joint_max'][i], 'length', units['deflection']), 5)} {units['deflection']}"
        cells = [_fmt(r.impact["joint_gov"][i] * 100, 4) or "—" for r in results]
        out.append(f"| joint {jid} | joint | {static} | " + " | ".join(cells) + " | |")
    return "\n".join(out) + ("\n\nImpact in % (the larger of the tension and compression impacts, §5). — : undefined "
                              f"(no static extreme of that sign, or a static load below {STATIC_FLOOR * 100:g} % of the "
                              "largest of the item's kind; impact.csv gives the reason).\n")


def member_history_key(girder):
    """The npz key of the member histories (and, prefixed static_, of their static pass): the axial
    force of a truss's members, N, or the midpoint moment of a girder's elements, N m."""
    return "member_moment_Nm" if girder else "member_force_N"


def write_history(out_dir, result, units, fmt="npz"):
    """Time histories of one case: SI in npz (keys name their unit), user units in CSV."""
    h = result.history
    if not h:
        return None
    name = case_name(result.speed_label, result.initial_condition)
    out_dir = Path(out_dir)
    girder = result.bridge_kind == "girder"
    fq, fkey = ("moment" if girder else "force"), member_history_key(girder)
    if fmt == "npz":
        path = out_dir / f"history_{name}.npz"

        data = {"t_s": h["t"], "joint_deflection_m": h["joint_deflection"], fkey: h["member_force"],
                "member_stress_Pa": h["member_stress"],
                "joint_ids": np.array(h["joint_ids"]), "member_ids": np.array(h["member_ids"]),
                "static_travel_m": h["static_s"], "static_joint_deflection_m": h["static_joint"],
                f"static_{fkey}": h["static_member"]}
        if "vehicle_state" in h:
            data.update({"vehicle_state_m_rad": h["vehicle_state"], "contact_force_N": h["contact_force"],
                         "vehicle_ids": np.array(h["vehicle_ids"])})
        with atomic(path, "wb") as f:
            np.savez_compressed(f, **data)
        return path
    path = out_dir / f"history_{name}.csv"
    with atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow([f"t [{units['time']}]"] + [f"joint {j} deflection [{units['deflection']}]" for j in h["joint_ids"]]
                   + [f"member {m} {fq} [{units[fq]}]" for m in h["member_ids"]]
                   + [f"member {m} stress [{units['stress']}]" for m in h["member_ids"]])
        t = to_unit(h["t"], "time", units["time"])
        jd = to_unit(h["joint_deflection"], "length", units["deflection"])
        mf = to_unit(h["member_force"], fq, units[fq])
        ms = to_unit(h["member_stress"], "stress", units["stress"])
        for k in range(t.size):
            w.writerow([f"{t[k]:.6g}"] + [f"{v:.6g}" for v in jd[k]] + [f"{v:.6g}" for v in mf[k]] + [f"{v:.6g}" for v in ms[k]])
    return path


class Progressive:
    """impact.csv and cases.csv of a sweep, appended to case by case as the cases finish (so an
    interrupted sweep keeps every finished case), then rewritten in case order by write_tables."""

    def __init__(self, out, scenario, model):
        from . import arema
        self.out, self.units = Path(out), scenario.outputs.units
        self.girder = scenario.bridge.kind == "girder"
        self.limits = arema.scenario_limits(model, scenario)
        self.files = {}
        for name, head in (("impact.csv", impact_columns(self.units, self.girder, tensile=True)),
                           ("cases.csv", cases_columns(self.units))):
            with atomic(self.out / name, newline="") as f:
                csv.writer(f).writerow(head)
            self.files[name] = open(self.out / name, "a", newline="")

    def add(self, entry):
        """Append one finished (or failed) case."""
        r = entry.get("result")
        if r is not None:
            csv.writer(self.files["impact.csv"]).writerows(impact_rows(r, self.units, self.girder, self.limits, tensile=True))
        csv.writer(self.files["cases.csv"]).writerow(case_row(entry, self.units) + [""])   # the share: when all have run
        for f in self.files.values():
            f.flush()

    def close(self):
        for f in self.files.values():
            f.close()


def write_tables(out, scenario, model, cases, entries=None, impact_csv=True, partial=None):
    """What `bridge-sim run` and `sweep` write beside the histories: impact.csv (unless another
    writer, the monitor node, owns it), cases.csv when sweep entries are given, and impact.md with
    the designated members and joints. Limits are the scenario's (arema.scenario_limits).
    `partial`: a note that the run was interrupted (the tables then hold what finished).
    Every file is written to a temporary name and renamed. Returns the Markdown table."""
    from . import analysis, arema
    out = Path(out)
    limits = arema.scenario_limits(model, scenario)
    girder = scenario.bridge.kind == "girder"
    units = scenario.outputs.units
    if impact_csv:
        write_impact_csv(out / "impact.csv", cases, units, girder, limits, tensile=True)
    if entries is not None:
        write_cases_csv(out / "cases.csv", entries, units)
    msel, jsel = analysis.selection(model, scenario)
    md = markdown_table(cases, units, girder, {model.member_ids[i] for i in msel},
                        {model.joint_ids[j] for j in jsel}, limits)
    head = (f"# {scenario.name}\n\n" + (f"**PARTIAL: {partial}**\n\n" if partial else "") + warning_note(scenario)
            + irregularity_note(cases)
            + (tensile_markdown(tensile_shares(cases, scenario.speeds), speed_label(units)) if cases else ""))
    with atomic(out / "impact.md") as f:
        f.write(head + md)
    return md


def speed_label(units):
    """speed (m/s) -> '40 mph' in the report's unit, 4 significant figures (as the tables' headings)."""
    return lambda v: f"{_fmt(to_unit(v, 'speed', units['speed']), 4)} {units['speed']}"


def warning_note(scenario):
    """The scenario's warnings (config.Scenario.warnings: a train that starts on the span), as
    Markdown lines a report carries above its numbers; '' if none."""
    return "".join(f"**Warning: {scenario.file}: {w}**\n\n" for w in getattr(scenario, "warnings", []))


def irregularity_note(cases):
    """The track-irregularity realisations of the cases (seed, PSD, band), as Markdown lines; '' if none."""
    seen = list(dict.fromkeys(r.irregularity for r in cases if getattr(r, "irregularity", "")))
    return "".join(f"Track irregularity: {d}\n\n" for d in seen)
