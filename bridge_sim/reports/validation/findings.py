"""What looks like errors in R-447, found by recomputing its text and Table 7 from its Tables 3-6.

A finding is a dict: its "kind" (the macro of templates/findings.md.j2 that words it), its "cause"
(a key of CAUSES, or None) and the numbers it states. The sections add the findings of the checks
they make (ranges, Table 7, conclusions); this module adds those of the tables' own arithmetic and of
§5.2."""
import collections
import re
import statistics

from ...arema import limit_percent
from . import calibration
from .r447 import (BRIDGE_NAMES, BRIDGES, CONCLUSION1, ICS, KIND_NAMES, KINDS, RANGES, REPORT_MEMBERS, SEC52, SPEEDS,
                   TABLE7, TABLE_OF, TABLES, close_as_printed, printed_decimals, raw, report_impacts, report_rows,
                   tension_side_max)
from .stats import series_range

FT = 0.3048
# The root causes, in the order the document lists them: key -> its heading.
CAUSES = {"ocr": "OCR misreading", "misprint": "error in the report", "wrong_cell": "error in the report",
          "other_results": "error in the report", "copied_line": "error in the report", "label": "error in the report",
          "local_maxima": "not an error", "tension_side": "not an error", "rounded": "not an error",
          "median_word": "not an error"}


def bridge_letter(b):
    """The letter of a bridge's paragraphs in §5.1.1 (A, B)."""
    return "AB"[BRIDGES.index(b)]


def ic_number(ic):
    """The number of an initial condition's paragraph in §5.1.1 (A1, A2) and conclusion 1 (i, ii)."""
    return ICS.index(ic) + 1


def _check_cell(dyn, imp, ref):
    """(calculated %, whether the printed impact disagrees with it beyond the rounding of both)."""
    calc = (dyn / ref - 1) * 100
    tol = (0.5 * 10 ** -printed_decimals(dyn) * (1 + abs(dyn / ref))) / abs(ref) * 100
    if imp is None:
        return calc, calc > tol
    tol += 0.5 * 10 ** -printed_decimals(imp)
    return calc, abs(imp - calc) > 1.01 * tol


def inconsistent_cells():
    """{(table, 'members'|'nodes', id, speed): (printed %, % from its DYNAMIC / MAX. STATIC)} for the cells
    whose printed impact does not follow from their own values (beyond the rounding of both)."""
    out = {}
    for n, t in TABLES.items():
        for key in ("members", "nodes"):
            for iid, st, opp, cells in t[key]:
                for s, (dyn, imp) in zip(SPEEDS, cells):
                    calc, bad = _check_cell(dyn, imp, st if (dyn > 0) == (st > 0) else opp)
                    if bad:
                        out[(n, key, str(iid), s)] = (imp, calc)
    return out


def corrected_impacts(bridge, ic, what, ids):
    """report_impacts with the inconsistent cells recomputed from their dynamic and static values."""
    bad = inconsistent_cells()
    n = TABLE_OF[(bridge, ic)]
    out = []
    for i in ids:
        row = []
        for s, v in zip(SPEEDS, report_impacts(bridge, ic, what, [i])[0]):
            c = bad.get((n, what, str(i), s))
            row.append(c[1] if c is not None else v)
        out.append(row)
    return out


def _cell_finding(n, key, iid, s, imp, calc, bad):
    st, opp, cells = report_rows(TABLES[n]["bridge"], TABLES[n]["ic"], key)[iid]
    k = SPEEDS.index(s)
    dyn = cells[k][0]
    f = {"kind": "cell", "cause": "misprint", "table": n, "what": key[:-1], "id": iid, "speed": s, "printed": imp,
         "dynamic": dyn, "static": st if (dyn > 0) == (st > 0) else opp, "calc": calc, "twin": None}
    # a row of the other truss printing the same impact with a consistent dynamic value
    twins = [r for r in TABLES[n][key] if str(r[0]) != iid and r[3][k][1] == imp and r[1] == st
             and (n, key, str(r[0]), s) not in bad]
    if twins and imp is not None:
        f.update(twin=twins[0][0], twin_dynamic=twins[0][3][k][0], cause="ocr" if key == "members" else "misprint")
    return f


def internal_consistency_findings():
    bad = inconsistent_cells()
    return [_cell_finding(n, key, iid, s, imp, calc, bad) for (n, key, iid, s), (imp, calc)
            in sorted(bad.items(), key=lambda x: (x[0][0], x[0][1], int(x[0][2]), x[0][3]))]


def median_example():
    """§5.1's "median (average)" against the mean and the median of the first bridge's bottom chord."""
    b, ic, kind = BRIDGES[0], ICS[0], KINDS[0]
    vals = report_impacts(b, ic, "members", [REPORT_MEMBERS[b][kind][0]])[0]
    return {"bridge": BRIDGE_NAMES[b], "kind_name": KIND_NAMES[kind], "printed": RANGES[(b, ic)][kind][2],
            "mean": sum(vals) / len(vals), "median": statistics.median(vals)}


def copied_line_findings(repeated):
    """§5.1.1 lines that repeat another kind's range: repeated is [(bridge, ic, kind, the kind copied)]."""
    out = []
    for b, ic, kind, other, ic_label in repeated:
        member = REPORT_MEMBERS[b][kind][0]
        words = CONCLUSION1[(b, ic)][1]
        said = re.search(r"gradually increase[^,.;]*", words)
        out.append({"kind": "copied_line", "cause": "copied_line", "label": f"{bridge_letter(b)}{ic_number(ic)}",
                    "bridge": BRIDGE_NAMES[b], "ic": ic_label, "copy_kind": KIND_NAMES[kind], "kind_name": KIND_NAMES[other],
                    "other_word": other.replace("_", " "),
                    "text": RANGES[(b, ic)][other], "other_member": REPORT_MEMBERS[b][other][0], "member": member,
                    "table": TABLE_OF[(b, ic)], "said": said.group(0) if said else None,
                    "range": series_range([[v] for v in report_impacts(b, ic, "members", [member])[0]], SPEEDS)})
    return out


def sec52_findings():
    """§5.2's percentages recomputed from Table 7."""
    out = []
    for b in BRIDGES:
        s = SEC52[b]
        ratios = {k: TABLE7[b][k][0] / TABLE7[b][k][1] * 100 for k in KINDS}
        top = max(ratios, key=ratios.get)
        base = {"bridge": BRIDGE_NAMES[b], "para": BRIDGES.index(b) + 1, "cause": "tension_side"}
        if abs(ratios[top] - s["model_of_limit"]) > 1.0:
            out.append({**base, "kind": "model_of_limit", "said": s["model_of_limit"], "kind_name": KIND_NAMES[top],
                        "ra": TABLE7[b][top][0], "rl": TABLE7[b][top][1], "ratio": ratios[top]})
        for k, v in s["test_of_model"].items():
            calc = TABLE7[b][k][2] / TABLE7[b][k][0] * 100
            if abs(calc - v) > 1.0:
                out.append({**base, "kind": "test_of_model", "cause": None, "kind_name": KIND_NAMES[k], "said": v,
                            "calc": calc})
        for k, v in s["differences"].items():
            ra, _, rt = TABLE7[b][k]
            calc = (ra - rt) / rt * 100
            if abs(calc - v) > 1.0:
                implied = rt * (1 + v / 100)
                ts = tension_side_max(b, k)
                hit = ts is not None and f"{ts[0]:.2f}" == f"{implied:.2f}"
                out.append({**base, "kind": "difference", "kind_name": KIND_NAMES[k], "said": v, "ra": ra, "rt": rt,
                            "calc": calc, "implied": implied, "tension": ts if hit else None,
                            "tension_table": TABLE_OF[(b, tension_ic(b, k, ts))] if hit else None})
    return out


def tension_ic(b, kind, best):
    """The initial condition of the table where tension_side_max's cell is."""
    value, member, speed = best
    return next(ic for ic in ICS if report_rows(b, ic, "members")[str(member)][2][SPEEDS.index(speed)][1] == value)


def hanger_span_finding():
    """Table 7's Devil's River hanger limit against the obvious reading of its span: equal panels of
    the span R-447 gives (§4.1), as many as the model's."""
    b = BRIDGES[1]
    rep_h = TABLE7[b]["hanger"][1]
    span_ft, spacing_ft = raw()["section_4_1"][b]["span_ft"], raw()["section_4_1"][b]["truss_spacing_ft"]
    panels = calibration.DEVILS_PANEL_COUNT
    h = limit_percent("hanger", span_ft * FT, span_ft / panels * FT, spacing_ft * FT)
    if round(h, 1) == rep_h:
        return []
    lo, hi = (calibration.hanger_panel(rep_h + d) for d in (0.05, -0.05))
    return [{"kind": "hanger_span", "cause": "rounded", "bridge": BRIDGE_NAMES[b], "printed": rep_h, "panels": panels,
             "span": span_ft, "panel": span_ft / panels, "limit": h, "panel_lo": lo, "panel_hi": hi,
             "model_span": calibration.DEVILS_SPAN_FT}]


def extra_findings(repeated):
    """Statements of §5.2 and §5.1.1 recomputed from Table 7 and Tables 3-6, and what the text shows."""
    return (copied_line_findings(repeated) + sec52_findings() + hanger_span_finding()
            + [{"kind": "median_word", "cause": "median_word", **median_example()},
               {"kind": "label", "cause": "label"}])


def group(findings):
    """[(heading, cause key, [findings])] by root cause, in the order of CAUSES, then the unclassified."""
    out = [(CAUSES[c], c, [f for f in findings if f["cause"] == c]) for c in CAUSES]
    out = [g for g in out if g[2]]
    left = [f for f in findings if f["cause"] not in CAUSES]
    return out + ([("not classified", None, left)] if left else [])


def possessive(name):
    return name + ("'" if name.endswith("s") else "'s")


def shared_misprint(fs):
    """Of the misprinted cells: how many, and the value most of them print with the cell of the same
    table that prints it consistently: (count, what, shared, value, (id, speed) or None)."""
    cells = [f for f in fs if f["kind"] == "cell"]
    value, shared = collections.Counter(f["printed"] for f in cells).most_common(1)[0]
    n, key = cells[0]["table"], cells[0]["what"] + "s"
    bad = inconsistent_cells()
    twin = next(((str(r[0]), sp) for r in TABLES[n][key] for sp, (_, imp) in zip(SPEEDS, r[3])
                 if imp == value and (n, key, str(r[0]), sp) not in bad), None)
    return {"count": len(cells), "what": cells[0]["what"], "shared": shared, "value": value, "twin": twin}


def wrong_cells(fs):
    """Per range finding, its first number the table does not give: the value, or only its speed."""
    out = []
    for f in fs:
        word, value, at = f["bad"][0]
        key = {"minimum": "min", "maximum": "max"}[word]
        r = f["rep_range"]
        out.append({"kind": possessive(KIND_NAMES[f["item"]]), "word": word, "value": value, "at": at,
                    "rep": r[key], "rep_at": r[key + "_at"], "speed_only": close_as_printed(value, r[key])})
    return {"letter": fs[0]["letter"], "entries": out}


def tension_side():
    """§5.2's figures of the first bridge's diagonals, from the tension side of its tables."""
    b = BRIDGES[0]
    return {"said": SEC52[b], "best": tension_side_max(b, "diagonal"), "test": TABLE7[b]["diagonal"][2],
            "bridge": BRIDGE_NAMES[b]}


def local_maxima(fs):
    """The remarks on other speeds that conclusion 1's words make (its parentheticals)."""
    quotes = [q for f in fs for q in re.findall(r"\(([^)]*mph[^)]*)\)", f["words"])]
    return {"numeral": fs[0]["numeral"], "quotes": list(dict.fromkeys(quotes))}


def cause_data(cause, fs):
    """What the explanation of a root cause states, from its findings."""
    if cause == "misprint":
        return shared_misprint(fs)
    if cause == "wrong_cell":
        return wrong_cells(fs)
    if cause == "tension_side":
        return tension_side()
    if cause == "local_maxima":
        return local_maxima(fs)
    return {}
