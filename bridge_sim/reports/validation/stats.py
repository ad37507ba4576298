"""Statistics as the report computes them, and the comparisons of ours against its tables."""
import math
import statistics

import numpy as np

from .r447 import BRIDGES, FAR_JOINT_OFFSET, FAR_MEMBER_OFFSET, ICS, REPORT_MEMBERS, SPEEDS, report_rows

# Values this close (relative) are one value: a tie between members of the two trusses, which the
# model makes equal and floating point may order either way, goes to the first candidate.
TIE = 1e-9
# Fine-sweep curves: a step down by more than this many points is a decrease; a local maximum counts
# as a peak when it stands this many points above the lowest value PEAK_WINDOW speeds either side.
STEP_POINTS = 1.0
PEAK_WINDOW = 5
MIN_TREND_POINTS = 3        # speeds with a value on both sides for a speed correlation


def first_max(items, key):
    """The first of `items` whose key is the largest, to within TIE: ties go to the earlier item, so
    that the choice does not depend on floating-point noise (e.g. the lower member id)."""
    items = list(items)
    vals = [key(x) for x in items]
    hi = max(vals)
    return next(x for x, v in zip(items, vals) if v >= hi - TIE * max(abs(hi), 1.0))


def series_range(values_by_speed, speeds):
    """(min, [speeds], max, [speeds], mean, median, n) over every non-negative value at every speed,
    as §5.1 does ("neglecting [negative] values"; the extremes of either truss and of symmetric
    nodes). values_by_speed: [[values at speed k]]."""
    pts = [(v, s) for vals, s in zip(values_by_speed, speeds) for v in vals
           if v is not None and math.isfinite(v) and v >= 0]
    if not pts:
        return None
    lo = min(v for v, _ in pts)
    hi = max(v for v, _ in pts)
    vals = [v for v, _ in pts]
    return {"min": lo, "min_at": sorted({s for v, s in pts if v == lo}), "max": hi,
            "max_at": sorted({s for v, s in pts if v == hi}), "mean": sum(vals) / len(vals),
            "median": statistics.median(vals), "n": len(vals)}


def envelope(values_by_speed):
    """Per speed, the largest value of any item (the report's curves, Figures 6-17)."""
    out = []
    for vals in values_by_speed:
        ok = [v for v in vals if v is not None and math.isfinite(v)]
        out.append(max(ok) if ok else float("nan"))
    return out


def argmax_speeds(env, speeds, rel=0.0):
    ok = [(v, s) for v, s in zip(env, speeds) if math.isfinite(v)]
    if not ok:
        return []
    hi = max(v for v, _ in ok)
    return [s for v, s in ok if v >= hi - rel]


def speed_correlation(ours_vals, rep_vals):
    """Pearson correlation of impact against speed, ours against the report's, over the speeds where
    both have a value (at least MIN_TREND_POINTS, and neither constant); NaN otherwise."""
    pts = [(o, r) for o, r in zip(ours_vals, rep_vals) if r is not None and o is not None and math.isfinite(o)]
    if len(pts) < MIN_TREND_POINTS:
        return float("nan")
    a = np.array(pts, float)
    if np.ptp(a[:, 0]) == 0 or np.ptp(a[:, 1]) == 0:
        return float("nan")
    return float(np.corrcoef(a[:, 0], a[:, 1])[0, 1])


def peaks(y):
    """Local maxima of a curve that stand STEP_POINTS above the lowest value within PEAK_WINDOW on
    either side."""
    k = 0
    for i in range(1, y.size - 1):
        if y[i] >= y[i - 1] and y[i] >= y[i + 1]:
            lo_l = y[max(0, i - PEAK_WINDOW):i].min()
            lo_r = y[i + 1:i + 1 + PEAK_WINDOW].min()
            if y[i] - max(lo_l, lo_r) >= STEP_POINTS:
                k += 1
    return k


def monotonic_count(fine_env):
    """How many governing-sign fine-sweep curves never step down by more than STEP_POINTS, and the
    median number of peaks of a curve."""
    n = mono = 0
    counts = []
    for (b, ic, kind), (fs, fy) in fine_env.items():
        if kind.endswith("_main"):
            continue
        y = np.asarray(fy, float)
        n += 1
        mono += bool(np.all(np.diff(y) > -STEP_POINTS))
        counts.append(peaks(y))
    return {"n": n, "mono": mono, "med_peaks": int(np.median(counts))}


def table_stats(src, b, ic):
    """|ours − R-447| over the cells of the table of (bridge, ic) that have a value on both sides:
    (median, worst, mean, n). Ours: the governing impact, a static extreme below REVERSAL_FLOOR of the
    other counted as no reversal (Ours.robust_impact; the same as the governing one for the full model)."""
    diffs = []
    for what, key in (("member", "members"), ("joint", "nodes")):
        for iid, (_, _, cells) in report_rows(b, ic, key).items():
            for sp, (_, imp) in zip(SPEEDS, cells):
                v = src.robust_impact(ic, sp, what, iid)
                if imp is not None and math.isfinite(v):
                    diffs.append(v - imp)
    a = np.abs(diffs)
    return float(np.median(a)), float(a.max()), float(a.mean()), int(a.size)


def near_far(src, b, ic):
    """Correlation of (near − far truss) impact, ours against R-447's, over the rows and speeds of the
    table (b, ic), and the share of cells where the same truss is higher."""
    ours, rep = [], []
    for what, key, off in (("member", "members", FAR_MEMBER_OFFSET[b]), ("joint", "nodes", FAR_JOINT_OFFSET[b])):
        rows = report_rows(b, ic, key)
        for iid in rows:
            far = str(int(iid) + off)
            if far not in rows:
                continue
            for k, sp in enumerate(SPEEDS):
                rn, rf = rows[iid][2][k][1], rows[far][2][k][1]
                if rn is None or rf is None:
                    continue
                rep.append(rn - rf)
                ours.append(src.robust_impact(ic, sp, what, iid) - src.robust_impact(ic, sp, what, far))
    ours, rep = np.array(ours), np.array(rep)
    return float(np.corrcoef(ours, rep)[0, 1]), float(np.mean(np.sign(ours) == np.sign(rep))), int(rep.size)


def five_vs_fine(ours, fine):
    """The largest difference (points of impact) between the five-speed runs and the fine sweep at
    the report's speeds, over the designated members."""
    worst = 0.0
    for b in BRIDGES:
        for ic in ICS:
            for s in SPEEDS:
                for ids in REPORT_MEMBERS[b].values():
                    for i in ids:
                        worst = max(worst, abs(ours[b].impact(ic, s, "member", i) - fine[b].impact(ic, s, "member", i)))
    return worst
