"""Section 6: Table 7 (maximum analytical impact, AREA limit, field test), the AREA limits, and §5.2's
tension-side percentages."""
from .... import arema
from ..calibration import hanger_panel
from ..context import table7_items
from ..fmt import f4, rnum
from ..r447 import (BRIDGE_NAMES, BRIDGES, ICS, KIND_NAMES, KINDS, REPORT_MEMBERS, SEC52, SPEEDS, TABLE7,
                    close_as_printed, report_rows, reversal_governs, rep_kind_vals, tension_side_max)

FT = 0.3048


def _rows(ctx):
    rows = []
    for b, kind, (ra, rl, rt), o in table7_items(ctx.t7):
        rep_max = max((v for ic in ICS for vals in rep_kind_vals(b, ic, kind) for v in vals if v is not None),
                      default=float("nan"))
        if not close_as_printed(ra, rep_max):
            ctx.findings.append({"kind": "table7_max", "cause": None, "bridge": BRIDGE_NAMES[b],
                                 "kind_name": KIND_NAMES[kind], "printed": ra, "tables": rep_max})
        where = f"member {o['member']}, {o['speed']} mph, {ctx.ic_label[o['ic']]}" + (", compression side" if o["reversal"] else "")
        rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], rnum(ra), f4(o["max"]), where, f4(o["main"]), f"{rl:.1f}",
                     f"{o['limit']:.2f}", f"{rt:g}", f"{o['max'] / o['limit'] * 100:.0f} %"])
    return rows


def _reversal_max(b):
    """The report's largest diagonal impact of Tables 3-6 with where it is and its two values."""
    best = None
    for ic in ICS:
        rows = report_rows(b, ic, "members")
        for i in REPORT_MEMBERS[b]["diagonal"]:
            st, opp, cells = rows[str(i)]
            for sp, (dyn, imp) in zip(SPEEDS, cells):
                if imp is not None and (best is None or imp > best["impact"]):
                    rev = reversal_governs(st, dyn)
                    best = {"impact": imp, "member": i, "speed": sp, "dynamic": dyn, "static": opp if rev else st,
                            "reversal": rev}
    return best


def arema_limits(ctx):
    """Per bridge: the AREA main-member and hanger limits on the model's span and panels, against
    Table 7's, and the panel its hanger value needs."""
    out = []
    for b in BRIDGES:
        spec, model = ctx.ours[b].sc.bridge, ctx.ours[b].model
        dx = [x2 - x1 for x1, x2 in zip(model.deck_x[:-1], model.deck_x[1:])]
        n, span = len(dx), float(model.deck_x[-1] - model.deck_x[0])
        s_ft, rep_h = spec.plane_spacing / FT, TABLE7[b]["hanger"][1]
        lim = {"bridge": BRIDGE_NAMES[b], "span": round(span / FT, 2), "spacing": s_ft, "panels": n,
               "panel": round(span / n / FT, 2), "rep_main": TABLE7[b]["bottom_chord"][1], "rep_hanger": rep_h,
               "main": arema.limit_percent("bottom_chord", span, span / n, spec.plane_spacing),
               "hanger": arema.limit_percent("hanger", span, span / n, spec.plane_spacing),
               "model_panels": sorted({round(x / FT, 2) for x in dx}),
               "ours": ctx.ours[b].limit(REPORT_MEMBERS[b]["hanger"][0]),
               "needed": hanger_panel(rep_h, s_ft)}
        lim["differs"] = round(lim["hanger"], 1) != rep_h
        if lim["differs"]:
            ctx.findings.append({"kind": "hanger_limit", "cause": "rounded", **lim})
        out.append(lim)
    return out


def data(ctx):
    statics = [report_rows(b, "none", "members")[str(REPORT_MEMBERS[b]["diagonal"][0])][1] for b in BRIDGES]
    return {"rows": _rows(ctx), "reversal": [_reversal_max(b) for b in BRIDGES], "limits": arema_limits(ctx),
            "reversal_statics": statics, "names": [BRIDGE_NAMES[b] for b in BRIDGES]}


def tension_side(ctx):
    """§5.2's comparison on the main (tension) side, per kind, R-447's and ours."""
    rows = []
    for b in BRIDGES:
        for kind in KINDS:
            v, i, sp = tension_side_max(b, kind)
            _, lim, test = TABLE7[b][kind]
            o = ctx.t7[(b, kind)]
            said = SEC52[b]["differences"].get(kind)
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{f4(v)} (member {i}, {sp} mph)", f"{v / lim * 100:.0f} %",
                         f"{(v - test) / test * 100:.0f} %", "—" if said is None else f"{said} %",
                         f4(o["main"]), f"{o['main'] / o['limit'] * 100:.0f} %", f"{(o['main'] - test) / test * 100:.0f} %"])
    ctx.S["tension_share"] = {b: max(float(r[3].rstrip(" %")) for r in rows if r[0] == BRIDGE_NAMES[b]) for b in BRIDGES}
    ctx.S["tension_share_ours"] = {b: max(float(r[7].rstrip(" %")) for r in rows if r[0] == BRIDGE_NAMES[b])
                                   for b in BRIDGES}
    p, d = BRIDGES
    best = tension_side_max(p, "diagonal")
    _, lim, test = TABLE7[p]["diagonal"]
    return {"rows": rows, "said": SEC52[p], "said_d": SEC52[d], "best": best, "limit": lim, "test": test,
            "share": best[0] / lim * 100, "diff": (best[0] - test) / test * 100, "names": [BRIDGE_NAMES[b] for b in BRIDGES],
            "table7": TABLE7[p]["diagonal"][0]}
