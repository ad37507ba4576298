"""Time-step limits: the stability of each integrator and of the partitioned exchange (R-447 §2.6, §6).

Every limit here is the largest dt for which the amplification matrix of the scheme *as coded*
(integrators, vehicles, coupling) has spectral radius ≤ 1 on a model problem, found by scanning dt
and bisecting to the first loss of stability. Nothing is tuned by hand.

* Central difference, one mode ω with damping ratio ζ (the half-step form of
  integrators.CentralDifference, damping on v_n ≈ v_{n-½} + dt/2 a_{n-1}): with Ω = ω dt, ξ = ζΩ
  and x = (d, dt·v_{n-½}, dt²·a_{n-1}) the step is x' = A x with

      A = [[1 − Ω², 1 − 2ξ, −ξ], [−Ω², 1 − 2ξ, −ξ], [−Ω², −2ξ, −ξ]].

  ζ = 0 gives Ω < 2 (dt < 2/ω_max); dampers lower it, to about 1/ζ for ζ ≫ 1 (dt < 2m/c: a 1 g
  sprung mass on a real damper needs dt below a microsecond).
* The partitioned exchange (coupling.BridgeComponent / vehicles.VehicleComponent): the vehicles see
  the bridge motion of step n extrapolated to n+1 (Taylor, 2nd order) and the bridge takes the
  resulting contact forces, so the wheel spring and damper are explicit between the two, even
  when each side is Newmark. The model problem, per group of wheels that load the same deck
  joints (every wheel on one rail within one panel length), is two masses:

      bridge point: m_b + Σ M_u  (driving-point mass 1/(wᵀM⁻¹w) of the deck under the wheel, the
                    unsprung masses riding on it), stiffness k_b = 1/(wᵀK⁻¹w);
      body point:   M = Σ k_y × min(m_i / k_y,i), m_i = 1/(g_i M_v⁻¹ g_iᵀ) (the body's mass seen at wheel i);
      between them: Σ k_y, Σ c_y.

  For symmetric positive definite M, K: 1/(wᵀ(M + βdt²K)⁻¹w) ≥ 1/(wᵀM⁻¹w) + βdt²/(wᵀK⁻¹w), so the
  real deck under a wheel is at least as heavy and stiff as the model's point over any step:
  the model is the conservative end. The deck joint taken is the one of largest compliance.
"""
import hashlib
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np

SAFETY = 0.8          # default dt = SAFETY × the stability limit of the exchange (when it governs)


# ---------------------------------------------------------------- generic: first loss of stability
def _first_unstable(radius, dt_lo, dt_hi, n_scan=64, iterations=60, tol=1e-9):
    """Largest dt in [dt_lo, dt_hi] below the first dt where radius(dt) > 1 + tol, for each of k
    model problems at once (radius: dt (..., k) -> spectral radii (..., k)). inf where none is unstable."""
    grid = np.geomspace(dt_lo, dt_hi, n_scan)
    k = np.asarray(radius(np.full(1, grid[0]))).size
    # the whole grid in one call (radius broadcasts): problem i at grid point g is entry (g, i)
    unstable = np.asarray(radius(np.repeat(grid[:, None], k, axis=1))) > 1 + tol
    found = unstable.any(axis=0)
    first = np.argmax(unstable, axis=0)                   # the first unstable grid point of each problem
    hi = np.where(found, grid[first], np.nan)
    lo = np.where(found, grid[np.maximum(first - 1, 0)], np.nan)
    if not found.any():
        return np.full(k, np.inf)
    lo_f, hi_f = lo[found], hi[found]
    for _ in range(iterations):
        mid = np.sqrt(lo_f * hi_f)
        full = np.full(k, grid[0])
        full[found] = mid
        r = np.asarray(radius(full))[found]
        bad = r > 1 + tol
        hi_f = np.where(bad, mid, hi_f)
        lo_f = np.where(bad, lo_f, mid)
    out = np.full(k, np.inf)
    out[found] = lo_f
    return out


def _radius(A):
    return np.abs(np.linalg.eigvals(A)).max(axis=-1)


# ---------------------------------------------------------------- central difference, one mode
def central_difference_matrix(Omega, zeta):
    """Amplification matrix (k, 3, 3) of integrators.CentralDifference on modes Ω = ω dt, ζ."""
    Omega, zeta = np.broadcast_arrays(np.asarray(Omega, float), np.asarray(zeta, float))
    W2, xi = Omega ** 2, zeta * Omega
    A = np.empty(Omega.shape + (3, 3))
    A[..., 0, :] = np.stack([1 - W2, 1 - 2 * xi, -xi], -1)
    A[..., 1, :] = np.stack([-W2, 1 - 2 * xi, -xi], -1)
    A[..., 2, :] = np.stack([-W2, -2 * xi, -xi], -1)
    return A


def central_difference_dt(omega, zeta):
    """Stability limit (s) of central difference for modes ω (rad/s) with damping ratios ζ:
    min over the modes. ζ = 0 gives 2/ω_max."""
    omega = np.atleast_1d(np.asarray(omega, float))
    zeta = np.broadcast_to(np.asarray(zeta, float), omega.shape)
    keep = omega > 0
    if not keep.any():
        return np.inf
    omega, zeta = omega[keep], zeta[keep]
    undamped = zeta <= 0
    out = np.where(undamped, 2.0 / omega, np.inf)
    if (~undamped).any():
        w, z = omega[~undamped], zeta[~undamped]
        out[~undamped] = _first_unstable(lambda dt: _radius(central_difference_matrix(w * dt, z)),
                                         1e-4 / w.max(), 2.0 / w.min())
    return float(out.min())


def modal_damping(M, K, C):
    """(ω (rad/s), ζ) of the undamped modes of (K, M), with ζ_i = φ_iᵀCφ_i / (2ω_i) (φ mass-normalised)."""
    import scipy.linalg as sla
    w2, phi = sla.eigh(K, M)
    omega = np.sqrt(np.maximum(w2, 0.0))
    cmod = np.einsum("ij,ik,kj->j", phi, C, phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(omega > 0, cmod / (2 * omega), 0.0)
    return omega, zeta


# ---------------------------------------------------------------- the partitioned exchange
@dataclass
class WheelGroup:
    """Model-problem parameters, one entry per group (see the module docstring)."""
    m_b: np.ndarray      # bridge point mass (with the riding unsprung masses), kg
    k_b: np.ndarray      # bridge point stiffness, N/m
    M: np.ndarray        # body point mass, kg
    k: np.ndarray        # spring, N/m
    c: np.ndarray        # damper, N s/m


def _amplification(step, k, size=6):
    """The matrix (..., k, size, size) of a linear step: its images of the unit states, column by column
    (the step's parameters, dt among them, broadcast against the k problems)."""
    cols = []
    for j in range(size):
        x = np.zeros((k, size))
        x[:, j] = 1.0
        cols.append(np.stack(np.broadcast_arrays(*step(*x.T)), -1))
    return np.stack(np.broadcast_arrays(*cols), -1)


def _partitioned_newmark_matrix(p, dt, beta=0.25, gamma=0.5):
    """Amplification matrix (k, 6, 6) of the partitioned Newmark step on state (d, v, a, z, ż, z̈),
    written exactly as vehicles._newmark_vehicles_step and coupling._newmark_bridge_step do it."""
    def step(d, v, a, z, zd, za):
        wp = d + dt * v + 0.5 * dt * dt * a                 # wheel motion predicted at n+1
        wdp = v + dt * a
        zt = z + dt * zd + (0.5 - beta) * dt * dt * za      # body predictors
        zdt = zd + (1 - gamma) * dt * za
        za1 = (p.k * (wp - zt) + p.c * (wdp - zdt)) / (p.M + gamma * dt * p.c + beta * dt * dt * p.k)
        z1, zd1 = zt + beta * dt * dt * za1, zdt + gamma * dt * za1
        F = p.k * (wp - z1) + p.c * (wdp - zd1)              # contact force sent (less M_u ẅ)
        dtl = d + dt * v + (0.5 - beta) * dt * dt * a       # bridge predictors
        vtl = v + (1 - gamma) * dt * a
        a1 = (-F - p.k_b * dtl) / (p.m_b + beta * dt * dt * p.k_b)
        return dtl + beta * dt * dt * a1, vtl + gamma * dt * a1, a1, z1, zd1, za1
    return _amplification(step, p.m_b.size)


def _partitioned_cd_matrix(p, dt):
    """Amplification matrix (k, 6, 6) of the partitioned (or monolithic) central-difference step on
    state (d, v_{n-½}, a_{n-1}, z, ż_{n-½}, z̈_{n-1}), forces of step n on both sides."""
    def step(d, vh, a, z, zh, za):
        wd, zd = vh + 0.5 * dt * a, zh + 0.5 * dt * za
        F = p.k * (d - z) + p.c * (wd - zd)
        za1 = F / p.M
        a1 = (-F - p.k_b * d) / p.m_b
        vh1, zh1 = vh + dt * a1, zh + dt * za1
        return d + dt * vh1, vh1, a1, z + dt * zh1, zh1, za1
    return _amplification(step, p.m_b.size)


def exchange_dt(groups, scheme):
    """Stability limit (s) of the wheel–bridge exchange for every group; inf where none applies."""
    if groups is None or groups.k.size == 0:
        return np.inf
    build = _partitioned_newmark_matrix if scheme == "newmark" else _partitioned_cd_matrix
    w_hi = np.sqrt((groups.k + groups.k_b) / groups.m_b + groups.k / groups.M)
    zeta_hi = groups.c / (2 * np.sqrt(groups.k * np.minimum(groups.m_b, groups.M)))
    ref = 1.0 / (w_hi * (1 + zeta_hi))
    # Partitioned Newmark with a soft spring is stable to very large dt: scan up to 1e4 × the period.
    lim = _first_unstable(lambda dt: _radius(build(groups, dt)), 1e-4 * ref.min(), 1e4 * ref.max())
    return float(np.min(lim))


def wheel_groups(model, fleet, layout):
    """The model problems of the partitioned exchange: one per rail, for the wheels within one panel
    length of each other there (the worst window), on the most compliant deck joint."""
    sprung = fleet.k > 0
    if not sprung.any():
        return None
    Jd = model.Jdeck                                       # (2 n_deck, n)
    cm = Jd @ np.linalg.solve(model.M, Jd.T)               # deck-joint mass compliance
    ck = Jd @ np.linalg.solve(model.K, Jd.T)               # deck-joint static compliance
    nd = Jd.shape[0] // 2
    panel = float(np.max(np.diff(model.deck_x)))
    # body point mass of each wheel
    m_pt = np.full(fleet.k.size, np.inf)
    for i in np.nonzero(sprung)[0]:
        v = fleet.vehicle[i]
        act = fleet.active[v]
        g = fleet.G[i][act]
        Minv = np.linalg.inv(fleet.M[v][np.ix_(act, act)])
        m_pt[i] = 1.0 / float(g @ Minv @ g)
    lam = (layout.lateral + model.plane_spacing / 2) / model.plane_spacing
    out = {f: [] for f in ("m_b", "k_b", "M", "k", "c")}
    for rail in np.unique(np.round(layout.lateral, 9)):
        on = sprung & (np.abs(layout.lateral - rail) < 1e-9)
        if not on.any():
            continue
        idx = np.nonzero(on)[0]
        x = layout.x_start[idx] * layout.direction[idx]
        order = np.argsort(x)
        idx, x = idx[order], x[order]
        best, j0 = None, 0
        for j1 in range(idx.size):                         # windows of one panel length
            while x[j1] - x[j0] > panel:
                j0 += 1
            sel = idx[j0:j1 + 1]
            ksum = fleet.k[sel].sum()
            if best is None or ksum > best[0]:
                best = (ksum, sel)
        sel = best[1]
        l = float(lam[sel[0]])
        w = np.zeros(2 * nd)
        comp_m = np.empty(nd)
        for kk in range(nd):
            w[:] = 0.0
            w[kk], w[kk + nd] = 1 - l, l
            comp_m[kk] = w @ cm @ w
        kk = int(np.argmax(comp_m))
        w[:] = 0.0
        w[kk], w[kk + nd] = 1 - l, l
        out["m_b"].append(1.0 / comp_m[kk] + fleet.Mu[sel].sum())
        out["k_b"].append(1.0 / (w @ ck @ w))
        out["k"].append(fleet.k[sel].sum())
        out["c"].append(fleet.c[sel].sum())
        out["M"].append(fleet.k[sel].sum() * np.min(m_pt[sel] / fleet.k[sel]))
    return WheelGroup(*(np.array(out[f], float) for f in ("m_b", "k_b", "M", "k", "c")))


@dataclass
class Limits:
    """The stability limits of one case set-up (s), each inf where it does not apply, and what governs."""
    bridge: float          # central difference on the bridge's own modes
    vehicles: float        # central difference on the vehicles' own modes (rigid ground)
    exchange: float        # the wheel–bridge exchange (both integrators)

    @property
    def dt(self):
        return min(self.bridge, self.vehicles, self.exchange)

    def governing(self):
        name, value = min((("the bridge's highest mode", self.bridge), ("the vehicles' own modes", self.vehicles),
                           ("the wheel-bridge exchange (vehicle springs and dampers on the deck)", self.exchange)),
                          key=lambda t: t[1])
        return name


_CACHE = OrderedDict()     # content key -> Limits, the last _CACHE_SIZE set-ups
_CACHE_SIZE = 32


def _content_key(model, fleet, layout, scheme, coupling):
    """A digest of everything limits() reads: the same arrays (by value) give the same key."""
    h = hashlib.blake2b(f"{scheme}|{coupling}|{float(model.plane_spacing)!r}".encode(), digest_size=20)
    for x in (model.M, model.K, model.C, model.Jdeck, model.deck_x, fleet.M, fleet.K, fleet.C, fleet.active,
              fleet.G, fleet.k, fleet.c, fleet.Mu, fleet.vehicle, layout.lateral, layout.x_start, layout.direction):
        a = np.ascontiguousarray(x)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.digest()


def limits(model, fleet, layout, scheme, coupling):
    """Stability limits for `scheme` ("newmark" | "central_difference") and `coupling`
    ("partitioned" | "monolithic"). Monolithic Newmark is unconditionally stable.
    Every set-up is scanned once: a repeat (the same matrices, fleet and layout by value, as every
    analysis.simulate of a sweep or a benchmark has) is answered from a small cache."""
    key = _content_key(model, fleet, layout, scheme, coupling)
    hit = _CACHE.get(key)
    if hit is None:
        hit = _CACHE[key] = _limits(model, fleet, layout, scheme, coupling)
        if len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return replace(hit)


def _limits(model, fleet, layout, scheme, coupling):
    inf = float("inf")
    if scheme == "newmark" and coupling == "monolithic":
        return Limits(inf, inf, inf)
    groups = wheel_groups(model, fleet, layout)
    exchange = exchange_dt(groups, scheme)
    if scheme == "newmark":
        return Limits(inf, inf, exchange)
    omega, zeta = modal_damping(model.M, model.K, model.C)
    bridge = central_difference_dt(omega, zeta)
    vehicles = inf
    for M, K, C, act in zip(fleet.M, fleet.K, fleet.C, fleet.active):
        if act.any() and np.any(K[np.ix_(act, act)] != 0):
            ix = np.ix_(act, act)
            w, z = modal_damping(M[ix], K[ix], C[ix])
            vehicles = min(vehicles, central_difference_dt(w, z))
    return Limits(bridge, vehicles, exchange)
