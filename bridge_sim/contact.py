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
        return self.x_start + self.direction * (np.asarray(speed, float)[:, None] * t)

    def subset(self, vehicles):
        """The layout of some vehicles only (a vehicle node's view)."""
        vehicles = np.atleast_1d(vehicles)
        keep = np.isin(self.vehicle, vehicles)
        remap = -np.ones(self.vehicle_front.size, int)
        remap[vehicles] = np.arange(vehicles.size)
        return WheelLayout(remap[self.vehicle[keep]], self.x_start[keep], self.direction[keep], self.lateral[keep],
                           self.vehicle_front[vehicles], self.vehicle_direction[vehicles],
                           [self.vehicle_ids[v] for v in vehicles])


class ContactMap:
    """Interpolation weights of wheels onto the deck joints of both planes."""

    def __init__(self, deck_x, plane_spacing, lateral):
        self.deck_x = np.asarray(deck_x, float)
        self.n_deck = self.deck_x.size
        self.panel = np.diff(self.deck_x)
        lam = (np.asarray(lateral, float) + plane_spacing / 2) / plane_spacing   # λ = d1 / c, far-plane share
        self.lam = lam

    def weights(self, x):
        """Deck indices (…, n_w, 4) into [near deck…, far deck…] and weights (…, n_w, 4) for wheel x (…, n_w)."""
        k = np.searchsorted(self.deck_x, x, side="right") - 1
        np.clip(k, 0, self.n_deck - 2, out=k)
        on = (x >= self.deck_x[0]) & (x <= self.deck_x[-1])
        alpha = (x - self.deck_x[k]) / self.panel[k] * on
        lam = self.lam * on
        lbar = on - lam
        idx = np.empty(x.shape + (4,), np.intp)
        idx[..., 0] = k
        idx[..., 1] = k + 1
        idx[..., 2] = k + self.n_deck
        idx[..., 3] = k + self.n_deck + 1
        w = np.empty(x.shape + (4,))
        w[..., 1] = alpha * lbar
        w[..., 0] = lbar - w[..., 1]          # β λ̄
        w[..., 3] = alpha * lam
        w[..., 2] = lam - w[..., 3]           # β λ
        return idx, w

    @staticmethod
    def at_wheels(deck_values, idx, w):
        """Eqs. (7)–(10): wheel values (S, n_w) from deck joint values (S, 2 n_deck)."""
        S = deck_values.shape[0]
        rows = np.arange(S)[:, None, None]
        return np.einsum("swc,swc->sw", deck_values[rows, idx], w)

    def to_deck(self, forces, idx, w):
        """Eqs. (11)–(12): joint loads (S, 2 n_deck) from wheel forces (S, n_w)."""
        S = forces.shape[0]
        n2 = 2 * self.n_deck
        flat = (idx + (np.arange(S) * n2)[:, None, None]).ravel()
        vals = (w * forces[..., None]).ravel()
        return np.bincount(flat, vals, minlength=S * n2).reshape(S, n2)
