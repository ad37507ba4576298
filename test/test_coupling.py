"""Partitioned against monolithic coupling (R-447 eq. 6) on config/scenarios/test_warren.yaml, rest
on rigid ground before the span, and the static pass against hand influence lines.
"""
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim import coupling
from bridge_sim.analysis import simulate
from bridge_sim.config import load_scenario
from bridge_sim.static import static_pass
from bridge_sim.vehicles import G_ACC

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "config" / "scenarios" / "test_warren.yaml"
BRIDGE = ROOT / "config" / "bridges" / "test_warren.yaml"
TRAIN = ROOT / "config" / "trains" / "test_two_cars.yaml"
ONE_AXLE = Path(__file__).resolve().parent / "fixtures" / "one_axle.yaml"
FT = 0.3048


def run(coupling_name, ic_name, speeds=None, dt=None):
    s = load_scenario(SCENARIO, speeds=speeds)
    s.solver.coupling = coupling_name
    if dt is not None:
        s.solver.dt = dt
    ic = next(i for i in s.initial_conditions if i.name == ic_name)
    return simulate(s, ic=ic)


def peak_difference(a, b):
    """Largest difference of the dynamic extremes (both signs) over all members and over all joints,
    each relative to that member's (joint's) peak magnitude."""
    out = {}
    for what in ("member", "joint"):
        peak = np.maximum(np.abs(b.dynamic[f"{what}_max"]), np.abs(b.dynamic[f"{what}_min"]))
        moving = peak > 1e-12 * peak.max()                  # support joints never move
        d = np.maximum(np.abs(a.dynamic[f"{what}_max"] - b.dynamic[f"{what}_max"]),
                       np.abs(a.dynamic[f"{what}_min"] - b.dynamic[f"{what}_min"]))
        out[what] = float(np.max(d[moving] / peak[moving]))
    return out


@pytest.fixture(scope="module")
def default_dt_runs():
    return {(c, ic): run(c, ic) for c in ("partitioned", "monolithic") for ic in ("none", "bounce_roll")}


@pytest.mark.parametrize("ic", ["none", "bounce_roll"])
def test_partitioned_matches_monolithic(default_dt_runs, ic):
    part, mono = default_dt_runs[("partitioned", ic)], default_dt_runs[("monolithic", ic)]
    assert [r.speed for r in part] == [r.speed for r in mono]
    for a, b in zip(part, mono):
        assert a.dt == b.dt and a.n_steps == b.n_steps
        d = peak_difference(a, b)
        print(f"\n{ic} {a.speed_label}: partitioned vs monolithic, members {d['member']:.2e}, joints {d['joint']:.2e}")
        assert d["member"] < 0.005 and d["joint"] < 0.005
        np.testing.assert_allclose(a.static["member_max"], b.static["member_max"], rtol=1e-12)
        # the dynamics are really there: the runs are not just the static pass
        assert np.nanmax(a.impact["member_gov"]) > 0.02


def test_initial_conditions_matter(default_dt_runs):
    """The bounce/roll initial condition changes the response (so the comparison above covers it)."""
    a, b = default_dt_runs[("partitioned", "none")][0], default_dt_runs[("partitioned", "bounce_roll")][0]
    assert peak_difference(a, b)["member"] > 0.02


def test_difference_shrinks_with_dt(default_dt_runs):
    """Quartering dt cuts the partitioned-monolithic difference by at least 3 (60 mph, bounce/roll)."""
    part = default_dt_runs[("partitioned", "bounce_roll")][1]
    mono = default_dt_runs[("monolithic", "bounce_roll")][1]
    assert part.speed_label == "60 mph"
    d1 = peak_difference(part, mono)
    fine = {c: run(c, "bounce_roll", speeds=["60 mph"], dt=part.dt / 4)[0] for c in ("partitioned", "monolithic")}
    d4 = peak_difference(fine["partitioned"], fine["monolithic"])
    print(f"\ndt {part.dt:.3e}: {d1}; dt/4: {d4}; ratios "
          f"{d1['member'] / d4['member']:.2f}, {d1['joint'] / d4['joint']:.2f}")
    assert d1["member"] >= 3 * d4["member"]
    assert d1["joint"] >= 3 * d4["joint"]


@pytest.mark.parametrize("coupling_name", ["partitioned", "monolithic"])
@pytest.mark.parametrize("integrator", ["newmark", "central_difference"])
def test_rest_on_rigid_ground(tmp_path, coupling_name, integrator):
    """A train that starts 30 m before the span stays exactly at rest (static equilibrium on rigid
    ground, contact force = static wheel load) until its first wheel reaches the span, and the
    bridge does not move; the bounce/roll initial condition is only applied on entry."""
    data = yaml.safe_load(SCENARIO.read_text())
    data["bridge"] = str(BRIDGE)
    data["trains"] = [{"train": str(TRAIN), "track": "main", "start": "-30 m"}]
    data["speeds"] = ["60 mph"]
    data["solver"] = {"coupling": coupling_name, "integrator": integrator}
    data["outputs"] = {"members": "all", "joints": "all", "history": True, "vehicle_history": True}
    path = tmp_path / "approach.yaml"
    path.write_text(yaml.safe_dump(data))
    s = load_scenario(path)
    res = simulate(s, ic=s.initial_conditions[1])[0]
    h = res.history
    v = res.speed
    before = h["t"] < 30.0 / v - 1e-9
    assert before.sum() > 100
    assert np.all(h["vehicle_state"][before] == 0.0)
    assert np.all(h["joint_deflection"][before] == 0.0)
    assert np.all(h["member_force"][before] == 0.0)
    static = 100000.0 * G_ACC / 8 + 1000.0 * G_ACC        # body weight per wheel + unsprung weight
    np.testing.assert_allclose(h["contact_force"][before], static, rtol=1e-6)   # float32 history
    # ...and afterwards the span and the vehicles do move (the initial condition is applied on entry)
    assert np.abs(h["vehicle_state"][~before]).max() > 0.001
    assert np.abs(h["joint_deflection"][~before]).max() > 0.001


# ---------------------------------------------------------------- static pass
def hand_influence():
    """Member forces (N per N of downward load) of one plane for a unit load at each deck joint,
    by the method of sections; and the joints' deflection by virtual work."""
    raw = yaml.safe_load(BRIDGE.read_text())
    L, h, panel = 100 * FT, 20 * FT, 25 * FT
    xs = np.arange(5) * panel
    sin = h / np.hypot(panel / 2, h)

    def M(x, a):                                     # simple-beam moment at x, unit load at a
        return (1 - a / L) * x - max(0.0, x - a)

    def V(p, a):                                     # shear in panel p (between xs[p] and xs[p+1])
        return (1 - a / L) - (1.0 if a <= xs[p] + 1e-12 else 0.0)

    members = {}
    for a_i, a in enumerate(xs):
        f = {}
        for i in range(4):                           # bottom chords 1-4: moment about the top joint above
            f[str(i + 1)] = M(xs[i] + panel / 2, a) / h
        for i in range(3):                           # top chords 5-7: moment about the bottom joint below
            f[str(i + 5)] = -M(xs[i + 1], a) / h
        for p in range(4):                           # in panel p: rising member (bottom-left to top-right)
            rising, falling = str(8 + 2 * p), str(9 + 2 * p)      # 8/9, 10/11, 12/13, 14/15
            f[rising] = -V(p, a) / sin
            f[falling] = V(p, a) / sin
        members[a_i] = f
    ids = [str(m["id"]) for m in raw["members"]]
    N = np.array([[members[k][i] for i in ids] for k in range(5)])     # (deck joint, member)
    jid = {str(j["id"]): (float(j["x"].split()[0]) * FT, float(j["y"].split()[0]) * FT) for j in raw["joints"]}
    Lm = np.array([np.hypot(*np.subtract(jid[str(m["end"])], jid[str(m["start"])])) for m in raw["members"]])
    E = 29000 * 6.894757293168361e6
    A = np.array([float(m["area"].split()[0]) * 0.0254**2 for m in raw["members"]])
    flex = (N * Lm / (E * A)) @ N.T                  # deck-joint deflection per unit deck load (virtual work)
    return ids, N, flex


@pytest.mark.parametrize("offset_ft", [0.0, 2.0])
def test_static_pass_single_axle(tmp_path, offset_ft):
    """One moving_force axle: the static envelope is the hand influence-line extreme (the lines are
    linear between panel points, so the extremes are at joints) times the plane's lever share."""
    data = {"name": "one axle", "bridge": str(BRIDGE), "tracks": [{"name": "t", "offset": f"{offset_ft} ft"}],
            "trains": [{"train": str(ONE_AXLE), "track": "t"}], "speeds": ["40 mph"]}
    path = tmp_path / "axle.yaml"
    path.write_text(yaml.safe_dump(data))
    s = load_scenario(path)
    case = coupling.setup(s)
    st = static_pass(case.model, case.fleet, case.layout, case.travel)
    F = yaml.safe_load(ONE_AXLE.read_text())["vehicle_types"]["axle"]["axle_loads"][0]
    far = (offset_ft * FT + 10 * FT) / (20 * FT)            # λ = (y + c/2)/c, c = 20 ft
    ids, N, flex = hand_influence()
    model = case.model
    nm = len(ids)
    assert model.member_ids[:nm] == ids
    for plane, share in ((0, 1 - far), (1, far)):
        sl = slice(plane * nm, (plane + 1) * nm)
        np.testing.assert_allclose(st.member_max[sl], share * F * np.maximum(N.max(0), 0), rtol=1e-9, atol=1e-6 * F)
        np.testing.assert_allclose(st.member_min[sl], share * F * np.minimum(N.min(0), 0), rtol=1e-9, atol=1e-6 * F)
        # deck-joint deflections: the maximum of the virtual-work influence line
        rows = [plane * 9 + model.joint_ids.index(j) for j in ("1", "2", "3", "4", "5")]
        np.testing.assert_allclose(st.joint_max[rows], share * F * flex.max(0), rtol=1e-9, atol=1e-15)
    # a worked number: bottom chord 2 peaks with the axle at midspan: N = M(37.5 ft)/h = (½ · 37.5 ft)/20 ft per unit load
    assert st.member_max[ids.index("2")] == pytest.approx((1 - far) * F * (37.5 * 50 / 100) / 20, rel=1e-9)
