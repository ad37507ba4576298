"""Section 5: the ranges of §5.1.1 (members) and §5.1.2 (nodes), and the findings they give."""
import numpy as np

from ..findings import bridge_letter, corrected_impacts, ic_number, inconsistent_cells
from ..fmt import range_text, speeds_text
from ..ours import kind_vals, node_vals
from ..r447 import (BRIDGE_NAMES, BRIDGES, CONCLUSION1, ICS, KIND_NAMES, KINDS, NODE_GROUPS, NODE_RANGES, RANGES,
                    REPORT_MEMBERS, SPEEDS, TABLE_OF, by_speed, close_as_printed, rep_kind_vals, rep_node_vals)
from ..stats import series_range


def check_range(txt, rep):
    """Which of the text's numbers the recomputed range does not give: [(word, value, speeds)]."""
    (lo, lo_at), (hi, hi_at), med = txt
    bad = []
    if not close_as_printed(lo, rep["min"]) or not set(lo_at) & set(rep["min_at"]):
        bad.append(("minimum", lo, lo_at))
    if not close_as_printed(hi, rep["max"]) or not set(hi_at) & set(rep["max_at"]):
        bad.append(("maximum", hi, hi_at))
    if not close_as_printed(med, rep["mean"]):
        bad.append(("median", med, None))
    return bad


def printed(txt, bad):
    """The text's range as printed, a ✗ after each number the tables do not give."""
    (lo, lo_at), (hi, hi_at), med = txt
    flag = {w: " ✗" if any(x[0] == w for x in bad) else "" for w in ("minimum", "maximum", "median")}
    return (f"{lo:g} ({speeds_text(lo_at)}){flag['minimum']} / {hi:g} ({speeds_text(hi_at)}){flag['maximum']} / "
            f"{med:g}{flag['median']}")


def _finding(where, txt, bad, rep, b, ic, what, ids, kind=None):
    """A range of the text that the table does not give, explained if the table's inconsistent cells
    (recomputed from their own dynamic values) account for it."""
    tn = TABLE_OF[(b, ic)]
    f = {"kind": "range", "where": where, "bad": bad, "table": tn, "rep": range_text(rep), "fixed": None, "rep_range": rep,
         "bridge": b, "ic": ic, "item": kind, "letter": bridge_letter(b),
         "para": f"{bridge_letter(b)}{ic_number(ic)}", "bridge_name": BRIDGE_NAMES[b],
         "kind_name": KIND_NAMES[kind] if kind else None}
    fixed = series_range(by_speed(corrected_impacts(b, ic, what, ids)), SPEEDS)
    if not check_range(txt, fixed):
        cells = [f"{what[:-1]} {i} at {s} mph" for i in ids for s in SPEEDS if (tn, what, str(i), s) in inconsistent_cells()]
        f.update(cause="misprint", fixed={"cells": cells, "range": range_text(fixed)})
    elif kind is not None and any(w == "maximum" and set(at) & set(CONCLUSION1[(b, ic)][0][kind]) for w, _, at in bad):
        f["cause"] = "other_results"         # the text's maximum is conclusion 1's, not the table's
    else:
        f["cause"] = "wrong_cell"
    return f


def _copied(b, ic, kind, bad):
    """The kind whose range the text repeats for this one, where that range is the other kind's own."""
    txt = RANGES[(b, ic)][kind]
    return next((k for k in KINDS if k != kind and RANGES[(b, ic)][k] == txt and bad
                 and not check_range(txt, series_range(rep_kind_vals(b, ic, k), SPEEDS))), None)


def member_tables(ctx):
    out = []
    for b in BRIDGES:
        for ic in ICS:
            rows = []
            for kind in KINDS:
                txt = RANGES[(b, ic)][kind]
                rep = series_range(rep_kind_vals(b, ic, kind), SPEEDS)
                bad = check_range(txt, rep)
                copied = _copied(b, ic, kind, bad)
                if copied:
                    ctx.copied.append((b, ic, kind, copied, ctx.ic_label[ic]))
                elif bad:
                    ctx.findings.append(_finding(("5.1.1", BRIDGE_NAMES[b], ctx.ic_label[ic], KIND_NAMES[kind]), txt,
                                                 bad, rep, b, ic, "members", REPORT_MEMBERS[b][kind], kind))
                rows.append([KIND_NAMES[kind], printed(txt, bad), range_text(rep),
                             range_text(series_range(kind_vals(ctx.ours[b], b, ic, kind), SPEEDS))])
            out.append({"bridge": BRIDGE_NAMES[b], "ic": ctx.ic_label[ic], "para": f"{bridge_letter(b)}{ic_number(ic)}",
                        "rows": rows})
    return out


def node_tables(ctx):
    out = []
    for b in BRIDGES:
        rows = []
        for ic in ICS:
            for g in NODE_GROUPS[b]:
                txt = NODE_RANGES[(b, ic)][g]
                rep = series_range(rep_node_vals(b, ic, g), SPEEDS)
                bad = check_range(txt, rep)
                if bad:
                    ctx.findings.append(_finding(("5.1.2", BRIDGE_NAMES[b], f"node {g}", ctx.ic_label[ic]), txt, bad,
                                                 rep, b, ic, "nodes", NODE_GROUPS[b][g]))
                rows.append([f"node {g}", ctx.ic_label[ic], printed(txt, bad), range_text(rep),
                             range_text(series_range(node_vals(ctx.ours[b], b, ic, g), SPEEDS))])
        out.append({"bridge": BRIDGE_NAMES[b], "rows": rows})
    return out


def commentary(ctx):
    """Per bridge and initial condition: the mean of the kinds' "median" (mean) impacts, and the kinds
    with the largest and smallest, R-447's and ours."""
    out = []
    for b in BRIDGES:
        for ic in ICS:
            r = {k: series_range(rep_kind_vals(b, ic, k), SPEEDS)["mean"] for k in KINDS}
            o = {k: series_range(kind_vals(ctx.ours[b], b, ic, k), SPEEDS)["mean"] for k in KINDS}
            ctx.S[("means", b, ic)] = (float(np.mean(list(r.values()))), float(np.mean(list(o.values()))))
            rk, ok = sorted(KINDS, key=r.get), sorted(KINDS, key=o.get)
            out.append({"bridge": BRIDGE_NAMES[b], "ic": ctx.ic_label[ic], "means": ctx.S[("means", b, ic)],
                        "largest": (KIND_NAMES[rk[-1]], KIND_NAMES[ok[-1]]), "smallest": (KIND_NAMES[rk[0]], KIND_NAMES[ok[0]])})
    return out


def data(ctx):
    return {"members": member_tables(ctx), "nodes": node_tables(ctx), "commentary": commentary(ctx)}
