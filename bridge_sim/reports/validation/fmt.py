"""How the document prints numbers (the templates' filters) and its Markdown tables."""
import math

from ...report import fmt


def f4(x):
    """4 significant figures, as R-447 prints (bridge_sim.report.fmt; '—' for None/NaN)."""
    return fmt(x) or "—"


def _fixed(x, decimals, signed):
    if x is None or not math.isfinite(x):
        return "—"
    x = 0.0 if abs(x) < 0.5 * 10.0 ** -decimals else x
    return f"{x:+.{decimals}f}" if signed else f"{x:.{decimals}f}"


def f2(x, signed=False):
    return _fixed(x, 2, signed)


def f1(x, signed=False):
    return _fixed(x, 1, signed)


def rnum(x):
    """A number of the report as it was printed (the data keep its digits, less trailing zeros)."""
    return f"{x:g}"


def minus(x):
    """A number as printed (%g), with a true minus sign."""
    return f"{x:g}".replace("-", "−")


def imp_cell(v):
    """An impact %: the report's '—' for negative values, with the value kept in parentheses."""
    if v is None or not math.isfinite(v):
        return "—"
    return f4(v) if v >= 0 else f"— ({v:.2f})"


def speeds_text(ss):
    return " and ".join(str(int(s)) if float(s).is_integer() else f"{s:g}" for s in ss) + " mph" if ss else "—"


def range_text(r):
    """min (speeds) / max (speeds) / mean of a series_range, or '—'."""
    if r is None:
        return "—"
    return (f"{f2(r['min'])} ({speeds_text(r['min_at'])}) / {f2(r['max'])} ({speeds_text(r['max_at'])}) / "
            f"{f2(r['mean'])}")


def table(head, rows, align=None):
    out = ["| " + " | ".join(head) + " |", "|" + "|".join(align or ["---"] * len(head)) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def fixed(x, decimals=0):
    """x with `decimals` decimals (Python's rounding, as the document always printed)."""
    return f"{x:.{decimals}f}"


def sci(x, digits=1):
    return f"{x:.{digits}e}"


WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve")


def words(n):
    """A small count in words (as the prose reads), larger ones in digits."""
    return WORDS[n] if 0 <= n < len(WORDS) else str(n)


FILTERS = {"words": words, "f4": f4, "f2": f2, "f1": f1, "rnum": rnum, "g": rnum, "minus": minus, "imp_cell": imp_cell,
           "speeds": speeds_text, "range_text": range_text, "fixed": fixed, "sci": sci}
