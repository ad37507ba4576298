"""Section 8: between the report's speeds, the fine sweep; the time-step check of its largest
reversal-side impacts; the plots."""
import numpy as np

from ..fmt import f2
from ..ours import Ours
from ..plots import plot_fine_kind, plot_fine_nodes
from ..r447 import (BRIDGE_NAMES, BRIDGES, ICS, KIND_NAMES, KINDS, NODE_GROUPS, REPORT_MEMBERS, SPEEDS, TABLE7,
                    rep_kind_vals, rep_node_vals)
from ..runs import CONVERGENCE_DT
from ..stats import envelope, five_vs_fine
from .conclusions import bands

GAIN_POINTS = 1.0          # a gain between the report's speeds above this counts
BATCHING_BOUND = 1e-10     # points: the five-speed runs and the fine sweep differ by batching alone


def env_name(kind):
    if kind.startswith("node"):
        return f"node {kind[4:]}"
    if kind.endswith("_main"):
        return KIND_NAMES[kind[:-5]] + " (main sign)"
    return KIND_NAMES[kind]


def _maxima(ctx, b, kind, ic, gains):
    fs, fy = ctx.fine_env[(b, ic, kind)]
    lo, hi = bands(ctx)["five"]
    m5 = max((y, s_) for s_, y in zip(fs, fy) if s_ in SPEEDS)
    mi = max((y, s_) for s_, y in zip(fs, fy) if lo <= s_ <= hi)
    ma = max((y, s_) for s_, y in zip(fs, fy))
    if not kind.endswith("_main"):
        gains.append((mi[0] - m5[0], b, kind, ic))
    return [BRIDGE_NAMES[b], env_name(kind), ctx.ic_label[ic], f"{f2(m5[0])} at {m5[1]:g}", f"{f2(mi[0])} at {mi[1]:g}",
            f"{f2(ma[0])} at {ma[1]:g}", f2(mi[0] - m5[0], True)]


def maxima(ctx):
    rows, gains = [], []
    for b in BRIDGES:
        keys = [k for kind in KINDS for k in ([kind, kind + "_main"] if kind == "diagonal" else [kind])]
        for kind in keys + ["node" + g for g in NODE_GROUPS[b]]:
            rows += [_maxima(ctx, b, kind, ic, gains) for ic in ICS]
    g = sorted(gains, reverse=True)
    big = [x for x in g if x[0] > GAIN_POINTS]
    ctx.S["fine_gain_median"] = float(np.median([x[0] for x in g]))
    ctx.S["fine_gain_big"] = (len(big), len(g), GAIN_POINTS)
    top = [{"gain": x[0], "bridge": BRIDGE_NAMES[x[1]], "name": env_name(x[2]), "ic": ctx.ic_label[x[3]]} for x in g[:3]]
    return rows, top


def convergence(ctx):
    """The largest reversal-side impact of each fine sweep at the scenarios' dt and at CONVERGENCE_DT."""
    rows, text = [], []
    for b in BRIDGES:
        f = ctx.fine[b]
        _, mph, ic, best = f.largest_reversal(REPORT_MEMBERS[b]["diagonal"], ICS)
        cells, vals = [], []
        runs = [Ours(b, ctx.runs[f"{b}_dt_{dt:g}"], ctx.load(ctx.paths[f"{b}_dt_{dt:g}"])) for dt in CONVERGENCE_DT]
        for src in [f] + runs:
            r = src.result(ic, mph)
            imp = float(r.impact["member_neg"][src.index("member", best)]) * 100
            vals.append(float(f2(imp)))
            cells.append(f"{src.stress_psi(ic, mph, best, ('dynamic', 'member_min')):.0f} psi, {f2(imp)} %")
        smin = f.stress_psi(ic, mph, best, ("static", "member_min"))
        rows.append([BRIDGE_NAMES[b], f"{mph:g} mph, {ctx.ic_label[ic]}", best, f"{smin:.0f}", *cells])
        text.append({"bridge": BRIDGE_NAMES[b], "first": vals[0], "last": vals[-1],
                     "change": (vals[0] - vals[-1]) / vals[-1] * 100})
    return rows, text, [f"{ctx.fine[BRIDGES[0]].sc.solver.dt * 1e3:g} ms"] + [f"{dt * 1e3:g} ms" for dt in CONVERGENCE_DT]


def plots(ctx):
    """The plots of the fine sweep, written into ctx.img_dir: [(bridge, [(alt text, file)])]."""
    out = []
    for b in BRIDGES:
        imgs = []
        for kind in KINDS:
            renv = {ic: envelope(rep_kind_vals(b, ic, kind)) for ic in ICS}
            fdat = {ic: ctx.fine_env[(b, ic, kind + ("_main" if kind == "diagonal" else ""))] for ic in ICS}
            extra = {ic: ctx.fine_env[(b, ic, kind)] for ic in ICS} if kind == "diagonal" else None
            name = f"{b}_fine_{kind}.png"
            plot_fine_kind(ctx.img_dir / name, b, kind, fdat, renv, (ctx.t7[(b, kind)]["limit"], TABLE7[b][kind][2]),
                           ctx.ic_label, extra)
            imgs.append((f"{BRIDGE_NAMES[b]} {KIND_NAMES[kind]}: impact against speed", (ctx.rel_img / name).as_posix()))
        groups = list(NODE_GROUPS[b])
        name = f"{b}_fine_nodes.png"
        plot_fine_nodes(ctx.img_dir / name, b, {g: {ic: ctx.fine_env[(b, ic, "node" + g)] for ic in ICS} for g in groups},
                        {g: {ic: envelope(rep_node_vals(b, ic, g)) for ic in ICS} for g in groups}, ctx.ic_label)
        imgs.append((f"{BRIDGE_NAMES[b]} nodes: deflection impact against speed", (ctx.rel_img / name).as_posix()))
        out.append((BRIDGE_NAMES[b], imgs))
    return out


def data(ctx):
    rows, top = maxima(ctx)
    ctx.S["rev5"] = max(ctx.t7[(b, "diagonal")]["max"] for b in BRIDGES)
    ctx.S["rev_max"] = max(np.nanmax(ctx.fine_env[(b, ic, "diagonal")][1]) for b in BRIDGES for ic in ICS)
    conv, conv_text, dts = convergence(ctx)
    batching = five_vs_fine(ctx.ours, ctx.fine)
    if not batching <= BATCHING_BOUND:
        raise SystemExit(f"the five-speed runs and the fine sweep differ by {batching:.1e} points, "
                         f"above the batching bound {BATCHING_BOUND:g}")
    return {"bands": bands(ctx), "rows": rows, "top": top, "median": ctx.S["fine_gain_median"],
            "big": ctx.S["fine_gain_big"], "speed_step": SPEEDS[1] - SPEEDS[0], "conv": conv, "conv_text": conv_text,
            "dts": [f"dt = {x}" for x in dts], "base_dt": dts[0], "bound": BATCHING_BOUND, "speeds": SPEEDS, "plots": plots(ctx)}
