"""Statistics of impact over track-irregularity realisations (pure numpy/scipy).

Samples are arrays (n, ...): n realisations along axis 0, any items (members, joints, speeds)
after it. Every statistic is computed per item over the realisations.

* Percentiles: the sample quantile (numpy's default, linear interpolation between order
  statistics) with a distribution-free confidence interval from order statistics: with B ~
  Binomial(n, p) the number of samples at or below the true p-quantile ξ_p,
  P(x_(l) ≤ ξ_p ≤ x_(u)) = F_B(u − 1) − F_B(l − 1) for any continuous distribution. The ranks l, u
  are the tightest with F_B(l − 1) ≤ α/2 and F_B(u − 1) ≥ 1 − α/2, so the coverage is at least the
  confidence asked. Where n is too small for a bound (e.g. the upper bound of the 95th percentile
  needs 0.95ⁿ ≤ α/2, n ≥ 72), that bound is NaN: unknown, never a number.
* Exceedance of a limit: k of n samples above it, p̂ = k/n with the Clopper–Pearson (exact)
  interval from the beta distribution.
* Convergence: the width of the 95th percentile's interval against a tolerance.

A sample that is NaN (an impact undefined for that item) makes that item's statistics NaN in
`summarise`; `summarise_defined` instead counts such samples apart ("undefined") and computes each
item's statistics over its defined samples only (its own n), so an undefined impact never enters a
percentile; the convergence rule uses the latter.
"""
import numpy as np
from scipy import stats

CONFIDENCE = 0.95
PERCENTILES = (50.0, 95.0, 99.0)


def order_ranks(n, p, confidence=CONFIDENCE):
    """1-based ranks (l, u) of the order statistics bounding the p-quantile (0 < p < 1) at
    `confidence`; l = 0 (no lower bound) or u = n + 1 (no upper bound) where n is too small.
    Also returns the exact coverage F_B(u − 1) − F_B(l − 1)."""
    if n < 1:
        raise ValueError("order_ranks needs at least one sample")
    alpha = 1.0 - confidence
    F = stats.binom.cdf(np.arange(n + 1), n, p)          # F[k] = P(B <= k)
    below = np.nonzero(F <= alpha / 2)[0]                # candidates for l - 1
    l = int(below[-1]) + 1 if below.size else 0
    above = np.nonzero(F >= 1.0 - alpha / 2)[0]          # candidates for u - 1
    u = int(above[0]) + 1
    u = n + 1 if u > n else u
    lo_cdf = F[l - 1] if l >= 1 else 0.0
    hi_cdf = F[u - 1] if u <= n else 1.0
    return l, u, float(hi_cdf - lo_cdf)


def _finite_columns(x):
    return np.all(np.isfinite(x), axis=0)


def percentile(samples, q, confidence=CONFIDENCE):
    """(estimate, lower, upper) of the q-th percentile (0 < q < 100) of each item, with the
    order-statistic interval; NaN where a bound is not reachable with n samples."""
    x = np.asarray(samples, float)
    n = x.shape[0]
    ok = _finite_columns(x)
    xs = np.sort(x, axis=0)
    est = np.quantile(x, q / 100.0, axis=0)
    l, u, _ = order_ranks(n, q / 100.0, confidence)
    nan = np.full(x.shape[1:], np.nan)
    lo = xs[l - 1] if l >= 1 else nan
    hi = xs[u - 1] if u <= n else nan
    return tuple(np.where(ok, v, np.nan) for v in (est, lo, hi))


def exceedance(samples, limit, confidence=CONFIDENCE):
    """(p̂, lower, upper, k): the fraction of samples above `limit` (broadcast against the items)
    and its Clopper–Pearson interval."""
    x = np.asarray(samples, float)
    n = x.shape[0]
    ok = _finite_columns(x) & np.isfinite(np.broadcast_to(limit, x.shape[1:]))
    k = np.sum(x > limit, axis=0)
    alpha = 1.0 - confidence
    with np.errstate(invalid="ignore", divide="ignore"):
        lo = np.where(k > 0, stats.beta.ppf(alpha / 2, k, n - k + 1), 0.0)
        hi = np.where(k < n, stats.beta.ppf(1 - alpha / 2, k + 1, n - k), 1.0)
    p = k / n
    return (np.where(ok, p, np.nan), np.where(ok, lo, np.nan), np.where(ok, hi, np.nan), np.where(ok, k, -1))


def summarise(samples, limit=None, confidence=CONFIDENCE, percentiles=PERCENTILES):
    """Per item: n, mean, std (ddof 1), each percentile with its interval, and the probability of
    exceeding `limit` (when given) with its interval. Returns a dict of arrays shaped as the items."""
    x = np.asarray(samples, float)
    n = x.shape[0]
    ok = _finite_columns(x)
    out = {"n": n,
           "mean": np.where(ok, x.mean(axis=0), np.nan),
           "std": np.where(ok, x.std(axis=0, ddof=1), np.nan) if n > 1 else np.full(x.shape[1:], np.nan)}
    for q in percentiles:
        out[f"p{q:g}"], out[f"p{q:g}_lo"], out[f"p{q:g}_hi"] = percentile(x, q, confidence)
    if limit is not None:
        out["exceed"], out["exceed_lo"], out["exceed_hi"], out["exceed_k"] = exceedance(x, limit, confidence)
    return out


def summarise_defined(samples, limit=None, confidence=CONFIDENCE, percentiles=PERCENTILES):
    """As `summarise`, each item over its defined (finite) samples only: "n" (per item) counts
    them, "undefined" the samples left out; NaN statistics where an item has no defined sample."""
    x = np.asarray(samples, float)
    shape = x.shape[1:]
    flat = x.reshape(x.shape[0], -1)
    ok = np.isfinite(flat)
    n_def = ok.sum(axis=0)
    lim = None if limit is None else np.broadcast_to(np.asarray(limit, float), shape).reshape(-1)
    out = {}
    for n in np.unique(n_def[n_def > 0]):
        cols = np.nonzero(n_def == n)[0]
        # column by column the defined values keep their order (the first n realisations stay first)
        sub = flat[:, cols].T[ok[:, cols].T].reshape(cols.size, n).T
        s = summarise(sub, None if lim is None else lim[cols], confidence, percentiles)
        for key, v in s.items():
            if key == "n":
                continue
            out.setdefault(key, np.full(flat.shape[1], -1 if key == "exceed_k" else np.nan))[cols] = v
    if not out:                       # nothing defined anywhere: the keys summarise gives, all NaN
        out = {k: np.full(flat.shape[1], np.nan) for k in summarise(np.zeros((2, 1)), 0.0 if limit is not None else None,
                                                                      confidence, percentiles) if k != "n"}
    out = {k: v.reshape(shape) for k, v in out.items()}
    out["n"], out["undefined"] = n_def.reshape(shape), (x.shape[0] - n_def).reshape(shape)
    return out


def ci_width(samples, q=95.0, confidence=CONFIDENCE):
    """Width of the q-th percentile's interval per item (NaN while a bound is unreachable)."""
    _, lo, hi = percentile(samples, q, confidence)
    return hi - lo


def converged(samples, tolerance, q=95.0, confidence=CONFIDENCE):
    """Whether every item's q-th-percentile interval is narrower than `tolerance` (same units as
    the samples), each over its defined samples (`summarise_defined`): an undefined sample (NaN)
    enters no percentile, an item undefined in every sample is ignored; an interval not yet
    bounded is not converged."""
    s = summarise_defined(samples, None, confidence, (q,))
    w = s[f"p{q:g}_hi"] - s[f"p{q:g}_lo"]
    relevant = s["n"] > 0
    return bool(np.all(w[relevant] < tolerance)) if relevant.any() else True


def convergence_path(samples, counts, q=95.0, confidence=CONFIDENCE):
    """Estimate and interval of the q-th percentile using the first n realisations, for each n in
    `counts`: arrays (len(counts), ...) of estimate, lower, upper."""
    x = np.asarray(samples, float)
    rows = [percentile(x[:n], q, confidence) for n in counts]
    return tuple(np.array([r[i] for r in rows]) for i in range(3))
