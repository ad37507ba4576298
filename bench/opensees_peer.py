"""OpenSeesPy peer: planar truss under moving constant forces.

Independent reference for bridge_sim benchmarks and cross-checks.  Linear
`truss` elements, lumped joint mass, Newmark average acceleration, no damping.
Each moving axle force is split linearly between the two deck joints of the
panel it is on; the resulting joint-load histories are precomputed and fed to
OpenSees as one Path time series per loaded deck joint.

Developed against openseespy 3.7.1.2 (OpenSees 3.7.1), numpy 2.4, Python 3.11.
Needs Debian `libblas3 liblapack3`.

Import use (no side effects on import; openseespy is imported lazily):

    sys.path.insert(0, "/work/main/bench")
    from opensees_peer import run_moving_forces

Self-check: `python bench/opensees_peer.py` (8-panel Warren truss, 4 x 65 kip, 50 mph).
"""

import math
import time

import numpy as np

# Linear systems timed in the self-check.  On the 2-core dev machine (16 joints, 5000 steps,
# best of 7): BandSPD 36.2k, ProfileSPD 36.2k, BandGen 35.2k, FullGeneral 26.4k, UmfPack 15.8k
# steps/s.  BandSPD is the default (Newmark's K + 4M/dt^2 is symmetric positive definite).
SYSTEMS = ("BandGen", "BandSPD", "ProfileSPD", "UmfPack", "FullGeneral")
FASTEST_SYSTEM = "BandSPD"


def _ops():
    import openseespy.opensees as ops  # lazy: importing this module must not need OpenSees

    return ops


# --------------------------------------------------------------------------- loads
def deck_joint_loads(joint_xy, deck_joints, loads, x_front):
    """Joint loads (N, downward positive) of the moving axles, shape (len(x_front), len(deck_joints)).

    x_front: front-axle positions (m).  An axle at x inside panel [x_p, x_p+1] gives
    (1 - s) F to joint p and s F to joint p+1, s = (x - x_p) / (x_p+1 - x_p); zero off the span.
    """
    xd = np.asarray(joint_xy, float)[list(deck_joints), 0]
    if np.any(np.diff(xd) <= 0.0):
        raise ValueError("deck_joints must be in strictly increasing x")
    x_front = np.atleast_1d(np.asarray(x_front, float))
    out = np.zeros((x_front.size, xd.size))
    rows = np.arange(x_front.size)
    for offset, force in loads:
        x = x_front - float(offset)
        on = (x >= xd[0]) & (x <= xd[-1])
        p = np.clip(np.searchsorted(xd, x, side="right") - 1, 0, xd.size - 2)  # panel index
        s = np.clip((x - xd[p]) / (xd[p + 1] - xd[p]), 0.0, 1.0)
        f = np.where(on, float(force), 0.0)
        np.add.at(out, (rows, p), (1.0 - s) * f)
        np.add.at(out, (rows, p + 1), s * f)
    return out


# --------------------------------------------------------------------------- model
def _build_model(ops, joint_xy, members, supports, joint_mass=None):
    """Nodes (tag = index + 1), supports, masses, Elastic materials and linear truss elements."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 2)
    xy = np.asarray(joint_xy, float)
    for i, (x, y) in enumerate(xy):
        ops.node(i + 1, float(x), float(y))
    for j, kind in supports:
        if kind == "pin":
            ops.fix(int(j) + 1, 1, 1)
        elif kind == "roller":
            ops.fix(int(j) + 1, 0, 1)
        else:
            raise ValueError(f"support kind must be 'pin' or 'roller', not {kind!r}")
    if joint_mass is not None:
        for i, m in enumerate(np.asarray(joint_mass, float)):
            if m > 0.0:
                ops.mass(i + 1, float(m), float(m))
    mat_tags = {}  # one uniaxial Elastic material per distinct E
    for e, (i, j, E, A) in enumerate(members):
        if E not in mat_tags:
            mat_tags[E] = len(mat_tags) + 1
            ops.uniaxialMaterial("Elastic", mat_tags[E], float(E))
        ops.element("truss", e + 1, int(i) + 1, int(j) + 1, float(A), mat_tags[E])


def _member_force(ops, e):
    """Axial force of member e (0-based), N, tension positive."""
    return ops.basicForce(e + 1)[0]


# --------------------------------------------------------------------------- transient
def run_moving_forces(joint_xy, members, supports, deck_joints, joint_mass, loads, speed, dt, n_steps,
                      x_start=None, record_joints=(), record_members=(), system=FASTEST_SYSTEM):
    """joint_xy: (n,2) float array of joint coordinates in m (x along span, y up).
    members: list of (i, j, E [Pa], A [m^2]) with 0-based joint indices.
    supports: list of (joint_index, 'pin'|'roller')  (pin fixes x and y, roller fixes y).
    deck_joints: 0-based joint indices of the loaded chord, in increasing x.
    joint_mass: (n,) lumped mass in kg (same on x and y DOFs).
    loads: list of (offset_behind_front [m], force [N, downward positive]) of the moving axles.
    speed: m/s; dt: s; n_steps: int. Front axle at x_start (default: x of first deck joint) at t=0, moving +x.
    Linear interpolation of each axle force to the two deck joints of its panel (zero when off the span).
    Integrator: Newmark average acceleration (gamma=0.5, beta=0.25), no damping, linear algorithm,
    one analyze(1, dt) per step.
    system: OpenSees linear system of equations (extra keyword; default is the fastest measured here).
    Returns dict: steps_per_s (float, time of the analysis loop only, excluding model build), wall_s, build_s,
      and histories: 'joint_v' (n_steps, len(record_joints)) vertical displacement (m, up positive),
      'member_force' (n_steps, len(record_members)) axial force N (tension positive), 't'.

    The structure starts at rest (u = v = a = 0; OpenSees does not solve for an initial
    acceleration), so a load on free DOFs at t = 0 acts as a step load.  With the default
    x_start the front axle sits on the first deck joint (normally a support) at t = 0.
    """
    ops = _ops()
    n_steps = int(n_steps)
    deck_joints = [int(j) for j in deck_joints]
    record_joints = [int(j) for j in record_joints]
    record_members = [int(e) for e in record_members]
    xy = np.asarray(joint_xy, float)
    if x_start is None:
        x_start = xy[deck_joints[0], 0]

    t0 = time.perf_counter()
    _build_model(ops, xy, members, supports, joint_mass)

    # Joint-load samples at t_i = i*dt, i = 0..n_steps+1.  OpenSees applies the load at the
    # end-of-step time (k+1)*dt; Path '-dt' puts values[i] at i*dt.  The extra last sample
    # guards against the accumulated time landing a hair past n_steps*dt (a Path series
    # returns 0 beyond its end).
    t_grid = dt * np.arange(n_steps + 2)
    f_grid = deck_joint_loads(xy, deck_joints, loads, x_start + speed * t_grid)
    for c, j in enumerate(deck_joints):
        col = f_grid[:, c]
        if not np.any(col):
            continue  # this joint is never loaded in the window
        tag = c + 1
        ops.timeSeries("Path", tag, "-dt", float(dt), "-values", *col.tolist())
        ops.pattern("Plain", tag, tag)
        ops.load(j + 1, 0.0, -1.0)  # unit downward load scaled by the series

    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system(system)
    ops.integrator("Newmark", 0.5, 0.25)
    ops.algorithm("Linear")
    ops.analysis("Transient")
    build_s = time.perf_counter() - t0

    joint_v = np.empty((n_steps, len(record_joints)))
    member_force = np.empty((n_steps, len(record_members)))
    rec_nodes = [j + 1 for j in record_joints]
    node_disp, basic_force, analyze = ops.nodeDisp, ops.basicForce, ops.analyze
    rec_eles = [e + 1 for e in record_members]

    t1 = time.perf_counter()
    for k in range(n_steps):
        if analyze(1, dt) != 0:
            raise RuntimeError(f"OpenSees analyze failed at step {k + 1}")
        for c, nd in enumerate(rec_nodes):
            joint_v[k, c] = node_disp(nd, 2)
        for c, el in enumerate(rec_eles):
            member_force[k, c] = basic_force(el)[0]
    loop_s = time.perf_counter() - t1
    ops.wipe()

    return {
        "steps_per_s": n_steps / loop_s,
        "wall_s": build_s + loop_s,
        "build_s": build_s,
        "t": dt * np.arange(1, n_steps + 1),
        "joint_v": joint_v,
        "member_force": member_force,
    }


# --------------------------------------------------------------------------- static
def static_joint_loads(joint_xy, members, supports, joint_loads, record_joints=(), record_members=()):
    """Linear static OpenSees analysis under vertical joint loads {joint: N downward}.

    Returns (vertical displacements of record_joints [m, up +], axial forces of record_members [N]).
    """
    ops = _ops()
    _build_model(ops, joint_xy, members, supports)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for j, f in joint_loads.items():
        ops.load(int(j) + 1, 0.0, -float(f))
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandGen")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees static analysis failed")
    v = np.array([ops.nodeDisp(int(j) + 1, 2) for j in record_joints])
    n = np.array([_member_force(ops, int(e)) for e in record_members])
    ops.wipe()
    return v, n


def static_influence(joint_xy, members, supports, deck_joints, record_joints=(), record_members=()):
    """Influence coefficients of a unit (1 N downward) load at each deck joint, by OpenSees statics.

    Returns (Gv (n_deck, n_rec_joints) in m/N, Gn (n_deck, n_rec_members) in N/N).
    Because axle forces are split linearly to deck joints, the quasi-static response to any
    axle group position is deck_joint_loads(...) @ G exactly.
    """
    gv, gn = [], []
    for j in deck_joints:
        v, n = static_joint_loads(joint_xy, members, supports, {j: 1.0}, record_joints, record_members)
        gv.append(v)
        gn.append(n)
    return np.array(gv), np.array(gn)


# --------------------------------------------------------------------------- self-check
FT = 0.3048
KIP = 4448.2216152605
MPH = 0.44704


def warren_truss(n_panels=8, panel=25 * FT, depth=30 * FT, E=200e9, A=0.01, rho=7850.0, deck_mass=5000.0):
    """Warren truss with verticals: bottom chord L0..Ln (deck), top chord U1..U(n-1),
    inclined end posts, a vertical at every interior panel point, diagonals U1-L2-U3-L4-...

    Returns joint_xy, members, supports, deck_joints, joint_mass, midspan joint index.
    """
    n = n_panels
    bottom = list(range(n + 1))                   # L0..Ln
    top = {i: n + i for i in range(1, n)}         # U1..U(n-1)
    xy = [(i * panel, 0.0) for i in bottom] + [(i * panel, depth) for i in range(1, n)]
    pairs = [(i, i + 1) for i in range(n)]                            # bottom chord
    pairs += [(top[i], top[i + 1]) for i in range(1, n - 1)]          # top chord
    pairs += [(0, top[1]), (n, top[n - 1])]                           # end posts
    pairs += [(i, top[i]) for i in range(1, n)]                       # verticals
    for i in range(1, n - 1):                                         # diagonals, alternating
        pairs.append((top[i], i + 1) if i % 2 == 1 else (i, top[i + 1]))
    xy = np.array(xy)
    members = [(i, j, E, A) for i, j in pairs]
    mass = np.zeros(len(xy))
    for i, j in pairs:
        m = rho * A * float(np.hypot(*(xy[j] - xy[i])))
        mass[i] += 0.5 * m
        mass[j] += 0.5 * m
    mass[bottom] += deck_mass
    supports = [(0, "pin"), (n, "roller")]
    return xy, members, supports, bottom, mass, n // 2


def _main():
    from importlib.metadata import version

    xy, members, supports, deck, mass, mid = warren_truss()
    axles = [(o * FT, 65 * KIP) for o in (0.0, 9.0, 32.0, 41.0)]
    speed, dt = 50 * MPH, 1e-3
    span = xy[deck[-1], 0] - xy[deck[0], 0]
    t_cross = (span + axles[-1][0]) / speed
    n_steps = max(5000, math.ceil(t_cross / dt))
    mid_chord = [e for e, (i, j, _, _) in enumerate(members) if {i, j} == {mid - 1, mid}][0]
    print(f"openseespy {version('openseespy')}, OpenSees {_ops().version()}")
    print(f"truss: {len(xy)} joints, {len(members)} members, span {span:.3f} m, total mass {mass.sum():.0f} kg")
    print(f"load: 4 x 65 kip, speed {speed:.3f} m/s, crossing {t_cross:.3f} s, dt {dt} s, {n_steps} steps")

    res = {}
    for system in SYSTEMS:
        res[system] = run_moving_forces(xy, members, supports, deck, mass, axles, speed, dt, n_steps,
                                        record_joints=[mid], record_members=[mid_chord], system=system)
        r = res[system]
        print(f"  system {system:12s} {r['steps_per_s']:9.0f} steps/s  (build {r['build_s']*1e3:.1f} ms,"
              f" wall {r['wall_s']:.3f} s)")
    ref = res[FASTEST_SYSTEM]
    spread = max(np.max(np.abs(r["joint_v"] - ref["joint_v"])) for r in res.values())
    print(f"  max difference in midspan v between systems: {spread:.2e} m")

    v = ref["joint_v"][:, 0]
    k = int(np.argmin(v))
    print(f"dynamic: max midspan deflection {-v[k]*1e3:.4f} mm at t = {ref['t'][k]:.3f} s;"
          f" bottom chord L{mid-1}-L{mid} max force {ref['member_force'][:, 0].max()/1e3:.1f} kN")

    # Quasi-static reference: OpenSees unit-load influence line at the deck joints, scanned
    # over front-axle positions, then one direct static analysis at the worst position.
    gv, gn = static_influence(xy, members, supports, deck, [mid], [mid_chord])
    x_scan = np.arange(xy[deck[0], 0], xy[deck[-1], 0] + axles[-1][0] + 1e-9, 0.001)
    v_scan = deck_joint_loads(xy, deck, axles, x_scan) @ gv[:, 0]
    i = int(np.argmin(v_scan))
    f_worst = deck_joint_loads(xy, deck, axles, x_scan[i])[0]
    v_st, n_st = static_joint_loads(xy, members, supports, dict(zip(deck, f_worst)), [mid], [mid_chord])
    print(f"static: max midspan deflection {-v_st[0]*1e3:.4f} mm with front axle at x = {x_scan[i]:.3f} m"
          f" (scan {-v_scan[i]*1e3:.4f} mm); bottom chord force there {n_st[0]/1e3:.1f} kN")
    print(f"dynamic/static midspan deflection = {v[k]/v_st[0]:.4f}")


if __name__ == "__main__":
    _main()
