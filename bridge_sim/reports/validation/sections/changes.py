"""Section 10, continued: the figures before and after each change of issue 9, the geometry readings,
the condensation and the couplers."""
import itertools

from ....bridge import BridgeModel
from ....coupling import travel_distance
from ....static import static_pass
from ....vehicles import build_fleet
from .. import text
from ..earlier import ALL_AT_FIRST_ENTRY, IRS_HANGER_STATIC_BEFORE
from ..fmt import f2
from ..ours import PSI, REVERSAL_FLOOR
from ..r447 import (BRIDGE_NAMES, BRIDGES, FAR_MEMBER_OFFSET, ICS, KINDS, REPORT_MEMBERS, SPEEDS, TABLE7, TABLE_OF,
                    TABLES, report_rows, statics)
from ..runs import COUPLER_RAMP_AT_ONCE, GEOMETRY_VARIANT, SOFT_COUPLER
from ..stats import table_stats
from .inputs import IN, MODES, SHOWN

FT = 0.3048
ROMAN = ("i", "ii", "iii", "iv", "v")      # the items of a §5.1.1 paragraph, one per kind


def near_count(model, what):
    """Joints or members of one truss."""
    planes = model.joint_planes if what == "joint" else model.member_planes
    return sum(p == "near" for p in planes)


def panels_text(model):
    """A model's deck panels, ft: '28 + 8 × 30.5 + 28', or 'ten equal 30.15' style data (n, length)."""
    dx = [round((b - a) / FT, 2) for a, b in zip(model.deck_x[:-1], model.deck_x[1:])]
    return " + ".join(f"{k} × {v:g}" if k > 1 else f"{v:g}" for v, k in ((v, len(list(g))) for v, g in itertools.groupby(dx)))


def equal_panels(model):
    """{n, length, span} of a deck of equal panels (ft)."""
    n = len(model.deck_x) - 1
    span = (model.deck_x[-1] - model.deck_x[0]) / FT
    return {"n": n, "length": round(span / n, 2), "span": round(span, 2)}


def dash_speed():
    """The speed at which the first bridge's hangers print '---' in both trusses (Table 4)."""
    b = BRIDGES[0]
    rows = report_rows(b, "bounce_roll", "members")
    return next(sp for k, sp in enumerate(SPEEDS) if all(rows[str(i)][2][k][1] is None for i in REPORT_MEMBERS[b]["hanger"]))


def smallest_reversal():
    """(member, share %) of the smallest static reversal in the report's tables."""
    return min(((iid, abs(opp / st) * 100) for t in TABLES.values() for iid, st, opp, _ in t["members"] if opp is not None),
               key=lambda x: x[1])


def stage_sources(ctx, b):
    """[(stage, what it is: data for the template's wording, Ours)] of the before/after comparison of issue 9."""
    v, o = ctx.var, ctx.ours[b]
    joints = {"primary": near_count(o.model, "joint"), "variant": near_count(v[(b, "geometry_variant")].model, "joint")}
    before = {"sense": "bridge_sim", "panels": panels_text(v[(b, "before")].model), "joints": joints["primary"],
              "by": "joints" if b == BRIDGES[0] else "panels"}
    rows = [("before", {"what": "before", **before}, v[(b, "before")])]
    if b == BRIDGES[0]:
        rows += [("ic_sign", {"what": "ic_sign_primary"}, o),
                 ("geometry", {"what": "geometry_variant", "joints": joints["variant"]}, v[(b, "geometry_variant")])]
    else:
        rows += [("ic_sign", {"what": "ic_sign_variant", "panels": before["panels"]}, v[(b, "geometry_variant")]),
                 ("geometry", {"what": "geometry_adopted", **equal_panels(o.model)}, o)]
    rows += [("condensation", {"what": "guyan"}, v[(b, "guyan")]), ("condensation", {"what": "irs"}, v[(b, "irs")]),
             ("couplers", {"what": "couplers", "ramp": v[(b, "couplers")].sc.solver.coupler_ramp}, v[(b, "couplers")]),
             ("couplers", {"what": "couplers_at_once", "ramp": COUPLER_RAMP_AT_ONCE}, v[(b, "couplers_at_once")]),
             ("final", {"what": "final_" + ("primary" if b == BRIDGES[0] else "adopted"), "joints": joints["primary"]}, o)]
    return rows


def stages(ctx, describe):
    rows = []
    for b in BRIDGES:
        for stage, what, src in stage_sources(ctx, b):
            text = describe(what)
            cells = []
            for ic in ICS:
                med, worst, mean, n = table_stats(src, b, ic)
                ctx.S.setdefault(("stage", b, ic), []).append((stage, text, med, worst, mean))
                cells.append(f"{f2(med)} / {f2(worst)} / {f2(mean)}")
            rows.append([BRIDGE_NAMES[b], stage.replace("_", " "), text, *cells])
    return rows


def _static(o):
    fleet, layout = build_fleet(o.sc)
    return static_pass(o.model, fleet, layout, travel_distance(layout, o.model.deck_x))


def geometry(ctx):
    """Per bridge: the designated deflections' largest deviation from the report, and the diagonal's
    reversal, for the primary model and the variant reading."""
    out = []
    for b in BRIDGES:
        members, nodes = statics(b)
        worst = []
        for o in (ctx.ours[b], ctx.var[(b, "geometry_variant")]):
            st, m = _static(o), o.model
            dev = [abs(st.joint_max[m.joint_ids.index(j)] / IN / v - 1) * 100 for j, v in nodes.items()]
            rev = [(mid, st.member_min[m.member_ids.index(mid)] / m.member_area[m.member_ids.index(mid)] / PSI, opp)
                   for mid, (_, opp) in members.items() if opp is not None and int(mid) < FAR_MEMBER_OFFSET[b]]
            worst.append((max(dev), rev))
        out.append({"bridge": BRIDGE_NAMES[b], "table": TABLE_OF[(b, "none")], "variant": GEOMETRY_VARIANT[b],
                    "primary": worst[0], "other": worst[1]})
    p, d = BRIDGES
    pv, dv = ctx.var[(p, "geometry_variant")].model, ctx.var[(d, "geometry_variant")].model
    om = ctx.ours[d].model
    return {"bridges": out, "variant_joints": near_count(pv, "joint"), "variant_members": near_count(pv, "member"),
            "primary_joints": near_count(ctx.ours[p].model, "joint"), "panels": len(om.deck_x) - 1,
            "span": round((om.deck_x[-1] - om.deck_x[0]) / FT, 2), "limits": (TABLE7[d]["bottom_chord"][1],
                                                                          TABLE7[d]["hanger"][1]),
            "other_panels": panels_text(dv), "names": [BRIDGE_NAMES[b] for b in BRIDGES]}


def condensation(ctx):
    """Per bridge and reduction: the first bridge frequencies and the hanger's static force against the
    full model's (%)."""
    parts = []
    for b in BRIDGES:
        sc = ctx.ours[b].sc
        fleet, layout = build_fleet(sc)
        base, cells = None, []
        for c in ("none", "vertical", "vertical_irs"):
            m = BridgeModel(sc.bridge, condense=c)
            f = m.modes(MODES).frequencies[::2][:SHOWN]
            st = static_pass(m, fleet, layout, travel_distance(layout, m.deck_x))
            vals = (f, st.member_max[m.member_ids.index(str(REPORT_MEMBERS[b]["hanger"][0]))])
            if base is None:
                base = vals
                continue
            cells.append({"name": "Guyan" if c == "vertical" else "IRS",
                          "modes": [(x / y - 1) * 100 for x, y in zip(f, base[0])], "hanger": (vals[1] / base[1] - 1) * 100})
        parts.append({"bridge": BRIDGE_NAMES[b], "cells": cells})
    return {"parts": parts, "modes": f"1–{SHOWN}", "before": IRS_HANGER_STATIC_BEFORE, "irs": ctx.S["sens"]["irs"],
            "irs_vs_final": irs_vs_final(ctx)}


def irs_vs_final(ctx):
    """The largest difference (points) between the IRS and the final model's median, worst and mean
    |bridge_sim − R-447| of any table (the stages' figures)."""
    out = 0.0
    for b in BRIDGES:
        for ic in ICS:
            rows = ctx.S[("stage", b, ic)]
            irs = next(r for r in rows if r[0] == "condensation" and "IRS" in r[1])
            final = next(r for r in rows if r[0] == "final")
            out = max(out, *(abs(x - y) for x, y in zip(irs[2:], final[2:])))
    return out


def couplers(ctx, speed):
    """The R-447 tables with and without couplers (issue 9 §4, issue 20)."""
    parts = []
    for b in BRIDGES:
        cells = [{"table": TABLE_OF[(b, ic)], "without": table_stats(ctx.ours[b], b, ic),
                  "with": table_stats(ctx.var[(b, "couplers")], b, ic),
                  "at_once": table_stats(ctx.var[(b, "couplers_at_once")], b, ic)} for ic in ICS]
        hangers = [ctx.var[(b, "couplers")].impact("bounce_roll", speed, "member", i) for i in REPORT_MEMBERS[b]["hanger"]]
        soft = {"table": TABLE_OF[(b, "bounce_roll")], "median": table_stats(ctx.var[(b, "couplers_soft")], b, "bounce_roll")[0]}
        parts.append({"bridge": BRIDGE_NAMES[b], "cells": cells, "hangers": hangers, "soft": soft})
    return {"parts": parts, "speed": speed, "ramp": ctx.var[(BRIDGES[0], "couplers")].sc.solver.coupler_ramp,
            "soft": SOFT_COUPLER["coupler_stiffness"], "earlier": ALL_AT_FIRST_ENTRY,
            "tables": [TABLE_OF[(b, "bounce_roll")] for b in BRIDGES]}


def data(ctx):
    speed = dash_speed()
    rows = stages(ctx, lambda what: str(text.macro("labels", "stage")(what)).strip())
    hangers = [{"bridge": BRIDGE_NAMES[b], "ids": REPORT_MEMBERS[b]["hanger"], "table": TABLE_OF[(b, "bounce_roll")],
                "before": [ctx.var[(b, "before")].impact("bounce_roll", speed, "member", i) for i in REPORT_MEMBERS[b]["hanger"]],
                "after": [ctx.ours[b].impact("bounce_roll", speed, "member", i) for i in REPORT_MEMBERS[b]["hanger"]],
                "printed": [report_rows(b, "bounce_roll", "members")[str(i)][2][SPEEDS.index(speed)][1]
                            for i in REPORT_MEMBERS[b]["hanger"]]} for b in BRIDGES]
    small = smallest_reversal()
    return {"rows": rows, "floor": REVERSAL_FLOOR * 100, "small": small, "speed": speed,
            "heads": ["Tables " + "/".join(str(TABLE_OF[(b, ic)]) for b in BRIDGES) + ": median / worst / mean" for ic in ICS],
            "hangers": hangers, "item": ROMAN[KINDS.index("hanger")],
            "base_dt": ctx.ours[BRIDGES[0]].sc.solver.dt * 1e3, "geometry": geometry(ctx),
            "condensation": condensation(ctx), "couplers": couplers(ctx, speed)}
