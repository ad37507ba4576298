"""Section 10: sensitivity to the numerical choices and to two unknown inputs."""
import numpy as np

from ..fmt import f4
from ..ours import REVERSAL_FLOOR
from ..r447 import BRIDGE_NAMES, BRIDGES, ICS, KIND_NAMES, KINDS, NODE_GROUPS, REPORT_MEMBERS, SPEEDS
from ..runs import PERTURBATIONS, VARIANTS
from .inputs import MODES, SHOWN

SAME_ORDER = 0.4     # a change above this share of the difference to the report is "of the same order"


def _kind_row(ctx, b, kind, names, sens):
    ours = ctx.ours[b]
    row = [BRIDGE_NAMES[b], KIND_NAMES[kind], f4(ctx.t7[(b, kind)]["max"])]
    cells = [(ic, s_, i) for ic in ICS for s_ in SPEEDS for i in REPORT_MEMBERS[b][kind]]
    for n in names:
        src = ctx.var[(b, n)]
        ch = [abs(src.main_sign_impact(ic, s_, i) - ours.main_sign_impact(ic, s_, i)) for ic, s_, i in cells]
        sens[n] += ch
        row += [f4(max(src.robust_impact(ic, s_, "member", i) for ic, s_, i in cells)), f"{np.mean(ch):.2f}"]
    return row


def _node_row(ctx, b, g, names):
    ours = ctx.ours[b]
    cells = [(ic, s_, j) for ic in ICS for s_ in SPEEDS for j in NODE_GROUPS[b][g]]
    row = [BRIDGE_NAMES[b], f"node {g}", f4(max(ours.impact(ic, s_, "joint", j) for ic, s_, j in cells))]
    for n in names:
        src = ctx.var[(b, n)]
        ch = [abs(src.impact(ic, s_, "joint", j) - ours.impact(ic, s_, "joint", j)) for ic, s_, j in cells]
        row += [f4(max(src.impact(ic, s_, "joint", j) for ic, s_, j in cells)), f"{np.mean(ch):.2f}"]
    return row


def floor_frequencies(ctx):
    """The change (%) of the first distinct bridge frequencies under the floor-mass perturbation: (least,
    most) over both bridges."""
    name = next(n for n, (floor, _) in PERTURBATIONS.items() if floor != 1.0)
    ch = []
    for b in BRIDGES:
        f0 = ctx.ours[b].model.modes(MODES).frequencies[::2][:SHOWN]
        f1 = ctx.var[(b, name)].model.modes(MODES).frequencies[::2][:SHOWN]
        ch += [(x / y - 1) * 100 for x, y in zip(f1, f0)]
    return max(ch), min(ch)


def data(ctx):
    names = list(VARIANTS) + list(PERTURBATIONS)
    sens = {n: [] for n in names}
    rows = []
    for b in BRIDGES:
        rows += [_kind_row(ctx, b, kind, names, sens) for kind in KINDS]
        rows += [_node_row(ctx, b, g, names) for g in NODE_GROUPS[b]]
    head = ["bridge", "kind", "max % (baseline)"] + [x for n in names for x in (f"max % ({n})", f"mean change ({n})")]
    spread = float(np.mean([abs(x) for dd in ctx.diffs_all.values() for x in dd]))
    ctx.S["sens"] = {n: float(np.mean(v)) for n, v in sens.items()}
    ctx.S["spread"] = spread
    s = ctx.S["sens"]
    inputs = max(s[n] for n in PERTURBATIONS)
    base_dt = ctx.ours[BRIDGES[0]].sc.solver.dt * 1e3
    return {"head": head, "rows": rows, "names": names, "sens": s, "spread": spread, "inputs": inputs,
            "same_order": max(s["cd_condensed"], inputs) > SAME_ORDER * spread, "floor": REVERSAL_FLOOR * 100,
            "variants": variants(), "perturbations": perturbations(), "base_dt": base_dt,
            "sens_dt": s[next(v["name"] for v in variants() if v["kind"] == "dt")], "frequencies": floor_frequencies(ctx)}


def variants():
    """The numerical variants, each with what it changes (its template's wording)."""
    out = []
    for name, ov in VARIANTS.items():
        kind = "dt" if "dt" in ov else "integrator" if "integrator" in ov else ov.get("condense")
        out.append({"name": name, "kind": kind, "dt": ov.get("dt", 0) * 1e3})
    return out


def perturbations():
    return [{"name": n, "what": "floor" if floor != 1.0 else "inertia", "pct": ((floor if floor != 1.0 else inertia) - 1) * 100}
            for n, (floor, inertia) in PERTURBATIONS.items()]
