"""A picture of a run: the two trusses as coloured line segments, the vehicles as boxes.

Coordinates are those of the bridge frame (docs/ros.md, "Frames"): x along the track (the
model's x), y lateral, + towards the far plane (near plane at −c/2, far at +c/2), z up (the
model's y). Joints are drawn displaced by ``deflection_scale`` × their displacement, so that a
millimetre of deflection can be seen on a 60 m span.

Colours (RGBA in [0, 1]), from matplotlib colour maps:

* by stress: ``coolwarm``, compression blue, tension red, white at zero; ``scale`` (Pa) maps
  to full colour (the largest |static stress| of the run is a good choice);
* by impact: ``RdYlGn_r`` of impact / AREMA limit, green at 0, yellow at half the limit, red at
  the limit and above; grey where the impact is undefined (NaN).

Vehicles are boxes of display size (:data:`BODY`): as long as their wheel base plus an overhang
at each end, centred over their wheels, on their track's lateral position, lifted by their bounce
and turned by their pitch and roll (vehicles.py: z_i = y_b + l_i φ_b + s_i θ_b, l_i forward).

:func:`render_png` draws one frame with matplotlib (``bridge-sim replay --snapshot``). No ROS here:
the scene node and the replay only translate messages to and from these arrays.
"""
import functools

import numpy as np

GREY = (0.6, 0.6, 0.6, 1.0)
BODY = {"overhang": 1.5, "width": 3.0, "height": 3.2, "clearance": 1.0}   # m, display sizes of a car body
VEHICLE_COLOUR = (0.95, 0.7, 0.1, 0.9)     # amber: apart from both ends of coolwarm


def plane_lateral(planes, spacing):
    """Lateral position of each plane name ('near' −c/2, 'far' +c/2)."""
    return np.where(np.asarray(planes) == "far", 0.5 * spacing, -0.5 * spacing)


def joint_points(joint_x, joint_y, joint_planes, spacing, deflection=None, displacement_x=None, deflection_scale=1.0):
    """(n_joints, 3) joint positions in the bridge frame, displaced by deflection_scale × the
    response (deflection m down positive, displacement_x m) when given."""
    p = np.column_stack([np.asarray(joint_x, float), plane_lateral(joint_planes, spacing), np.asarray(joint_y, float)])
    if displacement_x is not None:
        p[:, 0] += deflection_scale * np.asarray(displacement_x, float)
    if deflection is not None:
        p[:, 2] -= deflection_scale * np.asarray(deflection, float)
    return p


def member_segments(points, joint_ids, member_start, member_end):
    """(n_members, 2, 3) end points of every member."""
    pos = {j: i for i, j in enumerate(joint_ids)}
    a = np.array([pos[j] for j in member_start], int)
    b = np.array([pos[j] for j in member_end], int)
    return np.stack([points[a], points[b]], axis=1)


@functools.lru_cache(maxsize=None)
def _cmap(name):
    """The colour map (matplotlib.colormaps[...] returns a new copy, whose look-up table is built
    again at its first call: ~10 ms a frame)."""
    import matplotlib
    return matplotlib.colormaps[name]


def stress_colours(stress, scale):
    """RGBA (n, 4) by stress: ``coolwarm`` over [−scale, +scale]; grey where not finite."""
    s = np.asarray(stress, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.clip(0.5 + 0.5 * s / float(scale), 0.0, 1.0) if scale > 0 else np.full(s.shape, 0.5)
    out = _cmap("coolwarm")(np.nan_to_num(u, nan=0.5))
    out[~np.isfinite(s)] = GREY
    return out


def impact_colours(impact, limit):
    """RGBA (n, 4) by impact / limit: ``RdYlGn_r`` over [0, 1] (red at the limit and above); grey
    where the impact or the limit is undefined."""
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.asarray(impact, float) / np.asarray(limit, float)
    out = _cmap("RdYlGn_r")(np.clip(np.nan_to_num(r, nan=0.0), 0.0, 1.0))
    out[~np.isfinite(r)] = GREY
    return out


def quaternion(roll, pitch, yaw=0.0):
    """(x, y, z, w) of the rotation yaw about z, then pitch about y, then roll about x (ZYX)."""
    cr, sr = np.cos(0.5 * np.asarray(roll, float)), np.sin(0.5 * np.asarray(roll, float))
    cp, sp = np.cos(0.5 * np.asarray(pitch, float)), np.sin(0.5 * np.asarray(pitch, float))
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], axis=-1)


def rotation(q):
    """3×3 rotation matrices (..., 3, 3) of unit quaternions (..., 4) (x, y, z, w)."""
    x, y, z, w = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def travel_direction(x_before, x_now):
    """+1 or −1: the way a vehicle's wheels moved along x between two states (+1 if they did not)."""
    return -1.0 if float(np.mean(x_now)) < float(np.mean(x_before)) else 1.0


def vehicle_box(wheel_x, wheel_lateral, deck_z, bounce=0.0, pitch=0.0, roll=0.0, direction=1.0, body=BODY):
    """(centre (3,), size (3,), quaternion (4,)) of one vehicle's box in the bridge frame.
    ``pitch`` and ``roll`` are the body's φ_b and θ_b (rad); ``direction`` ±1 its travel along x."""
    wx = np.asarray(wheel_x, float)
    length = float(wx.max() - wx.min()) + 2 * body["overhang"]
    centre = np.array([0.5 * (wx.max() + wx.min()), float(np.mean(wheel_lateral)),
                       deck_z + body["clearance"] + 0.5 * body["height"] + bounce])
    # z rises by φ_b per metre forward (forward = direction · x): a rotation of −direction·φ_b about y
    return centre, np.array([length, body["width"], body["height"]]), quaternion(roll, -direction * pitch)


def box_corners(centre, size, q):
    """(8, 3) corners of a box."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return np.asarray(centre, float) + (0.5 * signs * np.asarray(size, float)) @ rotation(q).T


BOX_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def render_png(path, segments, colours, boxes=(), title="", line_width=2.0, elev=22.0, azim=-62.0, dpi=110):
    """One frame: segments (n, 2, 3) coloured (n, 4), boxes [(centre, size, quaternion, rgba)],
    in a 3-D view with equal scales, written to ``path`` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection
    segments = np.asarray(segments, float).reshape(-1, 2, 3)
    fig = plt.figure(figsize=(11, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Line3DCollection(segments, colors=np.asarray(colours, float), linewidths=line_width))
    pts = [segments.reshape(-1, 3)]
    faces = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    for centre, size, q, rgba in boxes:
        c = box_corners(centre, size, q)
        ax.add_collection3d(Poly3DCollection([c[list(f)] for f in faces], facecolors=[rgba], edgecolors="k",
                                             linewidths=0.5))
        pts.append(c)
    pts = np.concatenate(pts) if pts else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * float((hi - lo).max()) + 1e-9
    lo, hi = lo - pad, hi + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))            # equal scales on the three axes
    ax.set_xlabel("x along the track (m)")
    ax.set_ylabel("y lateral (m)")
    ax.set_zlabel("z up (m)")
    ax.view_init(elev=elev, azim=azim)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
