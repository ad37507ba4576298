"""Translate a bridge_sim scenario into the OpenSeesPy peer's plain arrays (near plane only)."""
import numpy as np

from bridge_sim.bridge import BridgeModel
from bridge_sim.vehicles import build_fleet


def near_plane_truss(scenario):
    """joint_xy, members [(i, j, E, A)], supports, deck joint indices, joint masses of the near truss."""
    spec = scenario.bridge
    ids = [j.id for j in spec.joints]
    xy = np.array([[j.x, j.y] for j in spec.joints])
    members = [(ids.index(m.start), ids.index(m.end), m.E, m.A) for m in spec.members]
    supports = [(ids.index(j), kind) for j, kind in spec.supports]
    deck = [ids.index(d) for d in spec.deck_joints]
    model = BridgeModel(spec)
    return xy, members, supports, deck, model.joint_mass[0], model


def near_plane_axle_loads(scenario):
    """Static wheel loads of the train as moving forces on the near plane: [(offset behind front, N)]."""
    fleet, layout = build_fleet(scenario)
    c = scenario.bridge.plane_spacing
    lam = (layout.lateral + c / 2) / c                      # far-plane share (lever rule, eq. 7)
    front = layout.x_start.max()
    near = fleet.static_force * (1 - lam)
    offsets = front - layout.x_start
    out = {}
    for o, f in zip(np.round(offsets, 9), near):
        out[o] = out.get(o, 0.0) + f
    return sorted(out.items()), float(front)
