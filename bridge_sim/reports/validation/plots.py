"""The fine-sweep plots of the document (bridge_sim every 1 mph beside R-447's five points)."""
import numpy as np

from .r447 import BRIDGE_NAMES, ICS, KIND_NAMES, NODE_GROUPS, SPEEDS, TABLE_OF

IC_COLOR = {"none": "tab:blue", "bounce_roll": "tab:orange"}


def _fig(w=7.6, h=4.3):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=90)
    FigureCanvasAgg(fig)
    return fig


def _frame(ax, xs):
    """The report's speed band shaded, the zero line, the speed axis over the sweep's range."""
    ax.axvspan(min(SPEEDS), max(SPEEDS), color="0.93", zorder=0)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlim(min(xs) - 1, max(xs) + 1)
    ax.grid(True, alpha=0.3)


def plot_fine_kind(path, bridge, kind, fine, rep_env, lines, ic_label, governing=None):
    """fine: {ic: (speeds, impacts)}; governing: the same with the reversal side (diagonals), dotted;
    lines: (AREA limit %, field-test maximum %); ic_label: {ic: its label, with its sense}."""
    limit, test = lines
    fig = _fig(7.6, 6.0 if governing else 5.4)
    ax = fig.add_subplot(1, 1, 1)
    main = " (main sign)" if governing else ""
    for ic in ICS:
        x, y = fine[ic]
        ax.plot(x, y, color=IC_COLOR[ic], lw=1.3, label=f"bridge_sim, {ic_label[ic]}{main}")
        if governing:
            gx, gy = governing[ic]
            ax.plot(gx, gy, color=IC_COLOR[ic], lw=0.8, ls=":", label=f"bridge_sim, {ic_label[ic]} (governing sign)")
        ax.plot(SPEEDS, rep_env[ic], color=IC_COLOR[ic], ls="none", marker="s", ms=7, mfc="none", mew=1.6,
                label=f"R-447 Table {TABLE_OF[(bridge, ic)]}, {ic_label[ic]}")
    ax.axhline(limit, color="tab:red", lw=1.2, label=f"AREA limit {limit:.1f} % (ours)")
    ax.axhline(test, color="tab:green", lw=1.2, ls="--", label=f"field-test maximum {test:g} %")
    _frame(ax, fine[ICS[0]][0])
    if governing:
        top = max([limit, test] + [np.nanmax(fine[ic][1]) for ic in ICS]
                  + [np.nanmax(np.asarray(rep_env[ic], float)) for ic in ICS])
        lo = min(0.0, min(np.nanmin(fine[ic][1]) for ic in ICS))
        ax.set_ylim(lo - 1, 1.6 * top)
    ax.set_xlabel("speed [mph]")
    ax.set_ylabel("impact [%]")
    ax.set_title(f"{BRIDGE_NAMES[bridge]}: impact in the {KIND_NAMES[kind]} (max of the designated members of both "
                 f"trusses)", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=1, frameon=False)
    fig.tight_layout()
    fig.savefig(path)


def plot_fine_nodes(path, bridge, fine, rep_env, ic_label):
    """fine, rep_env: {node group: {ic: (speeds, impacts)}} and {node group: {ic: [impact per speed]}}."""
    groups = list(fine)
    fig = _fig(7.6, 2.4 * len(groups) + 1.2)
    for k, g in enumerate(groups):
        ax = fig.add_subplot(len(groups), 1, k + 1)
        for ic in ICS:
            x, y = fine[g][ic]
            ax.plot(x, y, color=IC_COLOR[ic], lw=1.2, label=f"bridge_sim, {ic_label[ic]}")
            ax.plot(SPEEDS, rep_env[g][ic], color=IC_COLOR[ic], ls="none", marker="s", ms=6, mfc="none", mew=1.5,
                    label=f"R-447, {ic_label[ic]}")
        _frame(ax, fine[g][ICS[0]][0])
        ax.set_ylabel("impact [%]")
        ax.set_title(f"{BRIDGE_NAMES[bridge]}: deflection impact, node {g} group "
                     f"(nodes {', '.join(map(str, NODE_GROUPS[bridge][g]))})", fontsize=9)
        if k == len(groups) - 1:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=1, frameon=False)
    ax.set_xlabel("speed [mph]")
    fig.tight_layout()
    fig.savefig(path)
