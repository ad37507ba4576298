"""Section 4: impact per member, node and speed (Tables 3-6), and the speed trends per row."""
import math

import numpy as np

from .. import paths
from ..fmt import imp_cell
from ..r447 import BRIDGE_NAMES, BRIDGES, ICS, SPEEDS, TABLE_OF, report_rows, reversal_governs
from ..runs import SCENARIOS
from ..stats import MIN_TREND_POINTS, speed_correlation

GOOD_TREND = 0.5      # a row's speed correlation above this: the same trend


def _rows(o, ic, what, key, b, diffs):
    rows = []
    for iid, (st, opp, cells) in report_rows(b, ic, key).items():
        row = [iid, o.kind_of(iid).replace("_", " ") if what == "member" else "node"]
        for s, (dyn, imp) in zip(SPEEDS, cells):
            c = o.cell(ic, s, what, iid)
            rc = imp_cell(imp) + (" (c)" if imp is not None and reversal_governs(st, dyn) else "")
            oc = imp_cell(c["impact"]) + (" (c)" if c["sign"] * (1 if c["primary"] > 0 else -1) < 0 else "")
            row += [rc, oc]
            if imp is not None and math.isfinite(c["impact"]):
                diffs.append(c["impact"] - imp)
        rows.append(row)
    return rows


def data(ctx):
    tables = []
    for b in BRIDGES:
        for ic in ICS:
            diffs = []
            parts = [_rows(ctx.ours[b], ic, what, key, b, diffs) for what, key in (("member", "members"), ("joint", "nodes"))]
            ctx.diffs_all[(b, ic)] = diffs
            a = np.asarray(diffs)
            ctx.S[("cells", b, ic)] = (float(np.mean(a)), float(np.mean(np.abs(a))), int(a.size))
            tables.append({"n": TABLE_OF[(b, ic)], "bridge": BRIDGE_NAMES[b], "ic": ctx.ic_label[ic], "parts": parts,
                           "size": int(a.size), "mean": float(np.mean(a)), "mean_abs": float(np.mean(np.abs(a))),
                           "largest": float(a[np.argmax(np.abs(a))]), "higher": int((a > 0).sum())})
    head = ["item", "kind"] + [x for s in SPEEDS for x in (f"{s} mph R-447", f"{s} mph ours")]
    return {"tables": tables, "head": head, "results": paths.RESULTS.as_posix(),
            "scenarios": [SCENARIOS[b][0] for b in BRIDGES]}


def trends(ctx):
    """Per row of Tables 3-6, the correlation of our impact against the report's over the speeds."""
    bridges, summary = [], {}
    for b in BRIDGES:
        rows = []
        for what, key in (("member", "members"), ("joint", "nodes")):
            for iid in report_rows(b, "none", key):
                row = [iid, ctx.ours[b].kind_of(iid).replace("_", " ") if what == "member" else "node"]
                for ic in ICS:
                    rep = [c[1] for c in report_rows(b, ic, key)[iid][2]]
                    r = speed_correlation([ctx.ours[b].impact(ic, sp, what, iid) for sp in SPEEDS], rep)
                    summary.setdefault((b, ic), []).append(r)
                    row.append("—" if not math.isfinite(r) else f"{r:+.2f}")
                rows.append(row)
        bridges.append({"name": BRIDGE_NAMES[b], "rows": rows,
                        "head": ["item", "kind"] + [f"Table {TABLE_OF[(b, ic)]} ({ctx.ic_label[ic]})" for ic in ICS]})
    parts = []
    for (b, ic), rs in summary.items():
        ok = [r for r in rs if math.isfinite(r)]
        ctx.S[("trend", b, ic)] = (float(np.median(ok)), sum(r > GOOD_TREND for r in ok), sum(r < 0 for r in ok), len(ok))
        m, good, neg, n = ctx.S[("trend", b, ic)]
        parts.append({"table": TABLE_OF[(b, ic)], "median": m, "good": good, "negative": neg, "n": n})
    return {"bridges": bridges, "parts": parts, "good": GOOD_TREND, "min_points": MIN_TREND_POINTS}
