"""Section 1, continued: which way the initial conditions point, and the roll sign."""
from ..fmt import f2
from ..r447 import BRIDGE_NAMES, BRIDGES, TABLE_OF
from ..runs import IC_UP, SCENARIOS, r447_ic
from ..stats import near_far, table_stats

ROLL_READINGS = (("lowers the near-truss side (kept)", None), ("lowers the far-truss side", "roll_reversed"))


def data(ctx):
    rows = []
    ic = "bounce_roll"
    for b in BRIDGES:
        for label, run in ROLL_READINGS:
            src = ctx.ours[b] if run is None else ctx.var[(b, run)]
            med, worst, mean, n = table_stats(src, b, ic)
            r, agree, m = near_far(src, b, ic)
            rows.append([BRIDGE_NAMES[b], f"Table {TABLE_OF[(b, ic)]}", label, f2(med), f2(worst), f2(mean),
                         f"{r:+.2f}", f"{agree * 100:.0f} % of {m}"])
    ctx.S["roll"] = rows
    before = next(c for c in IC_UP if c["name"] == ic)
    return {"rows": rows, "ic": r447_ic(SCENARIOS[BRIDGES[0]][0], ic), "before": before,
            "tables": [TABLE_OF[(b, ic)] for b in BRIDGES]}
