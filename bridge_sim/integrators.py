"""Time integrators for linear systems M a + C v + K d = f with constant matrices, batched.

Matrices may be (n, n) with states (S, n), or a stack (V, k, k) with states (S, V, k).

* Newmark average acceleration (γ = 1/2, β = 1/4), the default: unconditionally stable, 2nd order.
* Central difference, the report's (§6): explicit, 2nd order, stable for dt < 2/ω_max.
"""
import numpy as np
from numba import njit


def matvec(A, x):
    """A x for a matrix (n, n) and states (S, n), or a stack (S, m, m) and (S, m)."""
    if A.ndim == 2:
        return x @ A.T
    return np.matmul(A, x[..., None])[..., 0]


def _inv(A):
    return np.linalg.inv(A)


@njit(cache=True)
def solve_small(A, b):
    """Batched Gaussian elimination with partial pivoting for small systems: A (S, m, m), b (S, m)."""
    S, m, _ = A.shape
    x = np.empty((S, m))
    for s in range(S):
        M = A[s].copy()
        r = b[s].copy()
        for k in range(m):
            p = k + np.argmax(np.abs(M[k:, k]))
            if p != k:
                for j in range(m):
                    M[k, j], M[p, j] = M[p, j], M[k, j]
                r[k], r[p] = r[p], r[k]
            inv = 1.0 / M[k, k]
            for i in range(k + 1, m):
                f = M[i, k] * inv
                if f != 0.0:
                    for j in range(k, m):
                        M[i, j] -= f * M[k, j]
                    r[i] -= f * r[k]
        for i in range(m - 1, -1, -1):
            acc = r[i]
            for j in range(i + 1, m):
                acc -= M[i, j] * x[s, j]
            x[s, i] = acc / M[i, i]
    return x


class LowRankMass:
    """Solves (A0 + Jᵀ Md J) x = r for a constant A0 and a small, changing mass Md (S, m, m) in the
    space of J (m × n) rows — the unsprung wheel masses that ride on the deck joints — by the
    Woodbury identity: x = y − P Md z, with y = A0⁻¹ r, P = A0⁻¹ Jᵀ, (I + Q Md) z = J y, Q = J P."""

    def __init__(self, A0inv, J):
        self.A0inv = A0inv
        self.J = J
        self.P = A0inv @ J.T
        self.Q = J @ self.P
        self.eye = np.eye(J.shape[0])

    def solve(self, r, Md=None):
        y = r @ self.A0inv.T
        if Md is None:
            return y
        z = solve_small(self.eye + self.Q @ Md, y @ self.J.T)
        return y - matvec(Md, z) @ self.P.T


class Newmark:
    name = "newmark"
    explicit = False

    def __init__(self, M, C, K, dt, gamma=0.5, beta=0.25, moving_mass_rows=None):
        self.M, self.C, self.K, self.dt, self.gamma, self.beta = M, C, K, dt, gamma, beta
        self.Minv = _inv(M)
        self.Ainv = _inv(M + gamma * dt * C + beta * dt * dt * K)
        if moving_mass_rows is not None:
            self.m_solver = LowRankMass(self.Minv, moving_mass_rows)
            self.a_solver = LowRankMass(self.Ainv, moving_mass_rows)

    def _solve(self, which, r, Md):
        if Md is None:
            return matvec(self.Minv if which == "m" else self.Ainv, r)
        return (self.m_solver if which == "m" else self.a_solver).solve(r, Md)

    def start(self, d, v, f, Md=None):
        """Initial state; the acceleration follows from equilibrium at t = 0."""
        a = self._solve("m", f - matvec(self.C, v) - matvec(self.K, d), Md)
        return [d.copy(), v.copy(), a]

    def step(self, state, f_next, Md=None):
        """Advance from n to n+1 with the load at n+1 (acceleration form); Md: moving mass at n+1."""
        d, v, a = state
        dt, g, b = self.dt, self.gamma, self.beta
        dp = d + dt * v + (0.5 - b) * dt * dt * a
        vp = v + (1 - g) * dt * a
        a_new = self._solve("a", f_next - matvec(self.C, vp) - matvec(self.K, dp), Md)
        state[0] = dp + b * dt * dt * a_new
        state[1] = vp + g * dt * a_new
        state[2] = a_new
        return state

    @staticmethod
    def kinematics(state):
        return state[0], state[1], state[2]

    def reset_acceleration(self, state, f, mask=None):
        a = matvec(self.Minv, f - matvec(self.C, state[1]) - matvec(self.K, state[0]))
        state[2] = a if mask is None else np.where(mask, a, state[2])


class CentralDifference:
    """Half-step (leapfrog) form: state (d_n, v_{n-1/2}, a_{n-1}); damping uses v_n ≈ v_{n-1/2} + dt/2 a_{n-1}."""
    name = "central_difference"
    explicit = True

    def __init__(self, M, C, K, dt, moving_mass_rows=None):
        self.M, self.C, self.K, self.dt = M, C, K, dt
        self.Minv = _inv(M)
        if moving_mass_rows is not None:
            self.m_solver = LowRankMass(self.Minv, moving_mass_rows)

    @staticmethod
    def critical_dt(omega_max):
        return 2.0 / omega_max

    def _solve(self, r, Md):
        return matvec(self.Minv, r) if Md is None else self.m_solver.solve(r, Md)

    def start(self, d, v, f, Md=None):
        a = self._solve(f - matvec(self.C, v) - matvec(self.K, d), Md)
        return [d.copy(), v - 0.5 * self.dt * a, a]

    def step(self, state, f_now, Md=None):
        """Advance from n to n+1 with the load at n; Md: moving mass at n."""
        d, vh, a = state
        dt = self.dt
        v_est = vh + 0.5 * dt * a
        a_n = self._solve(f_now - matvec(self.C, v_est) - matvec(self.K, d), Md)
        vh_new = vh + dt * a_n
        state[0] = d + dt * vh_new
        state[1] = vh_new
        state[2] = a_n
        return state

    def kinematics(self, state):
        """(d_n, v_n estimate, a_{n-1}): what is known at step n before its forces are applied."""
        return state[0], state[1] + 0.5 * self.dt * state[2], state[2]

    def reset_acceleration(self, state, f, mask=None):
        """After an imposed jump in d (initial conditions on entry): restart from rest at the new d."""
        d = state[0]
        v = state[1] + 0.5 * self.dt * state[2]
        a = matvec(self.Minv, f - matvec(self.C, v) - matvec(self.K, d))
        vh = v - 0.5 * self.dt * a
        if mask is None:
            state[1], state[2] = vh, a
        else:
            state[1], state[2] = np.where(mask, vh, state[1]), np.where(mask, a, state[2])


def make(name, M, C, K, dt, moving_mass_rows=None):
    cls = Newmark if name == "newmark" else CentralDifference
    return cls(M, C, K, dt, moving_mass_rows=moving_mass_rows)
