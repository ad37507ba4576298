"""Wheel ↔ bridge contact: linear interpolation between panel joints and the lever rule between
the two planes (R-447 §3, eqs. 7–12).

For a wheel between deck joints k and k+1 at distance x_i from joint k, and at lateral distance d1
from the near plane (plane spacing c):

    α = x_i / ℓ_p,  β = 1 − α,  λ = d1 / c,  λ̄ = 1 − λ
    v_b = λ̄ (α v_{k+1} + β v_k) + λ (α v'_{k+1} + β v'_k)        eqs. (7)–(10)
    F_k = β λ̄ F,  F_{k+1} = α λ̄ F,  F_k' = β λ F,  F_{k+1}' = α λ F   eqs. (11)–(12)

The same four weights serve both directions, so the contact is energy-consistent. Off the span the
weights are zero: the wheel runs on rigid ground.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass
class WheelLayout:
    """Every wheel of every vehicle in a scenario, with how it moves (constant speed)."""
    vehicle: np.ndarray        # (n_w,) index of the wheel's vehicle
    x_start: np.ndarray        # (n_w,) x of the wheel at t = 0, m
    direction: np.ndarray      # (n_w,) +1 or -1
    lateral: np.ndarray        # (n_w,) lateral position from the bridge centreline, m (+ towards far plane)
    vehicle_front: np.ndarray  # (n_v,) x of each vehicle's first axle at t = 0
    vehicle_direction: np.ndarray  # (n_v,)
    vehicle_ids: list

    @property
    def n_wheels(self):
        return self.vehicle.size

    def positions(self, t, speed):
        """Wheel x at time t for speeds (S,) -> (S, n_w)."""
        speeds = np.atleast_1d(np.asarray(speed, float))
        out = np.empty((speeds.size, self.x_start.size))
        _positions(self.x_start, self.direction, speeds, float(t), out)
        return out

    def subset(self, vehicles):
        """The layout of some vehicles only (a vehicle node's view)."""
        vehicles = np.atleast_1d(vehicles)
        keep = np.isin(self.vehicle, vehicles)
        remap = -np.ones(self.vehicle_front.size, int)
        remap[vehicles] = np.arange(vehicles.size)
        return WheelLayout(remap[self.vehicle[keep]], self.x_start[keep], self.direction[keep], self.lateral[keep],
                           self.vehicle_front[vehicles], self.vehicle_direction[vehicles],
                           [self.vehicle_ids[v] for v in vehicles])


@njit(cache=True)
def _positions(x_start, direction, speeds, t, out):
    """Wheel x at time t, each case at its own constant speed: out (S, n_w)."""
    for s in range(speeds.size):
        for i in range(x_start.size):
            out[s, i] = x_start[i] + direction[i] * (speeds[s] * t)


@njit(cache=True)
def weights_at(x_start, direction, speeds, t, deck_x, lam, idx, w):
    """Eqs. (7)–(12) weights of every wheel at time t, for each case's speed (one call per step)."""
    x = np.empty((speeds.size, x_start.size))
    _positions(x_start, direction, speeds, t, x)
    _weights(x, deck_x, lam, idx, w)


@njit(cache=True)
def _weights(x, deck_x, lam, idx, w):
    """Eqs. (7)–(12) weights: x (S, n_w) -> idx, w (S, n_w, 4) (compiled: this is the hot path)."""
    S, nw = x.shape
    nd = deck_x.size
    for s in range(S):
        for i in range(nw):
            xi = x[s, i]
            k = np.searchsorted(deck_x, xi, side="right") - 1
            k = min(max(k, 0), nd - 2)
            idx[s, i, 0] = k
            idx[s, i, 1] = k + 1
            idx[s, i, 2] = k + nd
            idx[s, i, 3] = k + nd + 1
            if xi < deck_x[0] or xi > deck_x[nd - 1]:
                w[s, i, :] = 0.0                        # off the span: rigid ground
                continue
            alpha = (xi - deck_x[k]) / (deck_x[k + 1] - deck_x[k])
            beta = 1.0 - alpha
            lf = lam[i]
            ln = 1.0 - lf
            w[s, i, 0] = beta * ln                       # near plane, joint k
            w[s, i, 1] = alpha * ln                      # near plane, joint k+1
            w[s, i, 2] = beta * lf                       # far plane, joint k'
            w[s, i, 3] = alpha * lf                      # far plane, joint k'+1


@njit(cache=True)
def _at_wheels_from_dofs(d, v, a, deck_dofs, idx, w, out):
    """Eqs. (7)–(8) straight from the DOF states: out[0..2] = wheel displacement, velocity,
    acceleration; deck joint j's vertical displacement is DOF deck_dofs[j] (−1: a support)."""
    S, nw, _ = idx.shape
    for s in range(S):
        for i in range(nw):
            x0 = 0.0
            x1 = 0.0
            x2 = 0.0
            for c in range(4):
                dof = deck_dofs[idx[s, i, c]]
                if dof >= 0:
                    wc = w[s, i, c]
                    x0 += wc * d[s, dof]
                    x1 += wc * v[s, dof]
                    x2 += wc * a[s, dof]
            out[0, s, i] = x0
            out[1, s, i] = x1
            out[2, s, i] = x2


@njit(cache=True)
def to_deck_into(forces, idx, w, out):
    S, nw, _ = idx.shape
    out[:] = 0.0
    for s in range(S):
        for i in range(nw):
            f = forces[s, i]
            for c in range(4):
                out[s, idx[s, i, c]] += w[s, i, c] * f


@njit(cache=True)
def lumped_mass_into(idx, w, mass, out):
    """Md[s] = Σ_i m_i w_i w_iᵀ over the deck joints: the unsprung masses riding the deck, their
    inertia M_u ẅ of eq. (5) carried by the bridge through the weights of eq. (8)."""
    S, nw, _ = idx.shape
    out[:] = 0.0
    for s in range(S):
        for i in range(nw):
            m = mass[i]
            for a in range(4):
                wa = w[s, i, a] * m
                if wa == 0.0:
                    continue
                for b in range(4):
                    out[s, idx[s, i, a], idx[s, i, b]] += wa * w[s, i, b]


class ContactMap:
    """Interpolation weights of wheels onto the deck joints of both planes."""

    def __init__(self, deck_x, plane_spacing, lateral):
        self.deck_x = np.ascontiguousarray(deck_x, float)
        self.n_deck = self.deck_x.size
        self.lam = np.ascontiguousarray((np.asarray(lateral, float) + plane_spacing / 2) / plane_spacing)  # λ = d1 / c

    def weights(self, x):
        """Deck indices (S, n_w, 4) into [near deck…, far deck…] and weights (S, n_w, 4) for wheel x (S, n_w)."""
        x = np.ascontiguousarray(x, float)
        idx = np.empty(x.shape + (4,), np.int64)
        w = np.empty(x.shape + (4,))
        _weights(x, self.deck_x, self.lam, idx, w)
        return idx, w

    @staticmethod
    def kinematics_at_wheels(d, v, a, deck_dofs, idx, w, out=None):
        """Eqs. (7)–(8): (w, ẇ, ẅ) at the wheels, each (S, n_w), from DOF states (S, n); into
        ``out`` (3, S, n_w) if given."""
        if out is None:
            out = np.empty((3,) + idx.shape[:2])
        _at_wheels_from_dofs(np.ascontiguousarray(d), np.ascontiguousarray(v), np.ascontiguousarray(a),
                             deck_dofs, idx, w, out)
        return out[0], out[1], out[2]

    def to_deck(self, forces, idx, w):
        """Eqs. (11)–(12): joint loads (S, 2 n_deck) from wheel forces (S, n_w)."""
        out = np.empty((idx.shape[0], 2 * self.n_deck))
        to_deck_into(np.ascontiguousarray(np.broadcast_to(forces, idx.shape[:2])), idx, w, out)
        return out

    def lumped_mass(self, idx, w, mass):
        """Deck-joint mass matrix (S, 2 n_deck, 2 n_deck) of point masses at the wheels."""
        m = 2 * self.n_deck
        out = np.empty((idx.shape[0], m, m))
        lumped_mass_into(idx, w, np.ascontiguousarray(mass, float), out)
        return out
