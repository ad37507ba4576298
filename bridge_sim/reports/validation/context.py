"""What the sections of the document share: our results indexed like the report's tables, the
findings about the report, the summary figures (S) and Table 7 of ours (t7)."""
from pathlib import Path

from . import paths, text
from .ours import Ours, kind_vals, node_vals
from .r447 import BRIDGES, ICS, KINDS, NODE_GROUPS, REPORT_MEMBERS, SPEEDS
from .runs import PERTURBATIONS, SCENARIOS, VARIANTS, r447_ic
from .stats import envelope, first_max

RUN_NAMES = list(VARIANTS) + list(PERTURBATIONS) + ["before", "roll_reversed", "geometry_variant", "couplers",
                                                    "couplers_at_once", "couplers_soft"]
IC_KEYS = ("bounce", "pitch", "roll")


def ic_values(ic):
    """An initial condition's values as its scenario writes them: 'bounce 0.5 in + roll 0.04 rad'."""
    return " + ".join(f"{k} {ic[k]}" for k in IC_KEYS if k in ic)


def ic_label(ic):
    """The label of an initial condition (a mapping as a scenario writes it), with its sense."""
    return str(text.macro("labels", "ic_label")(ic_values(ic), ic.get("convention", "bridge_sim")))


def primary_ic_labels():
    """{ic: label} of the primary scenarios' initial conditions (the same in every one of them)."""
    out = {}
    for b in BRIDGES:
        for name in SCENARIOS[b]:
            labels = {ic: ic_label(r447_ic(name, ic)) for ic in ICS}
            if out and labels != out:
                raise SystemExit(f"{name}: initial conditions {labels} differ from the other scenarios' {out}")
            out = labels
    return out


class Ctx:
    def __init__(self, runs, run_paths, load, load_train, img_dir, rel_img, out_root):
        """load, load_train: the entry point's loaders of scenario and train files (bridge_sim.config)."""
        self.runs, self.paths, self.load, self.load_train = runs, run_paths, load, load_train
        self.out_root, self.img_dir, self.rel_img = Path(out_root), Path(img_dir), Path(rel_img)
        self.scen_path = {n: paths.scenario(n) for b in BRIDGES for n in SCENARIOS[b]}
        scen = {n: load(p) for n, p in self.scen_path.items()}
        self.ours = {b: Ours(b, runs[SCENARIOS[b][0]], scen[SCENARIOS[b][0]]) for b in BRIDGES}
        self.fine = {b: Ours(b, runs[SCENARIOS[b][1]], scen[SCENARIOS[b][1]]) for b in BRIDGES}
        self.var = {(b, v): Ours(b, runs[f"{b}_{v}"], load(run_paths[f"{b}_{v}"])) for b in BRIDGES for v in RUN_NAMES}
        self.ic_label = primary_ic_labels()
        self.findings = []            # errors and inconsistencies found in the report, computed below
        self.copied = []              # §5.1.1 lines that repeat another kind's range (sections.ranges)
        self.S = {}
        self.diffs_all = {}
        for b in BRIDGES:
            o = self.ours[b]
            mism = [(k, i, o.kind_of(i)) for k, ids in REPORT_MEMBERS[b].items() for i in ids if o.kind_of(i) != k]
            if mism:
                raise SystemExit(f"{b}: designated member kinds differ from the report's: {mism}")
        self.t7 = table7_ours(self.ours)
        self.fine_env = fine_envelopes(self.fine)


def _best_cell(o, b, kind):
    """(impact, member, mph, ic, reversal) of the largest governing impact of a kind at the five
    speeds; ties go to the first ic, speed and member (the lower id)."""
    cells = [(o.cell(ic, s, "member", i), i, s, ic) for ic in ICS for s in SPEEDS for i in REPORT_MEMBERS[b][kind]]
    c, i, s, ic = first_max(cells, key=lambda x: x[0]["impact"])
    return c["impact"], i, s, ic, c["sign"] * (1 if c["primary"] > 0 else -1) < 0


def table7_ours(ours):
    """Table 7 of ours: per (bridge, kind) the largest impact (governing sign) with where it is, the
    largest on the main sign and the AREA limit."""
    t7 = {}
    for b in BRIDGES:
        for kind in KINDS:
            best = _best_cell(ours[b], b, kind)
            main = max(ours[b].main_sign_impact(ic, s, i) for ic in ICS for s in SPEEDS for i in REPORT_MEMBERS[b][kind])
            t7[(b, kind)] = {"max": best[0], "member": best[1], "speed": best[2], "ic": best[3], "reversal": best[4],
                             "main": main, "limit": ours[b].limit(REPORT_MEMBERS[b][kind][0])}
    return t7


def table7_items(t7):
    """(bridge, kind, R-447's Table 7 row (max %, AREA %, test %), ours) in the table's order."""
    from .r447 import TABLE7
    return [(b, kind, TABLE7[b][kind], t7[(b, kind)]) for b in BRIDGES for kind in KINDS]


def fine_envelopes(fine):
    """{(bridge, ic, kind | kind_main | node<g>): (speeds, envelope)} of the fine sweeps."""
    fine_env = {}
    for b in BRIDGES:
        fs = fine[b].speeds
        for ic in ICS:
            for kind in KINDS:
                fine_env[(b, ic, kind)] = (fs, envelope(kind_vals(fine[b], b, ic, kind, fs)))
                fine_env[(b, ic, kind + "_main")] = (fs, envelope(kind_vals(fine[b], b, ic, kind, fs, main_sign=True)))
            for g in NODE_GROUPS[b]:
                fine_env[(b, ic, "node" + g)] = (fs, envelope(node_vals(fine[b], b, ic, g, fs)))
    return fine_env
