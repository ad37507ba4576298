"""The summary (computed last, printed after the header)."""
from ..context import table7_items
from ..fmt import f2, f4, rnum
from ..r447 import BRIDGE_NAMES, BRIDGES, ICS, KIND_NAMES, TABLE_OF
from ..runs import PERTURBATIONS

SHARP_DROP = 5.0      # points within the window after the peak: the hangers "sharply decrease" (conclusion 3)


def _table7_rows(ctx):
    return [[BRIDGE_NAMES[b], KIND_NAMES[kind], rnum(ra), f4(o["max"]) + (" (c)" if o["reversal"] else ""), f4(o["main"]),
             f"{rl:.1f}", f"{o['limit']:.2f}", f"{rt:g}"] for b, kind, (ra, rl, rt), o in table7_items(ctx.t7)]


def _ranges_rows(ctx):
    rows = []
    for b in BRIDGES:
        for ic in ICS:
            m, a, n = ctx.S[("cells", b, ic)]
            r, o = ctx.S[("means", b, ic)]
            rows.append([BRIDGE_NAMES[b], ctx.ic_label[ic], f"{r:.2f}", f"{o:.2f}", f"{a:.2f}", f"{m:+.2f}"])
    return rows


def _stage_rows(ctx):
    rows = []
    for b in BRIDGES:
        for ic in ICS:
            for stage, what, med, worst, mean in ctx.S[("stage", b, ic)]:
                if stage in ("before", "final"):
                    rows.append([BRIDGE_NAMES[b], f"Table {TABLE_OF[(b, ic)]}", stage, what, f2(med), f2(worst),
                                 f2(mean)])
    return rows


def data(ctx):
    S = ctx.S
    named = [{"bridge": BRIDGE_NAMES[b], "kind": KIND_NAMES[k], "share": p} for b, k, p in S["c4"]["fine_in_main"]]
    return {"table7_rows": _table7_rows(ctx), "ranges_rows": _ranges_rows(ctx), "stage_rows": _stage_rows(ctx),
            "static_defl": max(S[("static", b)] for b in BRIDGES), "static_stress": max(S[("static_m", b)] for b in BRIDGES),
            "c1": S["c1"], "c2": S["c2"], "c3": S["c3"], "hangers_sharp": min(S["hanger_drops"]) > SHARP_DROP,
            "hanger_drops": (min(S["hanger_drops"]), max(S["hanger_drops"])), "drop_window": S["hanger_window"],
            "c4_five_main": [f"{BRIDGE_NAMES[b]} {KIND_NAMES[k]}" for b, k, _ in S["c4"]["five_main"]],
            "c4_fine_in_main": named, "fine_gain_median": S["fine_gain_median"], "fine_gain_big": S["fine_gain_big"],
            "inputs_sens": max(S["sens"][n] for n in PERTURBATIONS), "cd_sens": S["sens"]["cd_condensed"],
            "spread": S["spread"], "n_findings": S["n_findings"], "root_causes": S["root_causes"]}
