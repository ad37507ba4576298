"""Statistics of probabilistic impact (bridge_sim.probabilistic) against closed forms on synthetic
samples: order-statistic percentile intervals (their exact binomial coverage, the minimum sample
count for a bound, the asymptotic width), Clopper–Pearson exceedance intervals (scipy's binomtest as
the peer, and their exact coverage), and the convergence rule."""
import math

import numpy as np
import pytest
from scipy import stats

from bridge_sim import probabilistic as pb

TRIALS = 4000


def three_sigma(p, trials):
    return 3.0 * math.sqrt(p * (1.0 - p) / trials)


@pytest.mark.parametrize("n,p", [(50, 0.5), (200, 0.95), (200, 0.5), (1000, 0.99), (80, 0.95)])
def test_order_ranks_are_the_tightest_with_the_coverage_asked(n, p):
    l, u, cov = pb.order_ranks(n, p, 0.95)
    F = lambda k: stats.binom.cdf(k, n, p)                       # noqa: E731
    assert cov >= 0.95
    assert cov == pytest.approx((F(u - 1) if u <= n else 1.0) - (F(l - 1) if l >= 1 else 0.0), abs=1e-15)
    # one rank further in would break the condition that defines it
    if l >= 1:
        assert F(l - 1) <= 0.025 < F(l)
    if u <= n:
        assert F(u - 2) < 0.975 <= F(u - 1)


def test_percentile_interval_of_normal_samples_covers_at_the_exact_binomial_rate():
    """n = 200 normal samples, 4000 trials: the 95th percentile's interval contains the true
    quantile at the rate F_B(u-1) - F_B(l-1) (exact, distribution-free) within 3 sigma of the
    trial count; the 50th likewise."""
    rng = np.random.default_rng(11)
    n = 200
    x = rng.normal(3.0, 2.0, size=(n, TRIALS))
    for q in (50.0, 95.0):
        true = stats.norm.ppf(q / 100.0, 3.0, 2.0)
        _, lo, hi = pb.percentile(x, q)
        hit = np.mean((lo <= true) & (true <= hi))
        exact = pb.order_ranks(n, q / 100.0)[2]
        assert abs(hit - exact) < three_sigma(exact, TRIALS), (q, hit, exact)
        assert exact >= 0.95


def test_percentile_estimate_and_interval_width_follow_the_asymptotic_normal_law():
    """For N(0, 1) the sample p-quantile has s.e. sqrt(p(1-p)/n) / phi(z_p); the interval's width is
    about 2 z_0.975 times that. n = 4000, 300 trials: mean estimate within 3 s.e. of the mean of
    the true quantile; mean width within 3 %."""
    rng = np.random.default_rng(5)
    n, trials, p = 4000, 300, 0.95
    x = rng.standard_normal((n, trials))
    est, lo, hi = pb.percentile(x, 95.0)
    z = stats.norm.ppf(p)
    se = math.sqrt(p * (1 - p) / n) / stats.norm.pdf(z)
    assert abs(est.mean() - z) < 3 * se / math.sqrt(trials)
    assert est.std() == pytest.approx(se, rel=0.15)
    width = 2 * stats.norm.ppf(0.975) * se
    assert np.mean(hi - lo) == pytest.approx(width, rel=0.03)


def test_a_bound_needs_enough_samples_and_is_nan_before():
    """The upper bound of the 95th percentile needs 0.95^n <= 0.025, n >= ln 0.025 / ln 0.95 = 71.9;
    the 99th's needs n >= 367.0."""
    rng = np.random.default_rng(2)
    for q, n_min in ((95.0, math.ceil(math.log(0.025) / math.log(0.95))),
                     (99.0, math.ceil(math.log(0.025) / math.log(0.99)))):
        assert n_min in (72, 368)
        _, lo, hi = pb.percentile(rng.standard_normal((n_min - 1, 3)), q)
        assert np.all(np.isnan(hi)) and np.all(np.isfinite(lo))
        _, lo, hi = pb.percentile(rng.standard_normal((n_min, 3)), q)
        assert np.all(np.isfinite(hi)) and np.all(lo < hi)


def test_exceedance_matches_scipy_binomtest_exact_interval():
    rng = np.random.default_rng(3)
    n = 200
    x = rng.standard_normal((n, 5))
    limits = np.array([-10.0, 0.0, 1.0, 2.0, 10.0])        # k = n, ~n/2, ..., 0
    p, lo, hi, k = pb.exceedance(x, limits)
    for j in range(5):
        kk = int(np.sum(x[:, j] > limits[j]))
        assert k[j] == kk and p[j] == kk / n
        ci = stats.binomtest(kk, n).proportion_ci(0.95, method="exact")
        assert lo[j] == pytest.approx(ci.low, abs=1e-12) and hi[j] == pytest.approx(ci.high, abs=1e-12)
    assert k[0] == n and hi[0] == 1.0 and k[4] == 0 and lo[4] == 0.0


def test_exceedance_interval_covers_at_its_exact_binomial_rate():
    """P(X > z_0.9) = 0.1 for X ~ N(0, 1); n = 200, 4000 trials: the Clopper-Pearson interval holds
    0.1 at the rate sum_k pmf(k) [lo(k) <= 0.1 <= hi(k)] (exact, >= 0.95) within 3 sigma."""
    rng = np.random.default_rng(7)
    n, p_true = 200, 0.1
    x = rng.standard_normal((n, TRIALS))
    _, lo, hi, _ = pb.exceedance(x, stats.norm.ppf(1 - p_true))
    hit = np.mean((lo <= p_true) & (p_true <= hi))
    ks = np.arange(n + 1)
    _, klo, khi, _ = pb.exceedance((ks[None, :] > np.arange(n)[:, None]).astype(float) * 2 - 1, 0.0)   # k of n above 0
    exact = float(np.sum(stats.binom.pmf(ks, n, p_true) * ((klo <= p_true) & (p_true <= khi))))
    assert exact >= 0.95
    assert abs(hit - exact) < three_sigma(exact, TRIALS), (hit, exact)


def test_summarise_and_undefined_items():
    rng = np.random.default_rng(9)
    x = rng.normal(10.0, 3.0, (500, 3))
    x[:, 2] = np.nan                                          # an impact that is undefined
    x[7, 1] = np.nan                                          # one undefined sample spoils the item
    s = pb.summarise(x, limit=np.array([15.0, 15.0, 15.0]))
    assert s["n"] == 500
    assert s["mean"][0] == pytest.approx(x[:, 0].mean()) and s["std"][0] == pytest.approx(x[:, 0].std(ddof=1))
    assert s["p50"][0] == pytest.approx(np.median(x[:, 0]))
    assert s["p99_lo"][0] < s["p99"][0] < s["p99_hi"][0]
    assert s["exceed"][0] == np.mean(x[:, 0] > 15.0)
    for key in ("mean", "std", "p95", "p95_lo", "p95_hi", "exceed"):
        assert np.isnan(s[key][1]) and np.isnan(s[key][2])


def test_converged_compares_the_95th_percentile_interval_with_the_tolerance():
    rng = np.random.default_rng(4)
    x = rng.normal(0.0, 1.0, (400, 2))
    w = pb.ci_width(x)
    assert pb.converged(x, w.max() * 1.0001) and not pb.converged(x, w.max() * 0.9999)
    assert not pb.converged(x[:60], 1e9)                     # 60 < 72: no upper bound yet
    y = np.column_stack([x, np.full(400, np.nan)])           # an item undefined throughout is ignored
    assert pb.converged(y, w.max() * 1.0001)


def test_convergence_path_uses_the_first_n_realisations():
    rng = np.random.default_rng(8)
    x = rng.standard_normal((300, 2))
    est, lo, hi = pb.convergence_path(x, [100, 200, 300])
    assert est.shape == (3, 2)
    assert np.array_equal(est[1], np.quantile(x[:200], 0.95, axis=0))
    assert np.all(hi - lo > 0) and (hi - lo)[2].mean() < (hi - lo)[0].mean()


def test_the_report_states_the_widest_95th_percentile_interval_the_convergence_rule_checks():
    """probreport.widest_interval: the widest interval [x(l), x(u)] over the designated members and
    joints and every speed, from the order statistics by hand; an item outside the designation is
    not checked; with fewer than 72 realisations the upper bound is out of reach (inf), and the
    status line says so."""
    from types import SimpleNamespace

    from bridge_sim import montecarlo, probreport

    rng = np.random.default_rng(3)
    K, n_sp = 100, 3
    member = rng.normal(20.0, 5.0, (K, 1, n_sp, 3)) * np.array([1.0, 2.0, 3.0])   # member 2 the widest, if designated
    joint = rng.normal(10.0, 1.0, (K, 1, n_sp, 1))
    samples = montecarlo.Samples(["FRA class 4"], ["none"], [10.0, 20.0, 30.0], ["a", "b", "c"],
                                 {0: member}, {0: joint}, {0: np.ones((K, 1, n_sp), bool)}, {0: np.arange(K)}, {},
                                 main={0: member})
    model = SimpleNamespace(member_ids=["1", "2", "3"], joint_ids=["J"])
    l, u, _ = pb.order_ranks(K, 0.95)

    def width(x):
        x = np.sort(x)
        return x[u - 1] - x[l - 1]

    for selected, want in ((([0, 1], [0]), max((width(member[:, 0, k, i]), (k, i)) for k in range(n_sp) for i in (0, 1))),
                           (([0, 1, 2], [0]), max((width(member[:, 0, k, i]), (k, i)) for k in range(n_sp) for i in (0, 1, 2)))):
        st = probreport.Stats(samples, 0, np.full(3, 24.7), 0.95)
        w, what, k = probreport.widest_interval(st, model, selected)
        assert w == pytest.approx(want[0], rel=1e-12) and what == f"member {want[1][1] + 1}" and k == want[1][0]
    spec = montecarlo.RealisationSpec(K, 447, tolerance=0.5, round=50)
    text = probreport._status(spec, {0: (K, False)}, 0, (w, what, k), lambda k: f"{10 * (k + 1)} mph")
    assert text.startswith("100 of at most 100 realisations") and "(not converged)" in text
    assert f"the widest, {what} at {10 * (k + 1)} mph, is {probreport.fmt(w)} points wide" in text
    few = _first(samples, 60)
    st = probreport.Stats(few, 0, np.full(3, 24.7), 0.95)
    assert probreport.widest_interval(st, model, ([0], []))[0] == np.inf
    assert "has no upper bound yet" in probreport._status(spec, {0: (60, False)}, 0,
                                                          probreport.widest_interval(st, model, ([0], [])))


def _first(samples, K):
    """The first K realisations of samples."""
    import dataclasses
    return dataclasses.replace(samples, member={0: samples.member[0][:K]}, joint={0: samples.joint[0][:K]},
                               ok={0: samples.ok[0][:K]}, main={0: samples.main[0][:K]})


# ---------------------------------------------------------------- the stopping rule: main side, undefined apart
def _samples(main, reversal, joint_main, template=None):
    """Samples of one model, one initial condition: the governing impact is the larger of the main
    and the reversal side's (§5), as montecarlo.gather makes it."""
    from bridge_sim import montecarlo
    K, n_sp, _ = main.shape
    gov = np.fmax(main, reversal)
    add = lambda a: a[:, None]                                             # noqa: E731
    return montecarlo.Samples(["FRA class 4"], ["none"], [10.0 * (k + 1) for k in range(n_sp)], [f"{k}" for k in range(n_sp)],
                              {0: add(gov)}, {0: add(joint_main)}, {0: np.ones((K, 1, n_sp), bool)}, {0: np.arange(K)}, {},
                              template, main={0: add(main)}, main_joint={0: add(joint_main)}, reversal={0: add(reversal)},
                              tensile={0: np.zeros((K, 1, n_sp), np.int8)})


def _width_by_hand(x, n):
    """Width of the 95th percentile's 95 % interval over the first n of x: x(u) - x(l), order statistics."""
    l, u, _ = pb.order_ranks(n, 0.95)
    x = np.sort(x[:n])
    return x[u - 1] - x[l - 1]


def test_the_stopping_rule_checks_the_main_side_of_the_designated_items_only():
    """Members 0 and 1 designated: member 1 has a reversal side 40 times as wide as its main side,
    member 2 (not designated) is wider still. The rule stops as soon as the main sides' widest
    interval, by hand, is below the tolerance; the governing impact (reversal included) would not."""
    from bridge_sim import montecarlo
    from types import SimpleNamespace
    rng = np.random.default_rng(20)
    K, n_sp = 200, 2
    main = rng.normal(20.0, 1.0, (K, n_sp, 3))
    reversal = np.full((K, n_sp, 3), np.nan)
    reversal[:, :, 1] = rng.normal(20.0, 40.0, (K, n_sp))                # a diagonal's small static value
    main[:, :, 2] = rng.normal(20.0, 80.0, (K, n_sp))                    # wide, but not designated
    joint = rng.normal(10.0, 0.5, (K, n_sp, 1))
    s = _samples(main, reversal, joint)
    msel, jsel = [0, 1], [0]
    w = {n: max(max(_width_by_hand(main[:, k, i], n) for k in range(n_sp) for i in msel),
                max(_width_by_hand(joint[:, k, 0], n) for k in range(n_sp))) for n in (100, 150, 200)}
    w_gov = {n: max(_width_by_hand(np.fmax(main, reversal)[:, k, i], n) for k in range(n_sp) for i in msel) for n in w}
    assert w_gov[200] > 5 * w[100]
    tol = 1.0001 * w[100]
    assert montecarlo.converged(s, 0, msel, jsel, tol, 0.95)
    assert not montecarlo.converged(s, 0, msel, jsel, 0.9999 * w[200], 0.95)
    assert not montecarlo.converged(s, 0, [0, 1, 2], jsel, tol, 0.95)      # designating member 2 brings it in
    spec = montecarlo.RealisationSpec(K, 447, tolerance=tol, round=50)
    sc = SimpleNamespace(realisations=spec)
    assert montecarlo.stop_count(sc, s, 0, msel, jsel) == (100, True)      # 50 < 72: no upper bound after one round
    spec.tolerance = 0.5 * min(w.values())
    assert montecarlo.stop_count(sc, s, 0, msel, jsel) == (200, False)
    # the report names both: the rule's widest interval, and the reversal side's beside it
    from bridge_sim import probreport
    st = probreport.Stats(s, 0, np.full(3, 24.7), 0.95)
    model = SimpleNamespace(member_ids=["1", "2", "3"], joint_ids=["J"])
    want = max((_width_by_hand(main[:, k, i], K), k, i) for k in range(n_sp) for i in msel)
    jwant = max((_width_by_hand(joint[:, k, 0], K), k) for k in range(n_sp))
    got = probreport.widest_interval(st, model, (msel, jsel))
    assert jwant[0] < want[0]                                             # the joint's spread is half the members'
    assert got[0] == pytest.approx(want[0], rel=1e-12) and got[1:] == (f"member {want[2] + 1}", want[1])
    rwant = max((_width_by_hand(reversal[:, k, 1], K), k) for k in range(n_sp))
    w_rev, what, k = probreport.widest_interval(st, model, (msel, jsel), "reversal")
    assert w_rev == pytest.approx(rwant[0], rel=1e-12) and (what, k) == ("member 2", rwant[1])
    text = probreport._status(spec, {0: (K, False)}, 0, got, lambda k: f"{10 * (k + 1)} mph", (w_rev, what, k))
    assert f"reported, not in the rule) the widest, member 2 at {10 * (k + 1)} mph, is {probreport.fmt(w_rev)} points wide" in text


def test_undefined_impacts_are_counted_apart_and_enter_no_percentile():
    """Member 2 carries no static load (undefined in every realisation); member 1's impact is
    undefined in 3 realisations. The 95th percentile and its interval are those of member 1's 197
    defined samples by hand (ranks for n = 197); member 2 is left out of the rule; the report counts
    both apart and says why."""
    from types import SimpleNamespace

    from bridge_sim import montecarlo, probreport
    rng = np.random.default_rng(21)
    K = 200
    main = rng.normal(20.0, 2.0, (K, 1, 3))
    main[:, :, 2] = np.nan
    main[[4, 50, 199], 0, 1] = np.nan
    reversal = np.full_like(main, np.nan)
    joint = rng.normal(10.0, 0.5, (K, 1, 1))
    template = SimpleNamespace(static={"member_max": np.array([100.0, 90.0, 0.2]), "member_min": np.zeros(3),
                                       "joint_max": np.array([0.01]), "joint_min": np.zeros(1)},
                               member_kinds=["bottom_chord"] * 3)
    s = _samples(main, reversal, joint, template)
    x = main[:, 0, 1]
    x = x[np.isfinite(x)]
    assert x.size == 197
    est, lo, hi = pb.percentile(x[:, None], 95.0)
    l, u, _ = pb.order_ranks(197, 0.95)
    assert (lo[0], hi[0]) == (np.sort(x)[l - 1], np.sort(x)[u - 1])
    summary = pb.summarise_defined(main[:, 0, :])
    assert list(summary["n"]) == [200, 197, 0] and list(summary["undefined"]) == [0, 3, 200]
    assert (summary["p95"][1], summary["p95_lo"][1], summary["p95_hi"][1]) == (est[0], lo[0], hi[0])
    assert summary["mean"][1] == pytest.approx(x.mean(), rel=1e-14) and np.isnan(summary["p95"][2])
    w = max(hi[0] - lo[0], _width_by_hand(main[:, 0, 0], K), _width_by_hand(joint[:, 0, 0], K))
    assert montecarlo.converged(s, 0, [0, 1, 2], [0], 1.0001 * w, 0.95)
    assert not montecarlo.converged(s, 0, [0, 1, 2], [0], 0.9999 * w, 0.95)
    st = probreport.Stats(s, 0, np.full(3, 24.7), 0.95)
    model = SimpleNamespace(member_ids=["1", "2", "3"], joint_ids=["J"])
    lines = probreport.undefined_items(st, model, ([0, 1, 2], [0]), template)
    assert lines == ["member 2 in 3 of 200 cases",
                     "member 3 in 200 of 200 cases (static below 1 % of the largest static of its kind 'bottom_chord')"]
    spec = montecarlo.RealisationSpec(K, 447, tolerance=0.5, round=50)
    text = probreport._status(spec, {0: (K, False)}, 0, probreport.widest_interval(st, model, ([0, 1, 2], [0])),
                              undefined=lines)
    assert text.endswith("; undefined impacts (counted apart, in no percentile): " + ", ".join(lines))
