"""Static reference (R-447 §5): a quasi-static pass of the same train.

At each train position the static solution under the static wheel loads gives Γs; its extremes
over the pass are Γsm, per member and joint and for both signs. Influence lines of a panel-point
model are piecewise linear between deck joints, so the extremes occur with some wheel at a joint:
those positions are always included, and the pass is exact there.
"""
from dataclasses import dataclass

import numpy as np

from .contact import ContactMap


@dataclass
class StaticPass:
    s: np.ndarray              # distance travelled, m (t = s / v)
    joint: np.ndarray          # (n_s, n_joints) deflection, m, down positive
    member: np.ndarray         # (n_s, n_members) axial force N (girder: moment N m)
    joint_max: np.ndarray
    joint_min: np.ndarray
    member_max: np.ndarray
    member_min: np.ndarray


def influence(model):
    """Deflection and member force per unit downward load at each deck joint: (2 n_deck, n_out).
    The full model's, whatever the reduction: a dynamic one (IRS, SEREP) solves with the static
    condensation on its masters (BridgeModel.exact_static), which is exact for deck loads."""
    U = model.exact_static(model.Jdeck)               # rows: DOF response to a unit upward load
    return U @ model.Jv.T, -(U @ model.R_static.T)    # deflection (down +), member force


def static_pass(model, fleet, layout, travel, ds=None):
    contact = ContactMap(model.deck_x, model.plane_spacing, layout.lateral)
    if ds is None:
        ds = float(np.min(np.diff(model.deck_x))) / 100.0
    grid = np.arange(0.0, travel + ds, ds)
    # every position where some wheel stands on some deck joint
    crit = (layout.direction[:, None] * (model.deck_x[None, :] - layout.x_start[:, None])).ravel()
    s = np.unique(np.concatenate([grid, crit[(crit >= 0) & (crit <= travel)]]))
    infl_j, infl_m = influence(model)
    loads = np.empty((s.size, 2 * model.n_deck))
    chunk = max(1, 2_000_000 // max(1, layout.n_wheels))          # bounded memory for long trains
    for i in range(0, s.size, chunk):
        x = layout.x_start[None, :] + layout.direction[None, :] * s[i:i + chunk, None]   # (n, n_w)
        idx, w = contact.weights(x)
        loads[i:i + chunk] = contact.to_deck(np.broadcast_to(fleet.static_force, x.shape), idx, w)
    joint, member = loads @ infl_j, loads @ infl_m
    return StaticPass(s, joint, member, joint.max(0), joint.min(0), member.max(0), member.min(0))
