"""The report of a probabilistic sweep (scenario `realisations:`): impact statistics over the
track-irregularity realisations, per model (e.g. FRA class), initial condition, speed and item.

* probabilistic_impact.csv / .md: per member and joint of the outputs selection, per speed: the
  number of realisations, mean, standard deviation, 50th/95th/99th percentiles each with its
  confidence interval (order statistics, `probabilistic`), the AREMA limit and the probability of
  exceeding it with its interval; the Markdown leads with the speed of the largest 95th percentile
  of each kind of member.
* table7_probabilistic.md / .csv: Table 7's layout (report.write_table7) per model: for each kind,
  the designated member and speed with the largest 95th percentile, its mean, the 95th percentile
  and its interval beside the AREMA limit, the probability of exceeding the limit, the field test.
* realisations.csv (every case: model, realisation, seed, status) and samples.npz (every
  realisation's governing impact of every member and joint, %).
* plots/: per kind, impact against speed with the 5-95 % band shaded and the AREMA limit; the
  histogram at the worst speed; the convergence of the 95th percentile as realisations are added.

Speeds are in the scenario's `outputs.units`; impacts in % (the larger of the two signs', §5).
An interval bound that n realisations cannot give is left empty (CSV) or "—" (Markdown).
"""
import csv
from pathlib import Path

import numpy as np

from . import analysis, arema, montecarlo, plotting, probabilistic, results
from .bridge import BridgeModel
from .report import DASH, KIND_NAMES, designated, field_test_values, fmt, full, kinds_of, num
from .results import case_name
from .units import to_unit

STATS = ("mean", "std", "p50", "p50_lo", "p50_hi", "p95", "p95_lo", "p95_hi", "p99", "p99_lo", "p99_hi")


class Stats:
    """Statistics of one model: s[(ic, k)] = (member summary, joint summary, member p5, joint p5)
    over the realisations that ran at that case; None where none did."""

    def __init__(self, samples, m, limits_pct, confidence):
        self.n_real = samples.ok[m].shape[0]
        self.by_case = {}
        ok = samples.ok[m]
        for ic in range(ok.shape[1]):
            for k in range(ok.shape[2]):
                rows = ok[:, ic, k]
                if not rows.any():
                    self.by_case[(ic, k)] = None
                    continue
                xm, xj = samples.member[m][rows, ic, k], samples.joint[m][rows, ic, k]
                self.by_case[(ic, k)] = (probabilistic.summarise(xm, limits_pct, confidence),
                                         probabilistic.summarise(xj, None, confidence),
                                         probabilistic.percentile(xm, 5.0, confidence)[0],
                                         probabilistic.percentile(xj, 5.0, confidence)[0],
                                         int(rows.sum()), int((~rows).sum()),
                                         probabilistic.percentile(samples.main[m][rows, ic, k], 95.0, confidence))

    def series(self, ic, n_speeds, what, i, key):
        """One statistic of item i across the speeds (NaN where no realisation ran)."""
        out = np.full(n_speeds, np.nan)
        for k in range(n_speeds):
            c = self.by_case.get((ic, k))
            if c is not None:
                out[k] = c[2 if what == "member" else 3][i] if key == "p5" else c[0 if what == "member" else 1][key][i]
        return out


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
            v = c[0]["p95"][i]
            if np.isfinite(v) and v > best[0]:
                best = (float(v), i, c_ic, k)
    return best


# ---------------------------------------------------------------- tables
def _impact_csv(path, scenario, samples, stats, model, items, limits_pct, units, confidence):
    su = units["speed"]
    with results.atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "initial_condition", f"speed [{su}]", "item", "id", "kind", "plane", "realisations [-]",
                    "failed [-]"] + [f"{s} [%]" for s in STATS] + ["arema_limit [%]", "p_exceed_arema [-]",
                                                                    "p_exceed_arema_lo [-]", "p_exceed_arema_hi [-]",
                                                                    "confidence [-]"])
        for m, name in zip(sorted(stats), samples.models):
            st = stats[m]
            for ic, icn in enumerate(samples.ics):
                for k, v in enumerate(samples.speeds):
                    c = st.by_case[(ic, k)]
                    if c is None:
                        continue
                    for what, i, iid, kind, plane in items:
                        s = c[0 if what == "member" else 1]
                        row = [name, icn, full(to_unit(v, "speed", su)), what, iid, kind, plane, c[4], c[5]]
                        row += [full(s[key][i]) for key in STATS]
                        if what == "member":
                            row += [full(limits_pct[i]), full(s["exceed"][i]), full(s["exceed_lo"][i]), full(s["exceed_hi"][i])]
                        else:
                            row += ["", "", "", ""]
                        w.writerow(row + [full(confidence)])
    return path


def widest_interval(stats, model, selected):
    """(width, 'member 15' | 'node 7', speed index) of the widest 95th-percentile interval among the
    designated members and joints at any speed and initial condition (those the convergence rule
    checks, montecarlo.converged); width inf where a bound is still out of reach (too few
    realisations), None if nothing ran."""
    msel, jsel = selected
    best = None
    for (_, k), c in sorted(stats.by_case.items()):
        if c is None:
            continue
        for summary, sel, ids, what in ((c[0], msel, model.member_ids, "member"), (c[1], jsel, model.joint_ids, "node")):
            for i in sel:
                if np.isnan(summary["mean"][i]):          # undefined in every realisation: not checked
                    continue
                w = summary["p95_hi"][i] - summary["p95_lo"][i]
                w = np.inf if np.isnan(w) else float(w)
                if best is None or w > best[0]:
                    best = (w, f"{what} {ids[i]}", k)
    return best


def _status(spec, used, m, widest=None, speed_text=str):
    """The count of realisations used and, with a tolerance, whether the 95th percentile converged
    and how wide its widest interval still is (`widest`: widest_interval)."""
    n, conv = used.get(m, (0, False))
    if spec.tolerance is None:
        return f"{n} realisations (no convergence tolerance asked)"
    text = (f"{n} of at most {spec.count} realisations: the 95th percentile's {spec.confidence:.0%} interval is "
            + (f"narrower than {spec.tolerance:g} points for every designated member and joint at every speed (converged)"
               if conv else f"still {spec.tolerance:g} points wide or wider somewhere (not converged)"))
    if widest is not None:
        w, what, k = widest
        reach = ("has no upper bound yet (too few realisations for it)" if not np.isfinite(w) else
                 f"is {fmt(w)} points wide")
        text += f"; the widest, {what} at {speed_text(k)}, {reach}"
    return text


def _speed_texts(samples, su):
    """Each sample speed as the report writes it ('40 mph'), by speed index."""
    return [f"{num(to_unit(v, 'speed', su))} {su}" for v in samples.speeds]


def _impact_md(scenario, samples, stats, used, model, items, selected, limits_pct, units):
    su = units["speed"]
    msel = selected[0]
    spec = scenario.realisations
    heads = _speed_texts(samples, su)
    md = [f"# {scenario.name}", "", "Impact statistics over realisations of the track irregularity.", "",
          f"Bridge: {scenario.bridge.name}. Impact in % (the larger of the two signs', §5) over track-irregularity "
          f"realisations (base seed {spec.seed}); percentiles with their {spec.confidence:.0%} distribution-free "
          f"intervals from order statistics [lower, upper] ({DASH}: more realisations needed for that bound); "
          f"P(> AREMA): fraction of realisations above the member's AREMA limit, Clopper–Pearson interval.", ""]
    for m, name in zip(sorted(stats), samples.models):
        st = stats[m]
        md += [f"## {name}", "", _status(spec, used, m, widest_interval(st, model, selected), heads.__getitem__) + ".", ""]
        for ic, icn in enumerate(samples.ics):
            md += [f"### initial condition: {icn}", "", "Speed of the largest 95th percentile per kind of member:", ""]
            for kind in kinds_of(model, msel):
                p, i, _, k = worst(st, [j for j in msel if model.member_kinds[j] == kind], ic)
                md.append(f"- {KIND_NAMES.get(kind, kind)}: {heads[k]} (member {model.member_ids[i]}, 95th percentile "
                          f"{fmt(p)} %)" if i is not None else f"- {KIND_NAMES.get(kind, kind)}: {DASH}")
            md.append("")
            for what, i, iid, kind, plane in items:
                lim = f", AREMA limit {fmt(limits_pct[i])} %" if what == "member" else ""
                md += [f"#### {what if what == 'member' else 'node'} {iid} ({kind.replace('_', ' ')}, {plane} plane{lim})", "",
                       "| speed | n | mean | std | 50th | 95th | 99th |" + (" P(> AREMA) |" if what == "member" else ""),
                       "|---|---|---|---|---|---|---|" + ("---|" if what == "member" else "")]
                for k in range(len(samples.speeds)):
                    c = st.by_case[(ic, k)]
                    if c is None:
                        md.append(f"| {heads[k]} | 0 | {DASH} | {DASH} | {DASH} | {DASH} | {DASH} |" + (f" {DASH} |" if what == "member" else ""))
                        continue
                    s = c[0 if what == "member" else 1]
                    cells = [heads[k], str(c[4]) + (f" ({c[5]} failed)" if c[5] else ""), fmt(s["mean"][i]) or DASH,
                             fmt(s["std"][i]) or DASH] + [_ci(s[f"p{q}"][i], s[f"p{q}_lo"][i], s[f"p{q}_hi"][i]) for q in (50, 95, 99)]
                    if what == "member":
                        cells.append(_prob(s["exceed"][i], s["exceed_lo"][i], s["exceed_hi"][i]))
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
            v = c[6][0][i]
            if np.isfinite(v) and v > best[0]:
                best = (float(v), i, k)
    return best


def table7_rows(stats, model, msel, limits_pct, tests):
    """Per kind: (kind, member index, ic, speed index, summary of that case, AREMA %, test %)."""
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
    with results.atomic(Path(out_dir) / "table7_probabilistic.csv", newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "kind", "mean_impact [%]", "p95_impact [%]", "p95_lo [%]", "p95_hi [%]", "arema_limit [%]",
                    "p_exceed_arema [-]", "p_exceed_lo [-]", "p_exceed_hi [-]", "test_max_impact [%]", "member",
                    f"speed [{su}]", "initial_condition", "realisations [-]", "p95_main_sign [%]", "main_sign_member"])
        for m, name in zip(sorted(stats), samples.models):
            md += [f"## {name}", "", _status(spec, used, m, widest_interval(stats[m], model, selected),
                                             heads.__getitem__) + ".", "",
                   f"| MEMBER | MEAN IMPACT - PERCENT | 95TH PERCENTILE IMPACT - PERCENT [{spec.confidence:.0%} CI] | "
                   "TOTAL AREMA SPECIFICATION IMPACT - PERCENT | P(IMPACT > AREMA) | MAXIMUM TEST (RECORDED) IMPACT - PERCENT "
                   "| WHERE | n | 95TH PERCENTILE, MAIN SIGN ONLY |", "|---|---|---|---|---|---|---|---|---|"]
            for kind, i, ic, k, c, lim, test in table7_rows(stats[m], model, msel, limits_pct, tests):
                tested = f"{test:g}" if test is not None else DASH
                if c is None:
                    md.append(f"| {KIND_NAMES.get(kind, kind).upper()} | {DASH} | {DASH} | {lim:.1f} | {DASH} | {tested} | | 0 | {DASH} |")
                    w.writerow([name, kind] + [""] * 4 + [full(lim)] + [""] * 3 + [full(test) if test is not None else ""] + [""] * 6)
                    continue
                mp, mi, mk = main_sign_worst(stats[m], [j for j in msel if model.member_kinds[j] == kind])
                main_txt = f"{fmt(mp)} (member {model.member_ids[mi]}, {heads[mk]})" if mi is not None else DASH
                s = c[0]
                md.append(f"| {KIND_NAMES.get(kind, kind).upper()} | {fmt(s['mean'][i])} | "
                          f"{_ci(s['p95'][i], s['p95_lo'][i], s['p95_hi'][i])} | {lim:.1f} | "
                          f"{_prob(s['exceed'][i], s['exceed_lo'][i], s['exceed_hi'][i])} | {tested} | "
                          f"member {model.member_ids[i]}, {heads[k]}, {samples.ics[ic]} | {c[4]} | {main_txt} |")
                w.writerow([name, kind, full(s["mean"][i]), full(s["p95"][i]), full(s["p95_lo"][i]), full(s["p95_hi"][i]),
                            full(lim), full(s["exceed"][i]), full(s["exceed_lo"][i]), full(s["exceed_hi"][i]),
                            full(test) if test is not None else "", model.member_ids[i],
                            full(to_unit(samples.speeds[k], "speed", su)), samples.ics[ic], c[4],
                            full(mp), model.member_ids[mi] if mi is not None else ""])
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
    with results.atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "realisation", "seed", "initial_condition", f"speed [{units['speed']}]", "status",
                    "n_steps [-]", "tensile_contact_steps [-]", "track_irregularity", "message"])
        for e in sorted(entries, key=lambda e: (e["realisation"][:2], e["ic"], e["speed"])):
            m, k, seed = e["realisation"]
            r = e.get("result")
            w.writerow([names[m], k, seed, e["ic"], full(to_unit(e["speed"], "speed", units["speed"])),
                        "ok" if r is not None else "failed", r.n_steps if r else "", r.tensile_steps if r else "",
                        getattr(r, "irregularity", "") if r else "", e.get("error", "")])
    return path


def _samples_npz(path, samples, scenario):
    data = {"speeds_m_s": np.asarray(samples.speeds), "initial_conditions": np.array(samples.ics),
            "member_ids": np.array(samples.template.member_ids), "joint_ids": np.array(samples.template.joint_ids),
            "base_seed": np.int64(scenario.realisations.seed)}
    for m, name in zip(sorted(samples.member), samples.models):
        tag = case_name(name, "")
        data.update({f"{tag}__member_impact_pct": samples.member[m], f"{tag}__joint_impact_pct": samples.joint[m],
                     f"{tag}__ok": samples.ok[m], f"{tag}__seeds": samples.seeds[m]})
    with results.atomic(path, "wb") as f:
        np.savez_compressed(f, **data)
    return path


# ---------------------------------------------------------------- plots
def _plots(plots, scenario, samples, stats, model, msel, limits_pct, units, confidence):
    su = units["speed"]
    x = [to_unit(v, "speed", su) for v in samples.speeds]
    out = []
    for m, name in zip(sorted(stats), samples.models):
        st, tag = stats[m], case_name(name, "")
        conv = []
        for kind, i, ic, k, c, lim, _ in table7_rows(st, model, msel, limits_pct, {}):
            if c is None:
                continue
            mid, kname = model.member_ids[i], KIND_NAMES.get(kind, kind)
            ser = lambda key: st.series(ic, len(x), "member", i, key)          # noqa: E731
            where = f"member {mid} ({model.member_planes[i]} plane), {samples.ics[ic]}"
            out.append(plotting.impact_band(
                plots / f"prob_impact_{kind}_{tag}.png", x, ("5–95 % of realisations", ser("p5"), ser("p95")),
                [("mean", ser("mean")), ("median", ser("p50")), ("95th percentile", ser("p95"))],
                f"{scenario.bridge.name}, {name}\nimpact in the {kname}: {where}", su,
                [(f"AREMA limit {lim:.1f} %", lim)]))
            rows = samples.ok[m][:, ic, k]
            vals = samples.member[m][rows, ic, k, i]
            s = c[0]
            speed = f"{num(x[k])} {su}"
            out.append(plotting.histogram(
                plots / f"prob_histogram_{kind}_{tag}.png", vals,
                f"{scenario.bridge.name}, {name}\n{kname}: {where}, {speed} (largest 95th percentile), {rows.sum()} realisations",
                "impact [%]", [(f"mean {fmt(s['mean'][i])} %", s["mean"][i], "0.2"),
                               (f"95th percentile {fmt(s['p95'][i])} %", s["p95"][i], "tab:purple"),
                               (f"AREMA limit {lim:.1f} %", lim, "tab:red")]))
            counts = list(range(min(10, vals.size), vals.size + 1, max(1, vals.size // 40)))
            counts = counts if counts[-1] == vals.size else counts + [vals.size]
            est, lo, hi = probabilistic.convergence_path(vals[:, None], counts, 95.0, confidence)
            conv.append((f"{kname}: member {mid}, {speed}", counts, est[:, 0], lo[:, 0], hi[:, 0]))
        if conv:
            out.append(plotting.percentile_convergence(
                plots / f"prob_convergence_{tag}.png", conv,
                f"{scenario.bridge.name}, {name}\nconvergence of the 95th percentile ({confidence:.0%} interval shaded), "
                "worst speed of each kind"))
    return out


# ---------------------------------------------------------------- entry point
def write(scenario, entries, used, out_dir, field_tests=None):
    """Write the probabilistic tables, samples and plots; returns the paths written."""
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
                               units, spec.confidence))
    results.write_text(out_dir / "probabilistic_impact.md", _impact_md(scenario, samples, stats, used, model, items,
                                                                (msel, jsel), limits_pct, units))
    _table7(out_dir, scenario, samples, stats, used, model, (msel, jsel), limits_pct, tests, units)
    written += [out_dir / "probabilistic_impact.md", out_dir / "table7_probabilistic.md", out_dir / "table7_probabilistic.csv"]
    written += _plots(plots, scenario, samples, stats, model, msel, limits_pct, units, spec.confidence)
    return written
