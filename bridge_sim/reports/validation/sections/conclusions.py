"""Section 7: the report's conclusions 1-4, checked against its tables and against ours."""
import re

import numpy as np

from ..findings import bridge_letter, ic_number
from ..fmt import f2, f4, imp_cell, speeds_text
from ..ours import kind_vals
from ..r447 import (BRIDGE_NAMES, BRIDGES, CONCLUSION1, CONCLUSION3_EXCEPTIONS, HANGERS_MEASURED, ICS, KIND_NAMES, KINDS, SEC52, SPEEDS,
                    TABLE7, TABLE_OF, rep_kind_vals, rep_main_max, rep_max)
from ..stats import argmax_speeds, envelope, monotonic_count, series_range, STEP_POINTS

DROP_WINDOW = 10      # fine-sweep speeds after a hanger's peak in which its drop is measured


def bands(ctx):
    """The report's speed range, the fine sweep's, and its step (mph)."""
    fs = ctx.fine[BRIDGES[0]].speeds
    return {"five": (min(SPEEDS), max(SPEEDS)), "fine": (min(fs), max(fs)), "step": fs[1] - fs[0], "n": len(SPEEDS)}


def _inner(ctx, fs, fy):
    lo, hi = bands(ctx)["five"]
    return [(s, y) for s, y in zip(fs, fy) if lo <= s <= hi]


def _c1_cause(ctx, b, ic, kind):
    """Why the text's speed of a maximum is not the table's: the text's other results (its range says
    the same), or a local maximum the words name (a parenthetical with a speed)."""
    if any(f["kind"] == "range" and f["cause"] == "other_results" and (f["bridge"], f["ic"], f["item"]) == (b, ic, kind)
           for f in ctx.findings):
        return "other_results"
    return "local_maxima" if re.search(r"\([^)]*mph[^)]*\)", CONCLUSION1[(b, ic)][1]) else None


def _c1_row(ctx, b, ic, kind, count):
    said = CONCLUSION1[(b, ic)][0][kind]
    renv, oenv = envelope(rep_kind_vals(b, ic, kind)), envelope(kind_vals(ctx.ours[b], b, ic, kind))
    rmax, omax = argmax_speeds(renv, SPEEDS), argmax_speeds(oenv, SPEEDS)
    fs, fy = ctx.fine_env[(b, ic, kind)]
    fmax = argmax_speeds(fy, fs)
    inner = _inner(ctx, fs, fy)
    fmax_in = argmax_speeds([y for _, y in inner], [s for s, _ in inner])
    ok = set(said) & set(rmax)
    if not ok:
        ctx.findings.append({"kind": "conclusion1", "cause": _c1_cause(ctx, b, ic, kind), "ic": ctx.ic_label[ic],
                             "bridge": BRIDGE_NAMES[b], "kind_name": KIND_NAMES[kind], "said": said,
                             "table": TABLE_OF[(b, ic)], "at": rmax, "value": max(renv),
                             "numeral": "i" * ic_number(ic), "words": CONCLUSION1[(b, ic)][1]})
    count["n"] += 1
    count["match"] += bool(set(omax) & set(rmax))
    count["report"] += rmax == [max(SPEEDS)]
    count["ours"] += omax == [max(SPEEDS)]
    count["fine"] += fmax == [max(fs)]
    return [BRIDGE_NAMES[b], KIND_NAMES[kind], speeds_text(said) + ("" if ok else " ✗"),
            f"{speeds_text(rmax)} ({f4(max(renv))})", f"{speeds_text(omax)} ({f4(np.nanmax(oenv))})",
            f"{speeds_text(fmax_in)} ({f4(max(y for _, y in inner))})", f"{speeds_text(fmax)} ({f4(np.nanmax(fy))})"]


def conclusion1(ctx):
    count = {"n": 0, "match": 0, "report": 0, "ours": 0, "fine": 0}
    blocks = []
    for ic in ICS:
        rows = [_c1_row(ctx, b, ic, kind, count) for b in BRIDGES for kind in KINDS]
        quotes = [(bridge_letter(b), BRIDGE_NAMES[b], CONCLUSION1[(b, ic)][1]) for b in BRIDGES]
        blocks.append({"ic": ctx.ic_label[ic], "numeral": "i" * ic_number(ic), "quotes": quotes, "rows": rows})
    mono = monotonic_count(ctx.fine_env)
    ctx.S["c1"] = (count["match"], count["n"])
    return {"blocks": blocks, "count": count, "mono": mono, "step_points": STEP_POINTS,
            "mostly_up_and_down": 2 * mono["mono"] < mono["n"], "mostly_other_speeds": 2 * count["match"] < count["n"],
            "top": max(SPEEDS), "fine_top": max(ctx.fine[BRIDGES[0]].speeds)}


def conclusion2(ctx):
    rows = []
    mag = {"report": 0, "ours": 0, "fine": 0, "n": 0}
    for b in BRIDGES:
        for kind in KINDS:
            r0, r1 = (rep_max(b, ic, kind) for ic in ICS)
            rm0, rm1 = (series_range(rep_kind_vals(b, ic, kind), SPEEDS)["mean"] for ic in ICS)
            o0, o1 = (np.nanmax(kind_vals(ctx.ours[b], b, ic, kind)) for ic in ICS)
            om0, om1 = (series_range(kind_vals(ctx.ours[b], b, ic, kind), SPEEDS)["mean"] for ic in ICS)
            fm0, fm1 = (np.nanmean(ctx.fine_env[(b, ic, kind)][1]) for ic in ICS)
            mag["n"] += 1
            mag["report"] += rm1 > rm0
            mag["ours"] += om1 > om0
            mag["fine"] += fm1 > fm0
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{f2(r0)} → {f2(r1)}", f"{f2(rm0)} → {f2(rm1)}",
                         f"{f2(o0)} → {f2(o1)}", f"{f2(om0)} → {f2(om1)}", f"{f2(fm0)} → {f2(fm1)}"])
    ctx.S["c2"] = mag
    return {"rows": rows, "mag": mag, "always": mag["ours"] == mag["n"] and mag["fine"] == mag["n"]}


def _where(test, lo, hi):
    if lo <= test <= hi:
        return "between"
    return "above both" if test > max(lo, hi) else "below both" if test < min(lo, hi) else "between"


def conclusion3(ctx):
    rows = []
    same = n = 0
    for b in BRIDGES:
        for kind in KINDS:
            test = TABLE7[b][kind][2]
            main = kind == "diagonal"          # the diagonals on the tension side, as §5.2 compares them
            r0, r1 = (rep_main_max(b, ic, kind) if main else rep_max(b, ic, kind) for ic in ICS)
            o0, o1 = (float(np.nanmax(kind_vals(ctx.ours[b], b, ic, kind, main_sign=main))) for ic in ICS)
            rw = _where(test, r0, r1)
            named = (b, kind) in CONCLUSION3_EXCEPTIONS
            if (rw != "between") != named:
                ctx.findings.append({"kind": "conclusion3", "cause": "tension_side", "bridge": BRIDGE_NAMES[b],
                                     "kind_name": KIND_NAMES[kind], "test": test, "where": rw, "r0": r0, "r1": r1,
                                     "named": named})
            same += rw == _where(test, o0, o1)
            n += 1
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{test:g}", f"{f2(r0)} / {f2(r1)}", rw,
                         f"{f2(o0)} / {f2(o1)}", _where(test, o0, o1)])
    ctx.S["c3"] = (same, n)
    return {"rows": rows, "hangers": hanger_drops(ctx)}


def hanger_drops(ctx):
    """Per bridge and initial condition: the report's hanger peak and what follows it, and ours in the
    fine sweep with its drop within DROP_WINDOW speeds."""
    parts = []
    ctx.S["hanger_drops"] = []
    ctx.S["hanger_window"] = DROP_WINDOW * bands(ctx)["step"]
    for b in BRIDGES:
        for ic in ICS:
            renv = envelope(rep_kind_vals(b, ic, "hanger"))
            k = int(np.nanargmax(renv))
            fs, fy = ctx.fine_env[(b, ic, "hanger")]
            fy = np.asarray(fy)
            j = int(np.nanargmax(fy))
            nxt = fy[j + 1:j + 1 + DROP_WINDOW]
            drop = (fy[j] - np.nanmin(nxt)) if nxt.size else float("nan")
            ctx.S["hanger_drops"].append(drop)
            parts.append({"bridge": BRIDGE_NAMES[b], "ic": ctx.ic_label[ic], "peak": renv[k], "at": SPEEDS[k],
                          "after": [imp_cell(v) for v in renv[k + 1:]], "ours": fy[j], "ours_at": fs[j],
                          "low": np.nanmin(nxt) if nxt.size else None, "window": nxt.size * bands(ctx)["step"],
                          "drop": drop})
    return parts


def _c4_values(ctx, b, kind):
    """The largest impact of a kind: at the five speeds, between them and over the fine sweep, each on
    the governing and on the main sign."""
    o = ctx.t7[(b, kind)]
    lo, hi = bands(ctx)["five"]
    vals = {"five": o["max"], "five_main": o["main"]}
    for key, env_key in (("fine", kind), ("fine_main", kind + "_main")):
        pts = [(s_, y) for ic in ICS for s_, y in zip(*ctx.fine_env[(b, ic, env_key)])]
        vals[key] = np.nanmax([y for _, y in pts])
        vals[key.replace("fine", "fine_in")] = np.nanmax([y for s_, y in pts if lo <= s_ <= hi])
    return vals


C4_KEYS = ("five", "five_main", "fine_in", "fine_in_main", "fine", "fine_main")


def conclusion4(ctx):
    rows = []
    c4 = {k: [] for k in C4_KEYS}
    for b in BRIDGES:
        for kind in KINDS:
            ra, rl, _ = TABLE7[b][kind]
            lim = ctx.t7[(b, kind)]["limit"]
            vals = _c4_values(ctx, b, kind)
            for key, v in vals.items():
                if v > lim:
                    c4[key].append((b, kind, v / lim * 100))
            rows.append([BRIDGE_NAMES[b], KIND_NAMES[kind], f"{ra / rl * 100:.0f} %"]
                        + [f"{vals[k] / lim * 100:.0f} %" for k in C4_KEYS])
    ctx.S["c4"] = c4
    named = {k: [{"bridge": BRIDGE_NAMES[b], "kind": KIND_NAMES[kd], "share": p} for b, kd, p in v] for k, v in c4.items()}
    shares = [{"bridge": BRIDGE_NAMES[b], "ours": ctx.S["tension_share_ours"][b], "report": ctx.S["tension_share"][b],
               "said": SEC52[b]["model_of_limit"]} for b in BRIDGES]
    return {"rows": rows, "c4": named, "shares": shares}


def data(ctx):
    return {"bands": bands(ctx), "c1": conclusion1(ctx), "c2": conclusion2(ctx), "c3": conclusion3(ctx),
            "c4": conclusion4(ctx), "hanger_test": HANGERS_MEASURED}
