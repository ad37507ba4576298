"""Time integrators for linear systems M a + C v + K d = f with constant matrices, batched over
S cases: states (S, n), matrices (n, n).

* Newmark average acceleration (γ = 1/2, β = 1/4), the default: unconditionally stable, 2nd order.
* Central difference, the report's (§6): explicit, 2nd order, stable for dt < 2/ω_max.

Both accept a small, changing extra mass Md (S, m, m) on m of the DOFs (`moving_dofs`): the
unsprung wheel masses riding the deck joints (R-447 eqs. 5 and 8). It is solved for by the
Woodbury identity around the constant matrix, (B + Jᵀ Md J)⁻¹ r = y − P Md z with y = B⁻¹ r,
P = B⁻¹ Jᵀ, (I + Q Md) z = J y, Q = J P — so no matrix is refactored during a run.
The steps are compiled (numba): they are the hot path of every run.
"""
import numpy as np
from numba import njit


@njit(cache=True)
def rowdot_into(x, BT, out):
    """out = x @ BT for states x (S, n), BT (n, m), each row on its own and each element summed over
    k in ascending order, one multiply and one add per term (no FMA, no reassociation).
    BLAS sums in an order that depends on how many rows it is given, so a case would not get the
    same bits alone and in a batch; this loop gives every row the same bits whatever S is. Four
    terms are added per pass over out[s] (the same order, a quarter of the loads and stores)."""
    S, n = x.shape
    m = BT.shape[1]
    n4 = n - n % 4
    for s in range(S):
        for j in range(m):
            out[s, j] = 0.0
        for k in range(0, n4, 4):
            x0, x1, x2, x3 = x[s, k], x[s, k + 1], x[s, k + 2], x[s, k + 3]
            for j in range(m):
                out[s, j] = (((out[s, j] + x0 * BT[k, j]) + x1 * BT[k + 1, j]) + x2 * BT[k + 2, j]) + x3 * BT[k + 3, j]
        for k in range(n4, n):
            xk = x[s, k]
            for j in range(m):
                out[s, j] += xk * BT[k, j]


@njit(cache=True)
def sparse_rowdot_into(x, rows, vals, out):
    """out = x @ BT for BT given by its nonzeros column by column, padded to the same count K
    (ELLPACK, stored (K, m): column j's row indices rows[:, j] ascending, values vals[:, j], zeros
    after its own): rowdot_into's sums, term by term in the same order, without most of the zero
    terms. Its bits are rowdot_into's for finite x: a sum started at +0 never becomes −0, so the
    ±0 products of zero entries change nothing."""
    S = x.shape[0]
    K, m = rows.shape
    for s in range(S):
        for j in range(m):
            out[s, j] = 0.0
        for q in range(K):
            for j in range(m):
                out[s, j] += x[s, rows[q, j]] * vals[q, j]


def ellpack(BT):
    """(rows, vals), each (K, m), of BT's (n, m) nonzeros column by column for sparse_rowdot_into,
    K the most nonzeros of any column; None when BT is too dense for it to pay (K > n / 4)."""
    nz = BT != 0
    counts = nz.sum(axis=0)
    K = max(int(counts.max(initial=0)), 1)
    if K > BT.shape[0] // 4:
        return None
    rows = np.zeros((K, BT.shape[1]), np.int64)
    vals = np.zeros((K, BT.shape[1]))
    for j in range(BT.shape[1]):
        r = np.flatnonzero(nz[:, j])
        rows[:r.size, j], vals[:r.size, j] = r, BT[r, j]
        rows[r.size:, j] = r[-1] if r.size else 0          # padding: a zero term on a row already read
    return rows, vals


def rowdot(x, BT):
    """x @ BT, row by row (rowdot_into), for states x (S, n) or (n,)."""
    if x.ndim == 2 and x.dtype == np.float64 and x.flags.c_contiguous and BT.flags.c_contiguous:
        out = np.empty((x.shape[0], BT.shape[1]))         # the hot path: no conversions
        rowdot_into(x, BT, out)
        return out
    x = np.asarray(x, float)
    x2 = np.ascontiguousarray(x.reshape(-1, x.shape[-1]) if x.ndim != 2 else x)
    out = np.empty((x2.shape[0], BT.shape[1]))
    rowdot_into(x2, np.ascontiguousarray(BT, float), out)
    return out.reshape(x.shape[:-1] + (BT.shape[1],))


def matvec(A, x):
    """A x for a matrix (n, n) and states (S, n)."""
    return rowdot(x, np.ascontiguousarray(A.T))


@njit(cache=True)
def _solve_small(A, r, x):
    """x = A⁻¹ r by Gaussian elimination with partial pivoting (A is overwritten)."""
    m = r.size
    for k in range(m):
        p = k
        for i in range(k + 1, m):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if p != k:
            for j in range(m):
                t = A[k, j]; A[k, j] = A[p, j]; A[p, j] = t
            t = r[k]; r[k] = r[p]; r[p] = t
        inv = 1.0 / A[k, k]
        for i in range(k + 1, m):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k, m):
                    A[i, j] -= f * A[k, j]
                r[i] -= f * r[k]
    for i in range(m - 1, -1, -1):
        acc = r[i]
        for j in range(i + 1, m):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]


@njit(cache=True)
def woodbury_correct(y, PT, Q, Md, dofs):
    """y[s] <- y[s] − P Md[s] z, (I + Q Md[s]) z = J y[s]: the riding-mass correction, over the
    deck joints that carry mass at this step and are free. PT = Pᵀ (m, n). This runs every step:
    the active blocks are gathered into small dense arrays and Md's zeros are skipped."""
    S, n = y.shape
    m = dofs.size
    act = np.empty(m, np.int64)
    A = np.empty((m, m))
    Qa = np.empty((m, m))
    Ma = np.empty((m, m))
    u = np.empty(m)
    z = np.empty(m)
    for s in range(S):
        Ms = Md[s]
        k = 0
        for j in range(m):
            if Ms[j, j] != 0.0 and dofs[j] >= 0:
                act[k] = j
                k += 1
        if k == 0:
            continue
        for a in range(k):
            for b in range(k):
                Qa[a, b] = Q[act[a], act[b]]
                Ma[a, b] = Ms[act[a], act[b]]
                A[a, b] = 1.0 if a == b else 0.0
        for c in range(k):                       # A = I + Qa Ma, over Ma's nonzeros only
            for b in range(k):
                mcb = Ma[c, b]
                if mcb != 0.0:
                    for a in range(k):
                        A[a, b] += Qa[a, c] * mcb
        for a in range(k):
            u[a] = y[s, dofs[act[a]]]
        _solve_small(A[:k, :k], u[:k], z[:k])
        for a in range(k):
            wa = 0.0
            for b in range(k):
                wa += Ma[a, b] * z[b]
            if wa != 0.0:
                row = PT[act[a]]
                for i in range(n):
                    y[s, i] -= row[i] * wa


@njit(cache=True)
def newmark_predict(d, v, a, dt, beta, gamma):
    """Newmark's predictors, in place on states (S, n): d̃ = d + dt v + (½ − β) dt² a, ṽ = v + (1 − γ) dt a."""
    S, n = d.shape
    for s in range(S):
        for i in range(n):
            d[s, i] += dt * v[s, i] + (0.5 - beta) * dt * dt * a[s, i]
            v[s, i] += (1.0 - gamma) * dt * a[s, i]


@njit(cache=True)
def newmark_correct(d, v, a, a_new, dt, beta, gamma):
    """Newmark's correctors, in place: a = a_{n+1}, d = d̃ + β dt² a, v = ṽ + γ dt a."""
    S, n = d.shape
    for s in range(S):
        for i in range(n):
            x = a_new[s, i]
            a[s, i] = x
            d[s, i] += beta * dt * dt * x
            v[s, i] += gamma * dt * x


def central_difference_advance(d, vh, a, dt):
    """The central-difference (leapfrog) update with the acceleration a_n, in place on d and vh:
    v_{n+1/2} = v_{n-1/2} + dt a_n, d_{n+1} = d_n + dt v_{n+1/2}."""
    vh += dt * a
    d += dt * vh


def _solve_moving(BinvT, r, PT, Q, Md, dofs, has_md):
    """(B + Jᵀ Md J)⁻¹ r for states r (S, n); J selects `dofs` (−1 = a fixed joint)."""
    y = rowdot(r, BinvT)
    if has_md:
        woodbury_correct(y, PT, Q, Md, dofs)
    return y


class _Scheme:
    def __init__(self, M, C, K, dt, moving_dofs=None):
        self.M, self.C, self.K, self.dt = (np.ascontiguousarray(M, float), np.ascontiguousarray(C, float),
                                           np.ascontiguousarray(K, float), dt)
        self.has_c = bool(np.any(self.C != 0))
        self.Minv = np.linalg.inv(self.M)
        self.dofs = np.asarray(moving_dofs if moving_dofs is not None else [], np.int64)
        self._md_zero = np.zeros((1, self.dofs.size, self.dofs.size))

    def _woodbury(self, Binv):
        """Pᵀ = (B⁻¹ Jᵀ)ᵀ and Q = J B⁻¹ Jᵀ for the unit-row selector J of `dofs`."""
        n, m = Binv.shape[0], self.dofs.size
        P = np.zeros((n, m))
        ok = self.dofs >= 0
        P[:, ok] = Binv[:, self.dofs[ok]]
        Q = np.zeros((m, m))
        Q[np.ix_(ok, ok)] = Binv[np.ix_(self.dofs[ok], self.dofs[ok])]
        return np.ascontiguousarray(P.T), np.ascontiguousarray(Q)

    def _md(self, Md):
        return (self._md_zero, False) if Md is None else (np.ascontiguousarray(Md), True)

    def solve_mass(self, r, Md=None):
        md, has = self._md(Md)
        return _solve_moving(self.MinvT, r, self._Pm, self._Qm, md, self.dofs, has)

    def _transposes(self):
        self.CT, self.KT, self.MinvT = self.C.T.copy(), self.K.T.copy(), self.Minv.T.copy()


class Newmark(_Scheme):
    name = "newmark"
    explicit = False

    def __init__(self, M, C, K, dt, gamma=0.5, beta=0.25, moving_dofs=None):
        super().__init__(M, C, K, dt, moving_dofs)
        self.gamma, self.beta = gamma, beta
        self.Ainv = np.linalg.inv(self.M + gamma * dt * self.C + beta * dt * dt * self.K)
        self.AinvT = self.Ainv.T.copy()
        self._transposes()
        self._Pm, self._Qm = self._woodbury(self.Minv)
        self._Pa, self._Qa = self._woodbury(self.Ainv)

    @property
    def moving_mass_terms(self):
        """(Pᵀ, Q) of the Woodbury correction around A = M + γdtC + βdt²K, for :func:`woodbury_correct`."""
        return self._Pa, self._Qa

    def start(self, d, v, f, Md=None):
        """Initial state; the acceleration follows from equilibrium at t = 0."""
        a = self.solve_mass(f - matvec(self.C, v) - matvec(self.K, d), Md)
        return [np.array(d, float), np.array(v, float), a]

    def step(self, state, f_next, Md=None):
        """Advance from n to n+1 with the load at n+1 (acceleration form); Md: moving mass at n+1."""
        d, v, a = state
        newmark_predict(d, v, a, self.dt, self.beta, self.gamma)
        r = f_next - rowdot(d, self.KT)
        if self.has_c:
            r -= rowdot(v, self.CT)
        md, has = self._md(Md)
        newmark_correct(d, v, a, _solve_moving(self.AinvT, r, self._Pa, self._Qa, md, self.dofs, has),
                        self.dt, self.beta, self.gamma)
        return state

    @staticmethod
    def kinematics(state):
        return state[0], state[1], state[2]

    def reset_acceleration(self, state, f, mask=None, Md=None):
        a = self.solve_mass(f - matvec(self.C, state[1]) - matvec(self.K, state[0]), Md)
        state[2] = a if mask is None else np.where(mask, a, state[2])


class CentralDifference(_Scheme):
    """Half-step (leapfrog) form: state (d_n, v_{n-1/2}, a_{n-1}); damping uses v_n ≈ v_{n-1/2} + dt/2 a_{n-1}."""
    name = "central_difference"
    explicit = True

    def __init__(self, M, C, K, dt, moving_dofs=None):
        super().__init__(M, C, K, dt, moving_dofs)
        self._transposes()
        self._Pm, self._Qm = self._woodbury(self.Minv)

    @staticmethod
    def critical_dt(omega_max):
        return 2.0 / omega_max

    def start(self, d, v, f, Md=None):
        a = self.solve_mass(f - matvec(self.C, v) - matvec(self.K, d), Md)
        return [np.array(d, float), np.array(v, float) - 0.5 * self.dt * a, a]

    def step(self, state, f_now, Md=None):
        """Advance from n to n+1 with the load at n; Md: moving mass at n."""
        d, vh, a = state
        dt = self.dt
        r = f_now - rowdot(d, self.KT)
        if self.has_c:
            r -= rowdot(vh + 0.5 * dt * a, self.CT)             # v_n ≈ v_{n-1/2} + dt/2 a_{n-1}
        md, has = self._md(Md)
        a[:] = _solve_moving(self.MinvT, r, self._Pm, self._Qm, md, self.dofs, has)
        central_difference_advance(d, vh, a, dt)
        return state

    def kinematics(self, state):
        """(d_n, v_n estimate, a_{n-1}): what is known at step n before its forces are applied."""
        return state[0], state[1] + 0.5 * self.dt * state[2], state[2]

    def reset_acceleration(self, state, f, mask=None, Md=None):
        """After an imposed jump in d (initial conditions on entry): restart from the new d."""
        v = state[1] + 0.5 * self.dt * state[2]
        a = self.solve_mass(f - matvec(self.C, v) - matvec(self.K, state[0]), Md)
        vh = v - 0.5 * self.dt * a
        if mask is None:
            state[1], state[2] = vh, a
        else:
            state[1], state[2] = np.where(mask, vh, state[1]), np.where(mask, a, state[2])


def make(name, M, C, K, dt, moving_dofs=None):
    cls = Newmark if name == "newmark" else CentralDifference
    return cls(M, C, K, dt, moving_dofs=moving_dofs)
