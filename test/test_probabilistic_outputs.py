"""What a probabilistic sweep writes and draws (bridge_sim.probreport), checked against its own
samples and cases by hand: the stopping rule on the main side only, the reversal side beside it,
the convergence plot (shading where both bounds exist, the interval's width against the
tolerance), the band plots (the level-track result, the AREMA limit, the field test, the speeds
whose contact went tensile), samples.npz's main-side impacts, and realisations.csv's speeds.

One sweep: the test Warren truss with a field-test maximum for its bottom chord, FRA class 4 track,
50 and 70 mph, 80 realisations (the 95th percentile's upper bound needs 72), tolerance 0.5 points in
rounds of 40 (not met: the rule runs them all). Plots are checked through the data of the
matplotlib figures (plotting._save is wrapped to keep them), not through pixels.
"""
import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim import cli, montecarlo, plotting, probabilistic, probreport, report
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_scenario
from test_bad_input import make_tree
from test_realisations import FRA4

K, SPEEDS, TOL = 80, ("50 mph", "70 mph"), 0.5
FIELD = 13.8                                    # R-447 Table 7, Priest River bottom chord
MPH = 0.44704


def probabilistic_tree(tmp_path, **realisations):
    def scenario(d):
        d.update(speeds=list(SPEEDS), initial_conditions=[{"name": "none"}],
                 tracks=[{**d["tracks"][0], "irregularity": dict(FRA4)}],
                 realisations={"seed": 447, **realisations}, outputs={**d["outputs"], "history": False})

    def bridge(b):
        b["report"]["test_max_impact"] = {"bottom_chord": FIELD}
    return make_tree(tmp_path, scenario=scenario, bridge=bridge)["scenarios"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The CLI sweep; probreport.write is wrapped to keep the entries, plotting._save the figures."""
    tmp = tmp_path_factory.mktemp("prob")
    path = probabilistic_tree(tmp, count=K, tolerance=TOL, round=40)
    out = tmp / "out"
    kept = {"figures": {}}
    write, save = probreport.write, plotting._save

    def keep_write(scenario, entries, used, out_dir, **kw):
        kept.update(entries=entries, used=used, scenario=scenario, kw=kw)
        return write(scenario, entries, used, out_dir, **kw)

    def keep_save(fig, p):
        kept["figures"][Path(p).name] = fig
        return save(fig, p)

    mp = pytest.MonkeyPatch()
    mp.setattr(probreport, "write", keep_write)
    mp.setattr(plotting, "_save", keep_save)
    try:
        import contextlib
        import io
        so, se = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
            rc = cli.main(["sweep", str(path), "--quiet", "--workers", "2", "--out", str(out)])
    finally:
        mp.undo()
    assert rc == 0, se.getvalue()
    kept.update(path=path, out=out, stdout=so.getvalue(), stderr=se.getvalue())
    sc = load_scenario(path)
    model = BridgeModel(sc.bridge, condense=sc.solver.condense, damping=sc.damping)
    kept["model"], kept["designated"] = model, report.designated(model, sc)
    return kept


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def by_hand_main(r, what):
    """The main-side and reversal-side impacts (%) of a case from its static and dynamic extremes:
    against the larger static extreme, and against the other one (NaN where it is of the same sign
    or zero, as impact.py's 1e-6)."""
    smax, smin = r.static[f"{what}_max"], r.static[f"{what}_min"]
    dmax, dmin = r.dynamic[f"{what}_max"], r.dynamic[f"{what}_min"]
    scale = np.maximum(np.abs(smax), np.abs(smin))
    pos = np.where(smax > 1e-6 * scale, dmax / np.where(smax == 0, 1, smax) - 1, np.nan) * 100
    neg = np.where(smin < -1e-6 * scale, dmin / np.where(smin == 0, 1, smin) - 1, np.nan) * 100
    big = np.abs(smax) >= np.abs(smin)
    return np.where(big, pos, neg), np.where(big, neg, pos)


def ranks(n, p=0.95):
    return probabilistic.order_ranks(n, p, 0.95)[:2]


def interval(x):
    """(estimate, lower, upper) of the 95th percentile of x by hand: order statistics x(l), x(u)."""
    x = np.sort(np.asarray(x, float))
    l, u = ranks(x.size)
    return np.quantile(x, 0.95), (x[l - 1] if l >= 1 else np.nan), (x[u - 1] if u <= x.size else np.nan)


def samples_of(run):
    """{(speed index, 'member'|'joint', id): main-side samples in realisation order} by hand, and
    the reversal side of the members."""
    main, rev = {}, {}
    ents = sorted(run["entries"], key=lambda e: e["realisation"][1])
    speeds = run["scenario"].speeds
    for e in ents:
        r = e["result"]
        k = speeds.index(e["speed"])
        for what, ids in (("member", r.member_ids), ("joint", r.joint_ids)):
            m, v = by_hand_main(r, what)
            for i, iid in enumerate(ids):
                main.setdefault((k, what, iid), []).append(m[i])
                if what == "member":
                    rev.setdefault((k, what, iid), []).append(v[i])
    return {k: np.array(v) for k, v in main.items()}, {k: np.array(v) for k, v in rev.items()}


# ---------------------------------------------------------------- the stopping rule and its report
def test_the_rule_reports_the_main_side_and_the_reversal_side_apart(run):
    """Widest 95th-percentile intervals by hand from the cases' extremes: the rule's (main side of
    the designated members and joints) is named in the status, the reversal side's beside it."""
    main, rev = samples_of(run)
    model, (msel, jsel) = run["model"], run["designated"]
    des = [("member", model.member_ids[i]) for i in msel] + [("joint", model.joint_ids[j]) for j in jsel]
    widths = {(k, w, i): interval(main[(k, w, i)])[2] - interval(main[(k, w, i)])[1] for k in range(2) for w, i in des}
    (k_main, what, iid), w_main = max(widths.items(), key=lambda kv: kv[1])
    rwidths = {(k, i): interval(rev[(k, "member", i)])[2] - interval(rev[(k, "member", i)])[1]
               for k in range(2) for w, i in des if w == "member" and np.all(np.isfinite(rev[(k, "member", i)]))}
    assert rwidths, "the test truss has diagonals with both signs"
    (k_rev, rid), w_rev = max(rwidths.items(), key=lambda kv: kv[1])
    assert run["used"] == {0: (K, False)} and w_main > TOL
    md = (run["out"] / "table7_probabilistic.md").read_text()
    word = "member" if what == "member" else "node"
    assert (f"{K} of at most {K} realisations: the 95th percentile's 95% interval on the main side" in md)
    assert f"the widest, {word} {iid} at {SPEEDS[k_main]}, is {report.fmt(w_main)} points wide" in md
    assert (f"on the reversal side (a member's impact against its smaller static extreme of the other sign; reported, "
            f"not in the rule) the widest, member {rid} at {SPEEDS[k_rev]}, is {report.fmt(w_rev)} points wide") in md
    # the governing impact (larger of both signs) would have let the reversal side into the rule
    gov = {(k, i): np.fmax(main[(k, "member", i)], rev[(k, "member", i)]) for k in range(2) for w, i in des if w == "member"}
    assert max(interval(x)[2] - interval(x)[1] for x in gov.values()) > w_main


def test_the_rule_stops_on_the_main_side_where_the_reversal_side_would_not(run, tmp_path):
    """montecarlo.run in rounds of 60 with a tolerance between the widest interval of the main side
    after 60 realisations and that of the governing impact (reversal side included), both by hand
    at 60 % confidence: it stops after 60 and says it converged (the governing impact would have
    run all 80 and not converged, as its interval is wider still after 80)."""
    main, rev = samples_of(run)
    model, (msel, jsel) = run["model"], run["designated"]
    des = [("member", model.member_ids[i]) for i in msel] + [("joint", model.joint_ids[j]) for j in jsel]

    def widest(n, governing):
        l, u, _ = probabilistic.order_ranks(n, 0.95, 0.6)
        out = 0.0
        for k in range(2):
            for w, i in des:
                x = np.fmax(main[(k, w, i)], rev[(k, w, i)]) if governing and w == "member" else main[(k, w, i)]
                x = np.sort(x[:n])
                out = max(out, x[u - 1] - x[l - 1])
        return out
    w_main, w_gov = widest(60, False), widest(60, True)
    assert w_gov > 1.2 * w_main and widest(K, True) > w_gov, (w_main, w_gov, widest(K, True))
    tol = math.sqrt(w_main * w_gov)
    path = probabilistic_tree(tmp_path, count=K, tolerance=tol, round=60, confidence=0.6)
    sc = load_scenario(path)
    entries, used = montecarlo.run(sc, str(path), msel, jsel, progress=False, workers=2)
    assert used == {0: (60, True)} and len(entries) == 2 * 60
    # the samples of those 60 are those of the first 60 of the full run (seeds do not depend on rounds)
    s = montecarlo.gather(sc, entries)
    for k in range(2):
        for i in msel:
            assert np.array_equal(s.main[0][:, 0, k, i], main[(k, "member", model.member_ids[i])][:60])


# ---------------------------------------------------------------- samples.npz and the tables
def test_samples_hold_the_main_and_reversal_side_impacts(run):
    d = np.load(run["out"] / "samples.npz")
    main, rev = samples_of(run)
    ids, jids = list(d["member_ids"]), list(d["joint_ids"])
    r0 = run["entries"][0]["result"]
    assert np.array_equal(d["member_main_sign"], np.where(np.abs(r0.static["member_max"]) >= np.abs(r0.static["member_min"]), 1, -1))
    for k in range(2):
        for i, iid in enumerate(ids):
            np.testing.assert_allclose(d["FRA_class_4__member_main_impact_pct"][:, 0, k, i], main[(k, "member", iid)],
                                       rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(d["FRA_class_4__member_reversal_impact_pct"][:, 0, k, i], rev[(k, "member", iid)],
                                       rtol=1e-12, atol=1e-12)
        for j, jid in enumerate(jids):
            np.testing.assert_allclose(d["FRA_class_4__joint_main_impact_pct"][:, 0, k, j], main[(k, "joint", jid)],
                                       rtol=1e-12, atol=1e-12)
    tens = d["FRA_class_4__tensile_contact"]
    for e in run["entries"]:
        k = run["scenario"].speeds.index(e["speed"])
        assert tens[e["realisation"][1], 0, k] == (e["result"].tensile_steps > 0)
    # probabilistic_impact.csv: the main and reversal sides' 95th percentile and interval, the level track
    level = run["kw"]["deterministic"]
    for r in rows(run["out"] / "probabilistic_impact.csv"):
        k = SPEEDS.index(f"{r['speed [mph]']} mph")
        key = (k, r["item"], r["id"])
        for side, x in (("main", main.get(key)), ("reversal", rev.get(key))):
            if x is None or not np.all(np.isfinite(x)):
                continue
            est, lo, hi = interval(x)
            assert float(r[f"p95_{side}_side [%]"]) == pytest.approx(est, rel=1e-12)
            assert float(r[f"p95_{side}_side_lo [%]"]) == pytest.approx(lo, rel=1e-12)
            assert float(r[f"p95_{side}_side_hi [%]"]) == pytest.approx(hi, rel=1e-12)
        res = level[(0, k)]
        ids_ = res.member_ids if r["item"] == "member" else res.joint_ids
        assert float(r["level_track_impact [%]"]) == pytest.approx(
            100 * res.impact[f"{r['item']}_gov"][ids_.index(r["id"])], rel=1e-12)
        assert r["undefined [-]"] == "0"


def test_realisations_csv_gives_speeds_as_the_scenario_states_them(run):
    """'50 mph' is 22.352 m/s, 50.00000000000001 mph back in mph: printed 50, with the SI value in
    full beside it; each case's tensile flag, and the share of its speed."""
    real = rows(run["out"] / "realisations.csv")
    speeds = run["scenario"].speeds
    assert {r["speed [mph]"] for r in real} == {"50", "70"}
    for r in real:
        assert float(r["speed_si [m/s]"]) == speeds[SPEEDS.index(f"{r['speed [mph]']} mph")]    # exact, full precision
        assert r["tensile_contact [-]"] == str(int(int(r["tensile_contact_steps [-]"]) > 0))
    for v in ("50", "70"):
        at = [r for r in real if r["speed [mph]"] == v]
        share = np.mean([r["tensile_contact [-]"] == "1" for r in at])
        assert {float(r["tensile_contact_share_at_speed [-]"]) for r in at} == {share}
    for name in ("probabilistic_impact.csv", "table7_probabilistic.csv"):
        assert {r["speed [mph]"] for r in rows(run["out"] / name)} <= {"50", "70"}, name


def test_the_tables_state_the_tensile_share_per_speed_and_warn(run):
    real = rows(run["out"] / "realisations.csv")
    parts, total = [], 0
    for v in ("50", "70"):
        k = sum(r["tensile_contact [-]"] == "1" for r in real if r["speed [mph]"] == v)
        total += k
        parts.append(f"{v} mph {k} of {K} ({100 * k / K:.3g} %)")
    assert total > 0                       # FRA class 4 at 50-70 mph lifts the test cars' wheels
    line = ("Contact in tension (cases in which a wheel's contact force went below zero, per speed): "
            + "; ".join(parts) + ".")
    for name in ("table7_probabilistic.md", "probabilistic_impact.md"):
        text = (run["out"] / name).read_text()
        assert line in text, name
        assert f"**Warning:** a contact force went below zero in {total} of {2 * K} cases" in text
        assert "assume a wheel that cannot leave the rail" in text
    assert f"FRA class 4: {line}" in run["stdout"]
    assert "warning: FRA class 4: a contact force went below zero" in run["stderr"]
    for r in rows(run["out"] / "table7_probabilistic.csv"):
        at = [x for x in real if x["speed [mph]"] == r["speed [mph]"]]
        assert float(r["tensile_contact_share_at_speed [-]"]) == np.mean([x["tensile_contact [-]"] == "1" for x in at])


# ---------------------------------------------------------------- plots
def lines_by_label(ax):
    return {ln.get_label(): ln for ln in ax.get_lines()}


def test_the_band_plots_draw_the_level_track_the_limit_the_field_test_and_the_tensile_speeds(run, tmp_path, capsys):
    """The level-track line equals a separate deterministic sweep of the scenario without its
    irregularity (trains starting where they did), read from its table_none.csv."""
    sc = run["scenario"]
    data = yaml.safe_load(Path(run["path"]).read_text())
    del data["realisations"]
    data["tracks"][0].pop("irregularity")
    data["trains"][0]["start"] = f"{sc.traffic[0].start!r} m"
    data["bridge"], data["trains"][0]["train"] = str(sc.bridge.file), str(Path(run["path"]).parent.parent / "trains" / "test_two_cars.yaml")
    det_path = tmp_path / "level.yaml"
    det_path.write_text(yaml.safe_dump(data))
    assert cli.main(["sweep", str(det_path), "--quiet", "--workers", "1", "--out", str(tmp_path / "det")]) == 0
    det = {r["id"]: r for r in rows(tmp_path / "det" / "table_none.csv")}
    t7 = {r["kind"]: r for r in rows(run["out"] / "table7_probabilistic.csv")}
    real = rows(run["out"] / "realisations.csv")
    shares = [np.mean([r["tensile_contact [-]"] == "1" for r in real if r["speed [mph]"] == v]) for v in ("50", "70")]
    assert t7
    for kind, row in t7.items():
        fig = run["figures"][f"prob_impact_{kind}_FRA_class_4.png"]
        ax = fig.axes[0]
        lines = lines_by_label(ax)
        level = lines["deterministic, level track"]
        np.testing.assert_allclose(level.get_xdata(), [50.0, 70.0], rtol=1e-12)
        np.testing.assert_allclose(level.get_ydata(), [float(det[row["member"]][f"impact @ {v} [%]"]) for v in SPEEDS],
                                   rtol=1e-9)
        lim = float(row["arema_limit [%]"])
        assert list(lines[f"AREMA limit {lim:.1f} %"].get_ydata()) == [lim, lim]
        tests = [ln for label, ln in lines.items() if label.startswith("field test")]
        if kind == "bottom_chord":
            assert len(tests) == 1 and list(tests[0].get_ydata()) == [FIELD, FIELD] and tests[0].get_label() == f"field test max {FIELD:g} %"
        else:
            assert not tests
        p95 = lines["95th percentile"].get_ydata()
        marks = lines["contact went tensile (share of cases)"]
        want = [k for k in range(2) if shares[k] > 0]
        np.testing.assert_allclose(marks.get_xdata(), [(50.0, 70.0)[k] for k in want], rtol=1e-12)
        assert list(marks.get_ydata()) == [p95[k] for k in want]
        assert [t.get_text() for t in ax.texts] == [f"{100 * shares[k]:.3g} %" for k in want]


def test_the_convergence_plot_shades_the_interval_and_draws_the_tolerance(run):
    """Per kind (and for the nodes) the item with the widest main-side interval; its 95th percentile
    after n realisations, the order-statistic interval shaded only where both bounds exist (n >= 72),
    the lower bound alone before, and on the right the interval's width against the tolerance."""
    main, _ = samples_of(run)
    model, (msel, jsel) = run["model"], run["designated"]
    fig = run["figures"]["prob_convergence_FRA_class_4.png"]
    assert "(95% interval shaded)" not in fig.get_suptitle()
    panels = [a for a in fig.axes if a.get_ylabel() == "95th percentile [%]"]
    twins = [a for a in fig.axes if a.get_ylabel() == "interval width [points]"]
    kinds = report.kinds_of(model, msel)
    assert len(panels) == len(twins) == len(kinds) + 1
    for ax, tw in zip(panels, twins):
        m = re.fullmatch(r"(.+): (member|node) (\S+), (\d+) mph, none", ax.get_title())
        assert m, ax.get_title()
        label, what, iid, speed = m.groups()
        item = "member" if what == "member" else "joint"
        # the widest interval among the kind's designated members (or the joints), by hand
        if what == "member":
            cands = [model.member_ids[i] for i in msel if report.KIND_NAMES.get(model.member_kinds[i]) == label]
        else:
            cands = [model.joint_ids[j] for j in jsel]
        best = max(((interval(main[(k, item, c)])[2] - interval(main[(k, item, c)])[1], k, c) for k in range(2) for c in cands))
        assert (best[2], f"{SPEEDS[best[1]]}") == (iid, f"{speed} mph")
        x = main[(best[1], item, iid)]
        lines = lines_by_label(ax)
        n = np.asarray(lines["95th percentile"].get_xdata(), int)
        assert n[0] == 10 and n[-1] == K
        exp = np.array([interval(x[:c]) for c in n])
        np.testing.assert_allclose(lines["95th percentile"].get_ydata(), exp[:, 0], rtol=1e-12)
        early = n < 72
        low = lines["lower bound (no upper bound yet)"]
        assert list(low.get_xdata()) == list(n[early])
        np.testing.assert_allclose(low.get_ydata(), exp[early, 1], rtol=1e-12)
        assert len(ax.collections) == 1
        verts = np.vstack([p.vertices for p in ax.collections[0].get_paths()])
        assert verts[:, 0].min() == 72                       # no shading where the upper bound is out of reach
        for c, (_, lo, hi) in zip(n[~early], exp[~early]):
            assert np.any(np.all(np.isclose(verts, [c, lo], rtol=1e-12), axis=1)), c
            assert np.any(np.all(np.isclose(verts, [c, hi], rtol=1e-12), axis=1)), c
        tl = lines_by_label(tw)
        np.testing.assert_allclose(tl["interval width"].get_ydata(), exp[:, 2] - exp[:, 1], rtol=1e-12)
        assert list(tl[f"tolerance {TOL:g} points"].get_ydata()) == [TOL, TOL]
        assert tw.get_yscale() == "log"


def test_a_failed_level_track_run_leaves_the_report_whole(tmp_path, monkeypatch, capsys):
    """The level-track run comes after every realisation: if it fails, the report is written without
    the deterministic line, and a warning says so (the realisations are not lost)."""
    from bridge_sim.errors import SimulationError
    path = probabilistic_tree(tmp_path, count=3)

    def fails(*a, **k):
        raise SimulationError("diverged at step 7")
    monkeypatch.setattr(probreport, "level_track", fails)
    figures = {}
    save = plotting._save
    monkeypatch.setattr(plotting, "_save", lambda fig, p: figures.setdefault(Path(p).name, fig) and save(fig, p))
    capsys.readouterr()
    assert cli.main(["sweep", str(path), "--quiet", "--workers", "1", "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "warning: the level-track run failed, the band plots have no deterministic line: diverged at step 7" in err
    assert len(rows(tmp_path / "out" / "realisations.csv")) == 3 * 2
    assert {r["level_track_impact [%]"] for r in rows(tmp_path / "out" / "probabilistic_impact.csv")} == {""}
    bands = [f for name, f in figures.items() if name.startswith("prob_impact_")]
    assert bands and all("deterministic, level track" not in lines_by_label(f.axes[0]) for f in bands)
