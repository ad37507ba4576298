"""Section 11: where the reproduction differs from R-447, and why; what looked like errors in R-447,
by root cause."""
import numpy as np

from ....vehicles import G_ACC
from .. import findings as F
from .. import paths, text
from ..r447 import (BRIDGE_NAMES, BRIDGES, FAR_JOINT_OFFSET, FAR_MEMBER_OFFSET, ICS, REPORT_MEMBERS, TABLE_OF, raw,
                    report_rows, reversal_cells)
from ..runs import PERTURBATIONS, VARIANTS
from .changes import near_count

SP_TRAIN = paths.CONFIG / "trains" / "sp_test_train_300ft_runs53_86.yaml"    # Table 2's first consist, as read
KIP, FT, IN = 4448.2216152605, 0.3048, 0.0254


def _train_totals(train):
    """(weight, kip; length, (ft, in)) of a train."""
    weight = sum(sum(v.axle_loads) for v in train.vehicles) / KIP
    inches = round(train.length / IN)
    return weight, divmod(inches, 12)


def bullets(ctx):
    S = ctx.S
    p = BRIDGES[0]
    st = {ic: S[("stage", p, ic)] + S[("stage", BRIDGES[1], ic)] for ic in ICS}
    t2 = raw()["table_2"]
    sp = ctx.load_train(SP_TRAIN)
    dt_variant = next(v["dt"] for v in VARIANTS.values() if "dt" in v)
    return {"static_defl": max(S[("static", b)] for b in BRIDGES), "static_stress": max(S[("static_m", b)] for b in BRIDGES),
            "mean": {ic: np.mean([abs(x) for b in BRIDGES for x in ctx.diffs_all[(b, ic)]]) for ic in ICS},
            "far": (FAR_JOINT_OFFSET[p], FAR_MEMBER_OFFSET[p]), "name": BRIDGE_NAMES[p],
            "ours": (near_count(ctx.ours[p].model, "joint"), near_count(ctx.ours[p].model, "member")),
            "inputs": max(S["sens"][n] for n in PERTURBATIONS), "spread": S["spread"],
            "before": [x[4] for x in st["bounce_roll"] if x[0] == "before"],
            "after": [x[4] for x in st["bounce_roll"] if x[0] == "final"],
            "tables": [TABLE_OF[(b, "bounce_roll")] for b in BRIDGES], "dt": dt_variant * 1e3,
            "sens_dt": S["sens"][next(n for n, v in VARIANTS.items() if "dt" in v)], "cd": S["sens"]["cd_condensed"],
            "reversal_statics": [report_rows(b, "none", "members")[str(REPORT_MEMBERS[b]["diagonal"][0])][1] for b in BRIDGES],
            "rep_rev": [c[-1] for c in reversal_cells()], "rev5": S["rev5"], "rev_max": S["rev_max"],
            "table2": (t2["total_weight_kip"], t2["total_length"]["ft"], t2["total_length"]["in"]),
            "sp_file": str(paths.rel(SP_TRAIN)), "sp": _train_totals(sp), "g": G_ACC}


def all_findings(ctx):
    """Every finding, worded (duplicates dropped), grouped by root cause: [(heading, cause, [text])]."""
    word = text.macro("findings", "finding")
    found = F.internal_consistency_findings() + ctx.findings + F.extra_findings(ctx.copied)
    worded = {}
    for f in found:
        worded.setdefault(str(word(f)).strip(), f)
    groups = F.group(list(worded.values()))
    texts = {id(f): t for t, f in worded.items()}
    ctx.S["n_findings"] = len(worded)
    heads = [h for h, c, _ in groups if c is not None]
    ctx.S["root_causes"] = {h: heads.count(h) for h in ("OCR misreading", "error in the report", "not an error")}
    ctx.S["unclassified"] = sum(len(fs) for _, c, fs in groups if c is None)
    return [(h, c, fs, [texts[id(f)] for f in fs]) for h, c, fs in groups]


def data(ctx):
    return {"b": bullets(ctx), "groups": all_findings(ctx), "script": "scripts/validation_report.py"}
