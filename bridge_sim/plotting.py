"""Plots for the sweep report (PNG, Agg canvas; pyplot and the global backend are left alone).

Small functions over plain arrays: the report module picks the data, these only draw it.
"""
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

SIZE = (8.0, 5.0)       # inches
DPI = 100               # -> 800 x 500 px
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
STYLES = ("-", "--", "-.", ":")


def _figure():
    fig = Figure(figsize=SIZE, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def _save(fig, path):
    from .results import atomic                 # the file appears whole under its name, or not at all
    fig.tight_layout()
    with atomic(path, "wb") as f:
        fig.savefig(f, dpi=DPI, format=str(path).rsplit(".", 1)[-1])
    return path


def impact_vs_speed(path, speeds, series, title, speed_unit, limits=(), tests=()):
    """Impact (%) against speed, one line per series, as R-447 Figures 6-17.

    series: [(label, impacts)] with impacts aligned to speeds (NaN: no value, a gap in the line);
    limits: [(label, percent)] drawn as horizontal lines (AREMA); tests: [(label, percent)] dashed
    horizontal lines (field-test maxima).
    """
    fig, ax = _figure()
    x = np.asarray(speeds, float)
    for k, (label, y) in enumerate(series):
        ax.plot(x, np.asarray(y, float), marker=MARKERS[k % len(MARKERS)], linestyle=STYLES[(k // len(MARKERS)) % len(STYLES)],
                label=label)
    for label, v in limits:
        ax.axhline(v, color="tab:red", linewidth=1.5, label=label)
    for label, v in tests:
        ax.axhline(v, color="tab:green", linewidth=1.5, linestyle="--", label=label)
    ax.set_xlabel(f"speed [{speed_unit}]")
    ax.set_ylabel("impact [%]")
    ax.set_title(title, fontsize=10)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.grid(True, alpha=0.3)
    if x.size:
        pad = max(1e-9, 0.05 * (x.max() - x.min()) or 0.05 * abs(x.max()))
        ax.set_xlim(x.min() - pad, x.max() + pad)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path)


def history_vs_static(path, t, dynamic, t_static, static, title, ylabel):
    """A response history against the static influence line of the same train, mapped to time t = s/v."""
    fig, ax = _figure()
    ax.plot(t_static, static, color="0.35", linewidth=1.2, linestyle="--", label="static (t = s / v)")
    ax.plot(t, dynamic, color="tab:blue", linewidth=0.9, label="dynamic")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path)


def impact_band(path, speeds, band, lines, title, speed_unit, limits=(), tests=(), deterministic=None, tensile=()):
    """Impact (%) against speed of a probabilistic sweep: `band` (label, lower, upper) shaded,
    `lines` [(label, values)] drawn over it, `limits` [(label, percent)] as horizontal lines (AREMA),
    `tests` [(label, percent)] dashed horizontal lines (field-test maxima), `deterministic` (label,
    values) the level-track result, `tensile` [(speed, impact, share)] marked where a contact force
    went below zero in that share of the cases."""
    fig, ax = _figure()
    x = np.asarray(speeds, float)
    label, lo, hi = band
    ax.fill_between(x, np.asarray(lo, float), np.asarray(hi, float), color="tab:blue", alpha=0.25, linewidth=0, label=label)
    for k, (name, y) in enumerate(lines):
        ax.plot(x, np.asarray(y, float), linestyle=STYLES[k % len(STYLES)], color=("tab:blue", "0.2", "tab:purple")[k % 3],
                linewidth=1.4, label=name)
    if deterministic is not None:
        name, y = deterministic
        ax.plot(x, np.asarray(y, float), color="black", marker="o", markersize=4, linewidth=1.2, label=name)
    for name, v in limits:
        ax.axhline(v, color="tab:red", linewidth=1.5, label=name)
    for name, v in tests:
        ax.axhline(v, color="tab:green", linewidth=1.5, linestyle="--", label=name)
    if tensile:
        tx, ty, share = (np.array(c, float) for c in zip(*tensile))
        ax.plot(tx, ty, linestyle="none", marker="X", markersize=8, color="tab:orange",
                label="contact went tensile (share of cases)")
        for a, b, f in zip(tx, ty, share):
            ax.annotate(f"{100 * f:.3g} %", (a, b), textcoords="offset points", xytext=(0, 7), ha="center", fontsize=7,
                        color="tab:orange")
    ax.set_xlabel(f"speed [{speed_unit}]")
    ax.set_ylabel("impact [%]")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if x.size > 1:
        pad = 0.03 * (x.max() - x.min())                # room for the markers at the ends
        ax.set_xlim(x.min() - pad, x.max() + pad)
    ax.margins(y=0.08)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path)


def histogram(path, values, title, xlabel, lines=()):
    """A histogram of `values` with vertical `lines` [(label, x, colour)] (percentile, limit)."""
    fig, ax = _figure()
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    ax.hist(v, bins=max(5, min(40, int(np.sqrt(v.size)) * 2)), color="tab:blue", alpha=0.7, edgecolor="white")
    for k, (name, x, colour) in enumerate(lines):
        if np.isfinite(x):
            ax.axvline(x, color=colour, linewidth=1.5, linestyle=STYLES[k % len(STYLES)], label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("realisations")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if lines:
        ax.legend(fontsize=8, loc="best")
    return _save(fig, path)


def percentile_convergence(path, series, title, tolerance=None):
    """A percentile's estimate against the number of realisations, one panel (own scale) per series
    [(label, counts, estimate, lower, upper)]: its confidence interval shaded where both bounds are
    reached, the lower bound dashed where the upper one is not reached yet; on the right-hand axis
    (log scale) the interval's width against `tolerance` (a horizontal line), the width the
    stopping rule asks for."""
    cols = 1 if len(series) == 1 else 2
    rows = -(-len(series) // cols)
    fig = Figure(figsize=(SIZE[0], max(SIZE[1], 2.6 * rows)), dpi=DPI)
    FigureCanvasAgg(fig)
    for k, (name, counts, est, lo, hi) in enumerate(series):
        ax = fig.add_subplot(rows, cols, k + 1)
        n = np.asarray(counts, float)
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        line, = ax.plot(n, np.asarray(est, float), marker=MARKERS[k % len(MARKERS)], markersize=3, label="95th percentile")
        both = np.isfinite(lo) & np.isfinite(hi)
        if both.any():
            ax.fill_between(n, lo, hi, where=both, color=line.get_color(), alpha=0.2, linewidth=0, label="interval")
        only_lo = np.isfinite(lo) & ~np.isfinite(hi)
        if only_lo.any():
            ax.plot(n[only_lo], lo[only_lo], color=line.get_color(), linestyle="--", linewidth=1.0,
                    label="lower bound (no upper bound yet)")
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("realisations", fontsize=8)
        ax.set_ylabel("95th percentile [%]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
        width = hi - lo
        tw = ax.twinx()
        tw.plot(n, width, color="0.45", linewidth=1.0, linestyle=":", label="interval width")
        if tolerance is not None:
            tw.axhline(tolerance, color="tab:red", linewidth=1.2, linestyle="--", label=f"tolerance {tolerance:g} points")
        if np.any(np.isfinite(width) & (width > 0)) or tolerance is not None:
            tw.set_yscale("log")
        tw.set_ylabel("interval width [points]", fontsize=7)
        tw.tick_params(labelsize=7)
        handles = ax.get_legend_handles_labels()
        more = tw.get_legend_handles_labels()
        ax.legend(handles[0] + more[0], handles[1] + more[1], fontsize=6, loc="best")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)
