"""The R-447 bridge models rebuilt from the calibration's parameters: geometry, specs, the engine's
static pass and the designated results (see the package's docstring for the derivation)."""
import copy

import numpy as np

from ....bridge import BridgeModel
# The plain specs (bridge_sim.specs once the config layer is split; bridge_sim.config re-exports them).
from ....config import (BridgeSpec, DampingSpec, InitialCondition, JointSpec, MemberSpec, OutputSpec, Scenario,
                        SolverSpec, TrackSpec, TrafficSpec)
from ....coupling import travel_distance
from ....static import static_pass
from ....vehicles import G_ACC, build_fleet
from .. import r447

FT, IN, LB = 0.3048, 0.0254, 0.45359237
PSI = 6894.757293168361
KIP = 1000 * LB * G_ACC
E_STEEL = 29000e3 * PSI
RHO_STEEL = 490 * LB / FT**3
RAIL_SPACING = 59 * IN          # wheel contact points, as the scenarios give it (track.rail_spacing)

# ------------------------------------------------------------------ parameters (rounded results)
CAR_AXLE_KIP = 60.0             # step 1: analysis car, kip per axle (240 kip car)
PRIEST_DEPTH_FT = 32.0          # step 3
# Step 4, ft: L0-L1 .. L4-L5, mirrored about L5. Ten equal panels on a span a little over 300 ft:
# Table 7's 22.8 % (main members) needs a span of 296.1-302.2 ft and its 42.8 % (hangers) a panel of
# 30.07-30.94 ft, i.e. a span of 300.7-309.4 ft; 301.5 ft gives both (22.755, 42.841 %).
DEVILS_SPAN_FT = 301.5
DEVILS_PANEL_COUNT = 10
DEVILS_PANELS = (DEVILS_SPAN_FT / DEVILS_PANEL_COUNT,) * (DEVILS_PANEL_COUNT // 2)
DEVILS_CURVE = {"h1": 39.57, "h5": 52.51, "q": 2.31}   # step 5, ft, ft, exponent
# The step-5 fit on ten equal 30 ft panels (an earlier calibration), kept for the comparison that
# --fit prints: it reproduces Table 5 as well, but Table 7's hangers as 42.9.
EQUAL_PANELS = (30.0,) * 5
EQUAL_PANELS_CURVE = {"h1": 39.07, "h5": 51.70, "q": 2.34}
# The variant reading kept beside it (the previous primary model): a 300 ft span with 30 ft 6 in
# interior panels (42.80 % for every hanger) and 28 ft end panels.
DEVILS_END_PANELS = {"panels": (28.0, 30.5, 30.5, 30.5, 30.5), "curve": {"h1": 36.57, "h5": 51.64, "q": 2.05}}
# Priest River as an 18-joint, 33-member Warren with vertical end posts (the far-truss offsets):
# the depth that brings node 4 closest to Table 3 (it cannot reach it, see the notes).
PRIEST_VERTICAL_DEPTH_FT = 48.8

# Report numbers (config/r447/report_data.yaml): maximum static stress, psi (tension +), and deflection,
# in (down +), of the designated near-truss items of Tables 3 and 5; Table 7's AREA column.

def _report_statics(bridge, kinds):
    members, nodes = r447.statics(bridge)
    near_nodes = [j for j in nodes if int(j) < (18 if bridge == "priest_river" else 20)]
    return ({m: members[m][0] for m in kinds}, {m: members[m][1] for m in kinds if members[m][1] is not None},
            {j: nodes[j] for j in near_nodes})


def _info(bridge, name, scenario, train, kinds, plane_spacing, stringer_spacing):
    stress, reversal, deflection = _report_statics(bridge, kinds)
    return {"name": name, "scenario": scenario, "train": train, "stress": stress, "reversal": reversal,
            "deflection": deflection, "kinds": kinds, "plane_spacing": plane_spacing,
            "stringer_spacing": stringer_spacing}


PRIEST = _info("priest_river", "Priest River", "priest_river", "priest_river_analysis",
               {"3": "bottom_chord", "11": "top_chord", "15": "hanger", "22": "diagonal", "29": "end_post"},
               19 + 4 / 12, 7.5)
DEVILS = _info("devils_river", "Devil's River", "devils_river", "devils_river_analysis",
               {"5": "bottom_chord", "11": "end_post", "14": "top_chord", "21": "hanger", "30": "diagonal"},
               22.0, 7.0)
_T7 = r447.table7()
TABLE7 = {  # total AREA impact, percent, Table 7
    "Priest River": {k: v[1] for k, v in _T7["priest_river"].items()},
    "Devil's River": {k: v[1] for k, v in _T7["devils_river"].items()},
}


# ------------------------------------------------------------------ geometry
def warren(panel_x, heights):
    """Warren truss with verticals and inclined end posts, numbered as R-447's tables need.

    panel_x: x of L0..Ln (ft); heights: y of U1..U(n-1) (ft). Joints: L1..L(n-1) are 1..n-1,
    U1..U(n-1) are n..2n-2, the supports L0 and Ln are 2n-1 and 2n. Members are returned in
    table order, each (start, end, kind) by joint name; the bridge-specific order is applied by
    the callers.
    """
    n = len(panel_x) - 1
    joints = {}
    for i in range(1, n):
        joints[f"L{i}"] = (i, panel_x[i], 0.0)
    for i in range(1, n):
        joints[f"U{i}"] = (n - 1 + i, panel_x[i], heights[i - 1])
    joints["L0"] = (2 * n - 1, panel_x[0], 0.0)
    joints[f"L{n}"] = (2 * n, panel_x[n], 0.0)
    bottom = [(f"L{i}", f"L{i + 1}", "bottom_chord") for i in range(n)]
    top = [(f"U{i}", f"U{i + 1}", "top_chord") for i in range(1, n - 1)]
    # Diagonals U1-L2, L2-U3, ...: they meet at the even bottom joints, so the odd verticals
    # carry the floor-beam loads (hangers) and the even ones only what the chord kinks give them.
    verticals = [(f"U{i}", f"L{i}", "hanger" if i % 2 else "vertical") for i in range(1, n)]
    diagonals = [((f"U{i}", f"L{i + 1}") if i % 2 else (f"L{i}", f"U{i + 1}")) + ("diagonal",) for i in range(1, n - 1)]
    ends = [("L0", "U1", "end_post"), (f"U{n - 1}", f"L{n}", "end_post")]
    return n, joints, bottom, top, verticals, diagonals, ends


def priest_geometry(depth_ft):
    """8 panels of 25 ft, parallel chords. Members: bottom chord 1-8, top chord 9-14, verticals
    15-21, diagonals 22-27, end posts 28-29 (so 3, 11, 15, 22, 29 are of the kinds of Table 3)."""
    n, joints, bottom, top, verticals, diagonals, ends = warren([25.0 * i for i in range(9)], [depth_ft] * 7)
    return n, joints, bottom + top + verticals + diagonals + ends


def priest_geometry_vertical_end_posts(depth_ft):
    """The variant reading of the far-truss offsets (+18 joints, +33 members): an 18-joint, 33-member
    Warren with vertical end posts, 8 panels of 25 ft, parallel chords, top chord U0-U8 over the
    supports. The diagonals start at the top of the end posts (U0-L1, L1-U2, U2-L3, L3-U4 and the
    mirror image): the other way round (L0-U1, ...) would leave the vertical end posts and U0-U1
    without force, whereas Table 3's end post 29 carries -3687 psi. Hangers are then U2-L2, U4-L4,
    U6-L6 (the bottom joints no diagonal meets); U1-L1, U3-L3, U5-L5, U7-L7 carry only what U1, U3,
    ... weigh. Joints: L1..L7 = 1..7 (node k is Lk), U0..U8 = 8..16, supports L0, L8 = 17, 18.
    Members: bottom chord 1-8, top chord U1-U2..U6-U7 = 9-14, hangers 15-17, posts 18-21,
    diagonals 22-27 (22 = L5-U6, the tension diagonal with the smallest reversal, as Table 3's 22),
    end posts U0-L0 = 28, U8-L8 = 29, then U0-U1, U7-U8 (top chord) = 30, 31 and the end-panel
    diagonals U0-L1, L7-U8 = 32, 33 (with the end posts' section)."""
    n = 8
    xs = [25.0 * i for i in range(n + 1)]
    joints = {f"L{i}": (i, xs[i], 0.0) for i in range(1, n)}
    joints.update({f"U{i}": (n + i, xs[i], depth_ft) for i in range(n + 1)})
    joints["L0"] = (2 * n + 1, 0.0, 0.0)
    joints[f"L{n}"] = (2 * n + 2, xs[n], 0.0)
    bottom = [(f"L{i}", f"L{i + 1}", "bottom_chord") for i in range(n)]
    top = [(f"U{i}", f"U{i + 1}", "top_chord") for i in range(1, n - 1)]
    hangers = [(f"U{i}", f"L{i}", "hanger") for i in (2, 4, 6)]
    posts = [(f"U{i}", f"L{i}", "vertical") for i in (1, 3, 5, 7)]
    diagonals = [("L5", "U6"), ("L1", "U2"), ("U2", "L3"), ("L3", "U4"), ("U4", "L5"), ("U6", "L7")]
    ends = [("U0", "L0", "end_post"), (f"U{n}", f"L{n}", "end_post")]
    # The end-panel diagonals carry the end shear, as the inclined end posts of the primary reading do:
    # they take the end posts' section (kind end_post), not the far lighter one of diagonal 22.
    extra = [("U0", "U1", "top_chord"), (f"U{n - 1}", f"U{n}", "top_chord"), ("U0", "L1", "end_post"),
             (f"L{n - 1}", f"U{n}", "end_post")]
    return n, joints, bottom + top + hangers + posts + [d + ("diagonal",) for d in diagonals] + ends + extra


def devils_geometry(h1, h5, q, panels):
    """10 panels, symmetric: ``panels`` are L0-L1 .. L4-L5 (ft), mirrored about L5; curved top
    chord. Members: bottom chord 1-10, then the top polygon L0-U1-...-U9-L10 as 11-20 (end post
    11, top chord 12-19, end post 20), verticals 21-29, diagonals 30-37 (so 5, 11, 14, 21, 30 are
    of the kinds of Table 5 and §5.1.1 B)."""
    panels = [float(p) for p in panels]
    if len(panels) != 5 or min(panels) <= 0:
        raise ValueError(f"Devil's River half-span panels {panels}: need five positive lengths")
    half = sum(panels)
    xs = list(np.cumsum([0.0] + panels + panels[::-1]))
    heights = [h1 + (h5 - h1) * (1 - abs((x - half) / (half - xs[1])) ** q) for x in xs[1:-1]]
    n, joints, bottom, top, verticals, diagonals, ends = warren(xs, heights)
    return n, joints, bottom + [ends[0]] + top + [ends[1]] + verticals + diagonals


def make_spec(geom, areas_m2, info, name="calibration"):
    n, joints, members = geom
    js = [JointSpec(str(j[0]), j[1] * FT, j[2] * FT) for j in sorted(joints.values())]
    ms = [MemberSpec(str(k + 1), str(joints[a][0]), str(joints[b][0]), kind, E_STEEL, A=float(areas_m2[k]),
                     density=RHO_STEEL) for k, (a, b, kind) in enumerate(members)]
    deck = [str(joints[f"L{i}"][0]) for i in range(n + 1)]
    supports = [(str(joints["L0"][0]), "pin"), (str(joints[f"L{n}"][0]), "roller")]
    return BridgeSpec(name, name, "truss", info["plane_spacing"] * FT, js, ms, supports, deck, 0.0,
                      info["stringer_spacing"] * FT, "open", None, None, [], [])


def static_envelope(spec, train):
    """The engine's static pass of ``train`` over ``spec`` on a centred track."""
    scenario = Scenario("calibration", "calibration", spec, [TrackSpec("main", 0.0, RAIL_SPACING)],
                        [TrafficSpec(train, "main", min(spec.deck_x), 1)], [1.0], ["-"],
                        [InitialCondition("none")], DampingSpec(), SolverSpec(), OutputSpec())
    model = BridgeModel(spec)
    fleet, layout = build_fleet(scenario)
    # Influence lines are piecewise linear between deck joints and the pass always includes every
    # position with a wheel on a joint, so a coarse grid gives the same extremes, faster.
    st = static_pass(model, fleet, layout, travel_distance(layout, model.deck_x), ds=float(np.min(np.diff(model.deck_x))) / 4)
    return model, st


def derive(geom, train, info):
    """Areas (step 2) and the static results of the model with them."""
    members = geom[2]
    unit = static_envelope(make_spec(geom, np.full(len(members), IN * IN), info), train)[1]
    nm = len(members)
    fmax, fmin = unit.member_max[:nm], unit.member_min[:nm]
    by_kind = {}
    for mid, sigma in info["stress"].items():
        k = int(mid) - 1
        force = fmax[k] if sigma > 0 else fmin[k]
        by_kind[info["kinds"][mid]] = force / (sigma * PSI)
    by_kind["vertical"] = by_kind["hanger"]
    areas = np.array([by_kind[kind] for (_, _, kind) in members])
    areas = np.round(areas / IN**2, 2) * IN**2          # as written to the file
    model, st = static_envelope(make_spec(geom, areas, info), train)
    return areas, model, st, (fmax, fmin)


def results(model, st, info):
    """Designated stresses (psi; both signs where the report gives the reversal) and deflections (in)."""
    out = {}
    for mid in info["stress"]:
        k = model.member_ids.index(mid)
        a = model.member_area[k]
        out[f"m{mid}"] = (st.member_max[k] if info["stress"][mid] > 0 else st.member_min[k]) / a / PSI
        if mid in info["reversal"]:
            out[f"m{mid}-"] = st.member_min[k] / a / PSI
    for jid in info["deflection"]:
        out[f"n{jid}"] = st.joint_max[model.joint_ids.index(jid)] / IN
    return out


def targets(info):
    t = {f"m{k}": v for k, v in info["stress"].items()}
    t.update({f"m{k}-": v for k, v in info["reversal"].items()})
    t.update({f"n{k}": v for k, v in info["deflection"].items()})
    return t


def with_car(train, axle_kip):
    """The train with its cars re-weighted to ``axle_kip`` per axle (unsprung mass kept)."""
    t = copy.deepcopy(train)
    for v in t.vehicles:
        if v.name.startswith("car"):
            v.body_mass = (4 * axle_kip * KIP / G_ACC) - 8 * v.unsprung_mass
    return t


