"""The report of a probabilistic sweep (scenario `realisations:`): impact statistics over the
track-irregularity realisations, per model (e.g. FRA class), initial condition, speed and item.

* probabilistic_impact.csv / .md: per member and joint of the outputs selection, per speed: the
  number of realisations, how many of them left the impact undefined, mean, standard deviation,
  50th/95th/99th percentiles each with its confidence interval (order statistics, `probabilistic`),
  the AREMA limit and the probability of exceeding it with its interval, the 95th percentile of the
  main side (the stopping rule's) and of the reversal side, the level-track impact and the share of
  realisations whose contact went tensile; the Markdown leads with the convergence status, the
  tensile shares and the speed of the largest 95th percentile of each kind of member.
* table7_probabilistic.md / .csv: Table 7's layout (report.write_table7) per model: for each kind,
  the designated member and speed with the largest 95th percentile, its mean, the 95th percentile
  and its interval beside the AREMA limit, the probability of exceeding the limit, the field test.
* realisations.csv (every case: model, realisation, seed, status, contact in tension) and
  samples.npz (every realisation's impacts of every member and joint, %: governing, main side,
  reversal side; the tensile flags).
* plots/: per kind, impact against speed with the 5-95 % band shaded, the level-track result, the
  AREMA limit, the field-test maximum and the speeds where contact went tensile; the histogram at
  the worst speed; the convergence of the main-side 95th percentile, with its interval's width
  against the tolerance.

Statistics are over each item's defined impacts (probabilistic.summarise_defined): a realisation
whose impact is undefined (impact.py: static below the floor, or zero) is counted apart and enters
no percentile. The convergence rule (montecarlo.converged) checks the main side of the designated
items; the reversal side is reported beside it, never part of it.

Speeds are in the scenario's `outputs.units` (rounded to 9 significant figures; `speed_si [m/s]`
keeps the full value); impacts in % (the larger of the two signs', §5, unless a column says main or
reversal side). An interval bound that n realisations cannot give is left empty (CSV) or "—" (Markdown).
"""
import csv
import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import analysis, arema, montecarlo, plotting, probabilistic, results
from .bridge import BridgeModel
from .impact import undefined_reasons
from .report import DASH, KIND_NAMES, designated, field_test_values, fmt, full, kinds_of, num
from .results import case_name, report_speed
from .units import to_unit

STATS = ("mean", "std", "p50", "p50_lo", "p50_hi", "p95", "p95_lo", "p95_hi", "p99", "p99_lo", "p99_hi")
P95 = ("p95", "p95_lo", "p95_hi")


class Stats:
    """Statistics of one model. by_case[(ic, k)]: None where no realisation ran, else a namespace:
    member, joint: summaries of the governing impact (probabilistic.summarise_defined; member's
    with the AREMA exceedance); member_p5, joint_p5: 5th percentiles; n, failed: realisations that
    ran or failed there; main, main_joint: summaries of the main side (the stopping rule's);
    reversal: of the members' reversal side; tensile, known: realisations in which a contact force
    went below zero, and whose contact forces are known (None without tensile samples)."""

    def __init__(self, samples, m, limits_pct, confidence):
        self.n_real = samples.ok[m].shape[0]
        self.by_case = {}
        ok = samples.ok[m]
        main_joint = samples.main_joint.get(m, samples.joint[m])      # hand-made Samples: the governing impact
        reversal, tensile = samples.reversal.get(m), samples.tensile.get(m)

        def summary(x, limit=None, q=probabilistic.PERCENTILES):
            return probabilistic.summarise_defined(x, limit, confidence, q)

        for ic in range(ok.shape[1]):
            for k in range(ok.shape[2]):
                rows = ok[:, ic, k]
                if not rows.any():
                    self.by_case[(ic, k)] = None
                    continue
                xm, xj = samples.member[m][rows, ic, k], samples.joint[m][rows, ic, k]
                t = None if tensile is None else tensile[rows, ic, k]
                self.by_case[(ic, k)] = SimpleNamespace(
                    member=summary(xm, limits_pct), joint=summary(xj),
                    member_p5=summary(xm, q=(5.0,))["p5"], joint_p5=summary(xj, q=(5.0,))["p5"],
                    n=int(rows.sum()), failed=int((~rows).sum()),
                    main=summary(samples.main[m][rows, ic, k], q=(95.0,)), main_joint=summary(main_joint[rows, ic, k], q=(95.0,)),
                    reversal=None if reversal is None else summary(reversal[rows, ic, k], q=(95.0,)),
                    tensile=None if t is None else int(np.sum(t == 1)), known=None if t is None else int(np.sum(t >= 0)))

    def series(self, ic, n_speeds, what, i, key):
        """One statistic of item i across the speeds (NaN where no realisation ran)."""
        out = np.full(n_speeds, np.nan)
        for k in range(n_speeds):
            c = self.by_case.get((ic, k))
            if c is not None:
                out[k] = getattr(c, f"{what}_p5")[i] if key == "p5" else getattr(c, what)[key][i]
        return out

    def tensile_shares(self, speeds):
        """results.tensile_shares rows (speed, cases, tensile, not known) per speed, over every initial
        condition and realisation of this model; [] without tensile samples."""
        out = []
        for k, v in enumerate(speeds):
            cs = [c for (_, kk), c in self.by_case.items() if kk == k and c is not None and c.tensile is not None]
            if cs:
                n = sum(c.n for c in cs)
                out.append((float(v), n, sum(c.tensile for c in cs), n - sum(c.known for c in cs)))
        return out

    def tensile_share(self, speeds, k):
        """The share of this model's realisations at speed index k whose contact went tensile (NaN: unknown)."""
        rows = [r for r in self.tensile_shares(speeds) if r[0] == float(speeds[k])]
        return results.share_of(rows[0]) if rows else float("nan")


def _ci(est, lo, hi):
    if not np.isfinite(est):
        return DASH
    return f"{fmt(est)} [{fmt(lo) or DASH}, {fmt(hi) or DASH}]"


def _prob(p, lo, hi):
    if not np.isfinite(p):
        return DASH
    return f"{p:.3f} [{lo:.3f}, {hi:.3f}]"


def worst(stats, members, ic=None):
    """(p95, member index, ic, speed index) of the largest finite 95th percentile among `members`
    (at initial condition `ic`, or any); (-inf, None, None, None) if there is none."""
    best = (-np.inf, None, None, None)
    for (c_ic, k), c in stats.by_case.items():
        if c is None or (ic is not None and c_ic != ic):
            continue
        for i in members:
            v = c.member["p95"][i]
            if np.isfinite(v) and v > best[0]:
                best = (float(v), i, c_ic, k)
    return best


def _speed_cells(v, su):
    """The speed columns of a CSV: in the report's unit (rounded) and in m/s (full precision)."""
    return [report_speed(v, su), repr(float(v))]


# ---------------------------------------------------------------- tables
def _impact_csv(path, scenario, samples, stats, model, items, limits_pct, units, confidence, deterministic=None):
    su = units["speed"]
    deterministic = deterministic or {}
    with results.atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "initial_condition", f"speed [{su}]", "speed_si [m/s]", "item", "id", "kind", "plane",
                    "realisations [-]", "failed [-]", "undefined [-]"] + [f"{s} [%]" for s in STATS]
                   + ["arema_limit [%]", "p_exceed_arema [-]", "p_exceed_arema_lo [-]", "p_exceed_arema_hi [-]",
                      "confidence [-]", "p95_main_side [%]", "p95_main_side_lo [%]", "p95_main_side_hi [%]",
                      "p95_reversal_side [%]", "p95_reversal_side_lo [%]", "p95_reversal_side_hi [%]",
                      "level_track_impact [%]", "tensile_contact_share [-]"])
        for m, name in zip(sorted(stats), samples.models):
            st = stats[m]
            for ic, icn in enumerate(samples.ics):
                for k, v in enumerate(samples.speeds):
                    c = st.by_case[(ic, k)]
                    if c is None:
                        continue
                    det = deterministic.get((ic, k))
                    share = "" if c.tensile is None or not c.known else full(c.tensile / c.known)
                    for what, i, iid, kind, plane in items:
                        s = c.member if what == "member" else c.joint
                        row = [name, icn, *_speed_cells(v, su), what, iid, kind, plane, c.n, c.failed, int(s["undefined"][i])]
                        row += [full(s[key][i]) for key in STATS]
                        if what == "member":
                            row += [full(limits_pct[i]), full(s["exceed"][i]), full(s["exceed_lo"][i]), full(s["exceed_hi"][i])]
                        else:
                            row += ["", "", "", ""]
                        row.append(full(confidence))
                        row += [full(x) for x in _p95(c.main if what == "member" else c.main_joint, i)]
                        row += [full(x) for x in _p95(c.reversal if what == "member" else None, i)]
                        row += [full(det.impact[f"{what}_gov"][i] * 100.0) if det is not None else "", share]
                        w.writerow(row)
    return path


def _p95(summary, i):
    """(p95, lo, hi) of item i of a summary (NaN without one)."""
    return (np.nan,) * 3 if summary is None else tuple(summary[key][i] for key in P95)


def _widest(stats, groups):
    """(width, what, item index, ic, speed index) of the widest 95th-percentile interval over
    `groups` [(attribute of a case's stats, indices, what)]; an item with no defined impact (every
    realisation undefined) is skipped, a bound not reached yet is an infinite width; None if
    nothing ran."""
    best = None
    for (ic, k), c in sorted(stats.by_case.items(), key=lambda kv: kv[0]):
        if c is None:
            continue
        for attr, sel, what in groups:
            summary = getattr(c, attr)
            if summary is None:
                continue
            for i in sel:
                if summary["n"][i] == 0:
                    continue
                w = summary["p95_hi"][i] - summary["p95_lo"][i]
                w = np.inf if np.isnan(w) else float(w)
                if best is None or w > best[0]:
                    best = (w, what, i, ic, k)
    return best


def widest_interval(stats, model, selected, side="main"):
    """(width, 'member 15' | 'node 7', speed index) of the widest 95th-percentile interval among the
    designated members and joints at any speed and initial condition: on the main side (those the
    convergence rule checks, montecarlo.converged), or side="reversal": the members' reversal side
    (reported, not in the rule). Width inf where a bound is still out of reach (too few
    realisations), None if nothing ran or nothing is defined."""
    msel, jsel = selected
    groups = ([("main", msel, "member"), ("main_joint", jsel, "node")] if side == "main" else
              [("reversal", msel, "member")])
    best = _widest(stats, groups)
    if best is None:
        return None
    w, what, i, _, k = best
    ids = model.member_ids if what == "member" else model.joint_ids
    return w, f"{what} {ids[i]}", k


def undefined_items(stats, model, selected, template):
    """Lines naming the designated items whose impact was undefined in some realisation: how many
    of the cases, and why (impact.undefined_reasons); [] if none."""
    msel, jsel = selected
    cases = [c for c in stats.by_case.values() if c is not None]
    total = sum(c.n for c in cases)
    out = []
    for attr, sel, ids, what in (("main", msel, model.member_ids, "member"), ("main_joint", jsel, model.joint_ids, "node")):
        if template is None:
            why = [""] * len(ids)
        elif what == "member":
            why = undefined_reasons(template.static["member_max"], template.static["member_min"], template.member_kinds)
        else:
            why = undefined_reasons(template.static["joint_max"], template.static["joint_min"])
        for i in sel:
            n = sum(int(getattr(c, attr)["undefined"][i]) for c in cases)
            if n:
                out.append(f"{what} {ids[i]} in {n} of {total} cases" + (f" ({why[i]})" if why[i] else ""))
    return out


def _status(spec, used, m, widest=None, speed_text=str, reversal=None, undefined=()):
    """The count of realisations used and, with a tolerance, whether the 95th percentile converged
    on the main side and how wide its widest interval still is (`widest`: widest_interval); the
    widest interval of the reversal side (`reversal`), not in the rule; the items whose impact was
    undefined (`undefined`: undefined_items), counted apart."""
    n, conv = used.get(m, (0, False))
    if spec.tolerance is None:
        text = f"{n} realisations (no convergence tolerance asked)"
    else:
        text = (f"{n} of at most {spec.count} realisations: the 95th percentile's {spec.confidence:.0%} interval on the "
                "main side (each designated member's and joint's impact against its larger static extreme) is "
                + (f"narrower than {spec.tolerance:g} points for every designated member and joint at every speed "
                   "(converged)" if conv else f"still {spec.tolerance:g} points wide or wider somewhere (not converged)"))

    def widest_text(wide):
        w, what, k = wide
        reach = ("has no upper bound yet (too few realisations for it)" if not np.isfinite(w) else
                 f"is {fmt(w)} points wide")
        return f"the widest, {what} at {speed_text(k)}, {reach}"

    if widest is not None:
        text += "; " + widest_text(widest)
    if reversal is not None:
        text += "; on the reversal side (a member's impact against its smaller static extreme of the other sign; " \
                "reported, not in the rule) " + widest_text(reversal)
    if undefined:
        text += "; undefined impacts (counted apart, in no percentile): " + ", ".join(undefined)
    return text


def _speed_texts(samples, su):
    """Each sample speed as the report writes it ('40 mph'), by speed index."""
    return [f"{num(to_unit(v, 'speed', su))} {su}" for v in samples.speeds]


def _speed_text(su):
    return lambda v: f"{num(to_unit(v, 'speed', su))} {su}"


def _model_status(spec, used, m, st, model, selected, samples, heads, su):
    """The status and contact-in-tension paragraphs of model m (Markdown lines)."""
    status = _status(spec, used, m, widest_interval(st, model, selected), heads.__getitem__,
                     widest_interval(st, model, selected, "reversal"),
                     undefined_items(st, model, selected, samples.template))
    shares = st.tensile_shares(samples.speeds)
    return [status + ".", ""] + ([results.tensile_markdown(shares, _speed_text(su))] if shares else [])


def _impact_md(scenario, samples, stats, used, model, items, selected, limits_pct, units):
    su = units["speed"]
    msel = selected[0]
    spec = scenario.realisations
    heads = _speed_texts(samples, su)
    md = [f"# {scenario.name}", "", "Impact statistics over realisations of the track irregularity.", "",
          f"Bridge: {scenario.bridge.name}. Impact in % (the larger of the two signs', §5) over track-irregularity "
          f"realisations (base seed {spec.seed}); percentiles with their {spec.confidence:.0%} distribution-free "
          f"intervals from order statistics [lower, upper] ({DASH}: more realisations needed for that bound), over the "
          f"realisations in which the impact is defined (those where it is not are counted apart); "
          f"P(> AREMA): fraction of realisations above the member's AREMA limit, Clopper–Pearson interval; "
          f"main side: the impact against the item's larger static extreme (the convergence rule's); reversal side: "
          f"against a member's static extreme of the other sign.", ""]
    for m, name in zip(sorted(stats), samples.models):
        st = stats[m]
        md += [f"## {name}", ""] + _model_status(spec, used, m, st, model, selected, samples, heads, su)
        for ic, icn in enumerate(samples.ics):
            md += [f"### initial condition: {icn}", "", "Speed of the largest 95th percentile per kind of member:", ""]
            for kind in kinds_of(model, msel):
                p, i, _, k = worst(st, [j for j in msel if model.member_kinds[j] == kind], ic)
                md.append(f"- {KIND_NAMES.get(kind, kind)}: {heads[k]} (member {model.member_ids[i]}, 95th percentile "
                          f"{fmt(p)} %)" if i is not None else f"- {KIND_NAMES.get(kind, kind)}: {DASH}")
            md.append("")
            for what, i, iid, kind, plane in items:
                member = what == "member"
                lim = f", AREMA limit {fmt(limits_pct[i])} %" if member else ""
                md += [f"#### {what if member else 'node'} {iid} ({kind.replace('_', ' ')}, {plane} plane{lim})", "",
                       "| speed | n | mean | std | 50th | 95th | 99th |" + (" P(> AREMA) |" if member else "")
                       + " 95th, main side |" + (" 95th, reversal side |" if member else ""),
                       "|---|---|---|---|---|---|---|" + ("---|" if member else "") + "---|" + ("---|" if member else "")]
                for k in range(len(samples.speeds)):
                    c = st.by_case[(ic, k)]
                    if c is None:
                        md.append(f"| {heads[k]} | 0 |" + f" {DASH} |" * (8 if member else 6))
                        continue
                    s = c.member if member else c.joint
                    und = int(s["undefined"][i])
                    cells = [heads[k], str(c.n) + (f" ({c.failed} failed)" if c.failed else "")
                             + (f" ({und} undefined)" if und else ""), fmt(s["mean"][i]) or DASH,
                             fmt(s["std"][i]) or DASH] + [_ci(s[f"p{q}"][i], s[f"p{q}_lo"][i], s[f"p{q}_hi"][i]) for q in (50, 95, 99)]
                    if member:
                        cells.append(_prob(s["exceed"][i], s["exceed_lo"][i], s["exceed_hi"][i]))
                    cells.append(_ci(*_p95(c.main if member else c.main_joint, i)))
                    if member:
                        cells.append(_ci(*_p95(c.reversal, i)))
                    md.append("| " + " | ".join(cells) + " |")
                md.append("")
    return "\n".join(md)


def main_sign_worst(stats, members):
    """(p95, member index, speed index) of the largest main-sign 95th percentile among `members`."""
    best = (-np.inf, None, None)
    for (_, k), c in stats.by_case.items():
        if c is None:
            continue
        for i in members:
            v = c.main["p95"][i]
            if np.isfinite(v) and v > best[0]:
                best = (float(v), i, k)
    return best


def table7_rows(stats, model, msel, limits_pct, tests):
    """Per kind: (kind, member index, ic, speed index, stats of that case, AREMA %, test %)."""
    rows = []
    for kind in kinds_of(model, msel):
        members = [i for i in msel if model.member_kinds[i] == kind]
        p, i, ic, k = worst(stats, members)
        summary = stats.by_case[(ic, k)] if i is not None else None
        lim = float(limits_pct[i]) if i is not None else max(float(limits_pct[j]) for j in members)
        rows.append((kind, i, ic, k, summary, lim, tests.get(kind)))
    return rows


def _table7(out_dir, scenario, samples, stats, used, model, selected, limits_pct, tests, units):
    su = units["speed"]
    msel = selected[0]
    spec = scenario.realisations
    heads = _speed_texts(samples, su)
    md = ["# Table 7, probabilistic. Impact percentages over track-irregularity realisations beside the AREMA limits", "",
          f"{scenario.bridge.name} — {scenario.name}", ""]
    head = ["model", "kind", "mean_impact [%]", "p95_impact [%]", "p95_lo [%]", "p95_hi [%]", "arema_limit [%]",
            "p_exceed_arema [-]", "p_exceed_lo [-]", "p_exceed_hi [-]", "test_max_impact [%]", "member",
            f"speed [{su}]", "initial_condition", "realisations [-]", "p95_main_sign [%]", "main_sign_member",
            "speed_si [m/s]", "tensile_contact_share_at_speed [-]"]
    with results.atomic(Path(out_dir) / "table7_probabilistic.csv", newline="") as f:
        w = csv.writer(f)
        w.writerow(head)
        for m, name in zip(sorted(stats), samples.models):
            st = stats[m]
            md += [f"## {name}", ""] + _model_status(spec, used, m, st, model, selected, samples, heads, su)
            md += [f"| MEMBER | MEAN IMPACT - PERCENT | 95TH PERCENTILE IMPACT - PERCENT [{spec.confidence:.0%} CI] | "
                   "TOTAL AREMA SPECIFICATION IMPACT - PERCENT | P(IMPACT > AREMA) | MAXIMUM TEST (RECORDED) IMPACT - PERCENT "
                   "| WHERE | n | 95TH PERCENTILE, MAIN SIGN ONLY |", "|---|---|---|---|---|---|---|---|---|"]
            for kind, i, ic, k, c, lim, test in table7_rows(st, model, msel, limits_pct, tests):
                tested = f"{test:g}" if test is not None else DASH
                test_cell = full(test) if test is not None else ""
                if c is None:
                    md.append(f"| {KIND_NAMES.get(kind, kind).upper()} | {DASH} | {DASH} | {lim:.1f} | {DASH} | {tested} | | 0 | {DASH} |")
                    w.writerow([name, kind] + [""] * 4 + [full(lim)] + [""] * 3 + [test_cell] + [""] * (len(head) - 11))
                    continue
                mp, mi, mk = main_sign_worst(st, [j for j in msel if model.member_kinds[j] == kind])
                main_txt = f"{fmt(mp)} (member {model.member_ids[mi]}, {heads[mk]})" if mi is not None else DASH
                s = c.member
                md.append(f"| {KIND_NAMES.get(kind, kind).upper()} | {fmt(s['mean'][i])} | "
                          f"{_ci(s['p95'][i], s['p95_lo'][i], s['p95_hi'][i])} | {lim:.1f} | "
                          f"{_prob(s['exceed'][i], s['exceed_lo'][i], s['exceed_hi'][i])} | {tested} | "
                          f"member {model.member_ids[i]}, {heads[k]}, {samples.ics[ic]} | {c.n} | {main_txt} |")
                speed, speed_si = _speed_cells(samples.speeds[k], su)
                w.writerow([name, kind, full(s["mean"][i]), full(s["p95"][i]), full(s["p95_lo"][i]), full(s["p95_hi"][i]),
                            full(lim), full(s["exceed"][i]), full(s["exceed_lo"][i]), full(s["exceed_hi"][i]),
                            test_cell, model.member_ids[i], speed, samples.ics[ic], c.n,
                            full(mp), model.member_ids[mi] if mi is not None else "", speed_si,
                            full(st.tensile_share(samples.speeds, k))])
            md.append("")
    md += ["Per kind, the designated member (both planes) and the speed and initial condition where the 95th percentile "
           "of impact is largest; the mean and the probability of exceeding the AREMA limit (Chapter 15 §1.3.5, as in "
           "table7.md) at that member and speed. Impact: the larger of the tension and compression impacts (§5), as "
           "Table 7; MAIN SIGN ONLY: the largest 95th percentile of the impact against each member's larger static "
           "extreme, leaving out a diagonal's reversal side (a small static value, so small increments are large "
           "percentages).", ""]
    results.write_text(Path(out_dir) / "table7_probabilistic.md", "\n".join(md))


def _realisations_csv(path, entries, scenario, units):
    names = [m.name for m in scenario.realisations.models]
    su = units["speed"]
    shares = {}
    for m in {e["realisation"][0] for e in entries}:
        ok = [e["result"] for e in entries if e["realisation"][0] == m and e.get("result") is not None]
        shares.update({(m, row[0]): row for row in results.tensile_shares(ok)})
    with results.atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "realisation", "seed", "initial_condition", f"speed [{su}]", "status",
                    "n_steps [-]", "tensile_contact_steps [-]", "track_irregularity", "message", "speed_si [m/s]",
                    "tensile_contact [-]", "tensile_contact_share_at_speed [-]"])
        for e in sorted(entries, key=lambda e: (e["realisation"][:2], e["ic"], e["speed"])):
            m, k, seed = e["realisation"]
            r = e.get("result")
            t = results.tensile_contact(r) if r is not None else None
            row = shares.get((m, float(e["speed"])))
            speed, speed_si = _speed_cells(e["speed"], su)
            w.writerow([names[m], k, seed, e["ic"], speed,
                        "ok" if r is not None else "failed", r.n_steps if r else "",
                        r.tensile_steps if r is not None and t is not None else "",
                        getattr(r, "irregularity", "") if r else "", e.get("error", ""), speed_si,
                        "" if t is None else t, "" if row is None or row[1] == row[3] else repr(results.share_of(row))])
    return path


def _samples_npz(path, samples, scenario):
    st = samples.template.static
    data = {"speeds_m_s": np.asarray(samples.speeds), "initial_conditions": np.array(samples.ics),
            "member_ids": np.array(samples.template.member_ids), "joint_ids": np.array(samples.template.joint_ids),
            "base_seed": np.int64(scenario.realisations.seed),
            "member_main_sign": np.where(montecarlo.main_sign(st["member_max"], st["member_min"]), 1, -1).astype(np.int8),
            "joint_main_sign": np.where(montecarlo.main_sign(st["joint_max"], st["joint_min"]), 1, -1).astype(np.int8)}
    for m, name in zip(sorted(samples.member), samples.models):
        tag = case_name(name, "")
        data.update({f"{tag}__member_impact_pct": samples.member[m], f"{tag}__joint_impact_pct": samples.joint[m],
                     f"{tag}__member_main_impact_pct": samples.main[m],
                     f"{tag}__joint_main_impact_pct": samples.main_joint[m],
                     f"{tag}__member_reversal_impact_pct": samples.reversal[m],
                     f"{tag}__tensile_contact": samples.tensile[m],
                     f"{tag}__ok": samples.ok[m], f"{tag}__seeds": samples.seeds[m]})
    with results.atomic(path, "wb") as f:
        np.savez_compressed(f, **data)
    return path


# ---------------------------------------------------------------- plots
def _convergence_counts(n):
    counts = list(range(min(10, n), n + 1, max(1, n // 40)))
    return counts if counts[-1] == n else counts + [n]


def _plots(plots, scenario, samples, stats, model, selected, limits_pct, units, confidence, tests=None,
           deterministic=None):
    su = units["speed"]
    msel, jsel = selected
    tests, deterministic = tests or {}, deterministic or {}
    x = [to_unit(v, "speed", su) for v in samples.speeds]
    tol = scenario.realisations.tolerance
    out = []
    for m, name in zip(sorted(stats), samples.models):
        st, tag = stats[m], case_name(name, "")
        shares = [st.tensile_share(samples.speeds, k) for k in range(len(x))]
        for kind, i, ic, k, c, lim, _ in table7_rows(st, model, msel, limits_pct, {}):
            if c is None:
                continue
            mid, kname = model.member_ids[i], KIND_NAMES.get(kind, kind)
            ser = lambda key: st.series(ic, len(x), "member", i, key)          # noqa: E731
            where = f"member {mid} ({model.member_planes[i]} plane), {samples.ics[ic]}"
            level = [deterministic[(ic, kk)].impact["member_gov"][i] * 100.0 if (ic, kk) in deterministic else np.nan
                     for kk in range(len(x))]
            p95 = ser("p95")
            out.append(plotting.impact_band(
                plots / f"prob_impact_{kind}_{tag}.png", x, ("5–95 % of realisations", ser("p5"), p95),
                [("mean", ser("mean")), ("median", ser("p50")), ("95th percentile", p95)],
                f"{scenario.bridge.name}, {name}\nimpact in the {kname}: {where}", su,
                [(f"AREMA limit {lim:.1f} %", lim)],
                tests=[(f"field test max {tests[kind]:g} %", tests[kind])] if kind in tests else (),
                deterministic=("deterministic, level track", level) if deterministic else None,
                tensile=[(x[kk], p95[kk], shares[kk]) for kk in range(len(x)) if shares[kk] > 0]))
            rows = samples.ok[m][:, ic, k]
            vals = samples.member[m][rows, ic, k, i]
            vals = vals[np.isfinite(vals)]                                    # undefined: in no percentile
            s = c.member
            speed = f"{num(x[k])} {su}"
            out.append(plotting.histogram(
                plots / f"prob_histogram_{kind}_{tag}.png", vals,
                f"{scenario.bridge.name}, {name}\n{kname}: {where}, {speed} (largest 95th percentile), {vals.size} realisations",
                "impact [%]", [(f"mean {fmt(s['mean'][i])} %", s["mean"][i], "0.2"),
                               (f"95th percentile {fmt(s['p95'][i])} %", s["p95"][i], "tab:purple"),
                               (f"AREMA limit {lim:.1f} %", lim, "tab:red")]))
        conv = convergence_series(st, samples, m, model, selected, x, su, confidence)
        if conv:
            out.append(plotting.percentile_convergence(
                plots / f"prob_convergence_{tag}.png", conv,
                f"{scenario.bridge.name}, {name}\nconvergence of the 95th percentile, main side (the stopping rule's), "
                f"widest {confidence:.0%} interval of each kind", tolerance=tol))
    return out


def convergence_series(st, samples, m, model, selected, x, su, confidence):
    """Per kind of designated member, and for the designated joints: the item and case of the widest
    main-side 95th-percentile interval (the one that decides the stopping rule), its estimate and
    interval against the number of realisations [(label, counts, estimate, lower, upper)]."""
    msel, jsel = selected
    groups = [(KIND_NAMES.get(kind, kind), "main", [i for i in msel if model.member_kinds[i] == kind], "member")
              for kind in kinds_of(model, msel)] + ([("nodes", "main_joint", list(jsel), "node")] if jsel else [])
    out = []
    for label, attr, sel, what in groups:
        best = _widest(st, [(attr, sel, what)])
        if best is None:
            continue
        _, _, i, ic, k = best
        rows = samples.ok[m][:, ic, k]
        data = samples.main[m] if what == "member" else samples.main_joint.get(m, samples.joint[m])
        vals = data[rows, ic, k, i]
        vals = vals[np.isfinite(vals)]
        if not vals.size:
            continue
        counts = _convergence_counts(vals.size)
        est, lo, hi = probabilistic.convergence_path(vals[:, None], counts, 95.0, confidence)
        ids = model.member_ids if what == "member" else model.joint_ids
        out.append((f"{label}: {what} {ids[i]}, {num(x[k])} {su}, {samples.ics[ic]}", counts, est[:, 0], lo[:, 0], hi[:, 0]))
    return out


# ---------------------------------------------------------------- the deterministic counterpart
def level_track(scenario, model=None):
    """The deterministic counterpart of a probabilistic sweep: every speed × initial condition of the
    scenario on level rails (its tracks without their irregularity; the trains start where they do
    on the rough track), in this process. {(ic index, speed index): CaseResult}."""
    tracks = [dataclasses.replace(t, irregularity=None) for t in scenario.tracks]
    sc = dataclasses.replace(scenario, tracks=tracks, outputs=dataclasses.replace(scenario.outputs, history=False))
    out = {}
    for ic, spec in enumerate(sc.initial_conditions):
        for k, r in enumerate(analysis.simulate(sc, sc.speeds, sc.speed_labels, spec, model=model)):
            out[(ic, k)] = r
    return out


# ---------------------------------------------------------------- entry point
def write(scenario, entries, used, out_dir, field_tests=None, deterministic=None):
    """Write the probabilistic tables, samples and plots; returns the paths written. `deterministic`:
    level_track's results, drawn on the band plots and listed in probabilistic_impact.csv."""
    out_dir = Path(out_dir)
    plots = out_dir / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    units = scenario.outputs.units
    spec = scenario.realisations
    written = [_realisations_csv(out_dir / "realisations.csv", entries, scenario, units)]
    samples = montecarlo.gather(scenario, entries)
    if samples.template is None:
        results.write_text(out_dir / "probabilistic_impact.md", f"# {scenario.name}\n\n_no successful cases_\n")
        return written + [out_dir / "probabilistic_impact.md"]
    model = BridgeModel(scenario.bridge, condense=scenario.solver.condense)
    limits_pct = arema.scenario_limits(model, scenario) * 100.0
    msel, jsel = designated(model, scenario)
    osel_m, osel_j = analysis.selection(model, scenario)
    items = ([("member", int(i), model.member_ids[i], model.member_kinds[i], model.member_planes[i]) for i in osel_m]
             + [("joint", int(j), model.joint_ids[j], "node", model.joint_planes[j]) for j in osel_j])
    stats = {m: Stats(samples, m, limits_pct, spec.confidence) for m in sorted(samples.member)}
    tests = field_test_values(scenario, field_tests)
    written.append(_samples_npz(out_dir / "samples.npz", samples, scenario))
    written.append(_impact_csv(out_dir / "probabilistic_impact.csv", scenario, samples, stats, model, items, limits_pct,
                               units, spec.confidence, deterministic))
    results.write_text(out_dir / "probabilistic_impact.md", _impact_md(scenario, samples, stats, used, model, items,
                                                                (msel, jsel), limits_pct, units))
    _table7(out_dir, scenario, samples, stats, used, model, (msel, jsel), limits_pct, tests, units)
    written += [out_dir / "probabilistic_impact.md", out_dir / "table7_probabilistic.md", out_dir / "table7_probabilistic.csv"]
    written += _plots(plots, scenario, samples, stats, model, (msel, jsel), limits_pct, units, spec.confidence, tests,
                      deterministic)
    return written
