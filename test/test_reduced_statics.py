"""Dynamic reductions (iterated IRS, SEREP) keep the full model's statics, and their dynamic
responses are the full statics plus the reduced model's own dynamic part (issue 20).

The bridge is built here, not taken from config/: an 8-panel Pratt truss (7 m panels, 8.5 m
deep, sections differing by kind, the far plane's bottom chord lighter) with lumped joint masses
that move horizontally too, crossed by the two test cars on a track 0.6 m off the centre line (so
the two planes carry different loads). The reference is always the full model (every DOF kept).

* Static pass and a state at rest: IRS and SEREP give the full model's member forces, deflections
  and x displacements to 1e-9 of each response's peak, for wheels at joints, inside panels and off
  the centre line; Guyan (``vertical``) stays exact. On 03d72bb IRS and SEREP missed them by up
  to 23 % (27 %) of a member's peak, and the main-sign static extremes by up to 8.9 % (9.1 %):
  the reduced stiffness and slave shapes are not the static ones.
* SEREP's dynamic response is, exactly, the mode-acceleration method on the full model's lowest
  n_m modes: u = K⁻¹(F − M ü − C u̇) with ü, u̇ in those modes (checked with Rayleigh damping).
* A coupled run: the reduced models' main-sign dynamic peaks stay within 2 % of each member's
  static peak of the full model's (measured 0.69 % IRS, 0.31 % SEREP; 03d72bb: 17.4 %, 19.4 %),
  and the monolithic loop, which feeds its own state to the recorder, agrees with the partitioned
  one as closely as the full model's loops do (test_coupling.py).
"""
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from bridge_sim import coupling
from bridge_sim.analysis import simulate
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import DampingSpec, load_bridge, load_scenario
from bridge_sim.contact import ContactMap
from bridge_sim.static import static_pass
from bridge_sim.vehicles import build_fleet

ROOT = Path(__file__).resolve().parent.parent
N, PANEL, DEPTH = 8, 7.0, 8.5
REDUCED = ("vertical_irs", "vertical_modal")


def pratt_yaml():
    j = [f'  - {{id: L{i}, x: "{i * PANEL} m", y: "0 m", mass: "3000 kg"}}' for i in range(N + 1)]
    j += [f'  - {{id: U{i}, x: "{i * PANEL} m", y: "{DEPTH} m", mass: "2000 kg"}}' for i in range(1, N)]
    m = []

    def bar(a, b, kind, area):
        m.append(f'  - {{id: {len(m) + 1}, start: {a}, end: {b}, area: "{area} cm^2", kind: {kind}}}')
    for i in range(N):
        bar(f"L{i}", f"L{i + 1}", "bottom_chord", 140 + 10 * min(i, N - 1 - i))
    for i in range(1, N - 1):
        bar(f"U{i}", f"U{i + 1}", "top_chord", 180)
    for i in range(1, N):
        bar(f"U{i}", f"L{i}", "vertical", 70)
    for i in range(1, N - 1):                  # Pratt: the diagonals fall towards midspan
        a, b = (f"U{i}", f"L{i + 1}") if i < N // 2 else (f"U{i + 1}", f"L{i}")
        bar(a, b, "diagonal", 90 - 8 * abs(i - N // 2))
    bar("L0", "U1", "end_post", 180)
    bar(f"U{N - 1}", f"L{N}", "end_post", 180)
    return "\n".join(["name: Test Pratt (8 panels)", "kind: truss", 'plane_spacing: "5.5 m"',
                      'floor: {stringer_spacing: "2 m", mass: "60000 kg"}',
                      'material: {E: "200 GPa", density: "7850 kg/m^3"}', "joints:", *j, "members:", *m,
                      "supports:", "  - {joint: L0, type: pin}", f"  - {{joint: L{N}, type: roller}}",
                      "deck_joints: [" + ", ".join(f"L{i}" for i in range(N + 1)) + "]",
                      'far_plane: {areas: {"1": "120 cm^2", "2": "120 cm^2"}}',
                      "report: {members: [2, 16, 23], joints: [L4]}"]) + "\n"


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    d = tmp_path_factory.mktemp("pratt")
    (d / "pratt.yaml").write_text(pratt_yaml())
    (d / "scenario.yaml").write_text(
        "name: Test Pratt, two cars\nbridge: pratt.yaml\n"
        'tracks: [{name: main, offset: "0.6 m"}]\n'
        f"trains: [{{train: {ROOT / 'config' / 'trains' / 'test_two_cars.yaml'}, track: main}}]\n"
        'speeds: ["60 mph"]\ninitial_conditions:\n  - {name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}\n'
        'solver: {dt: "1 ms"}\noutputs: {members: all, joints: all, history: false}\n')
    return load_scenario(d / "scenario.yaml")


@pytest.fixture(scope="module")
def models(scenario):
    return {c: BridgeModel(scenario.bridge, condense=c) for c in ("none", "vertical") + REDUCED}


def assert_per_column(got, ref, what, peak=None):
    """|got − ref| ≤ 1e-9 × the peak |ref| of each column (response; default over the rows of
    ref), and 1e-9 × the largest peak for a column that is zero (a zero-force member, a support)."""
    peak = np.abs(ref).max(axis=0) if peak is None else peak
    tol = np.where(peak > 1e-6 * peak.max(), 1e-9 * peak, 1e-9 * peak.max())
    err = np.abs(got - ref).max(axis=0)
    worst = int(np.argmax(err / tol))
    assert np.all(err <= tol), f"{what}: column {worst} off by {err[worst]:.3e} (peak {peak[worst]:.3e})"


def test_the_bridge_is_reduced_and_not_trivially(models):
    """The case is a real one: every reduction keeps the 2 × 14 vertical DOFs, and IRS and SEREP
    change the static stiffness (on 03d72bb they gave other statics), Guyan does not."""
    for c in ("vertical",) + REDUCED:
        assert models[c].n == 2 * ((N + 1) + (N - 1) - 2)
    Kg = models["vertical"].K
    for c in REDUCED:
        assert np.abs(models[c].K - Kg).max() > 1e-3 * np.abs(Kg).max(), c
        np.testing.assert_allclose(models[c].K_static, Kg, rtol=0, atol=1e-9 * np.abs(Kg).max())


@pytest.mark.parametrize("condense", ("vertical",) + REDUCED)
def test_static_pass_is_the_full_models(scenario, models, condense):
    """The quasi-static pass (the denominator of every impact) of a reduced model is the full
    model's: member forces and joint deflections at every train position, and their extremes."""
    fleet, layout = build_fleet(scenario)
    ref, red = models["none"], models[condense]
    travel = coupling.travel_distance(layout, ref.deck_x)
    a = static_pass(ref, fleet, layout, travel)
    b = static_pass(red, fleet, layout, travel)
    np.testing.assert_array_equal(a.s, b.s)
    assert_per_column(b.member, a.member, "member force")
    assert_per_column(b.joint, a.joint, "joint deflection")
    for key in ("member_max", "member_min", "joint_max", "joint_min"):
        what = key.split("_")[0]
        assert_per_column(getattr(b, key)[None], getattr(a, key)[None], key, np.abs(getattr(a, what)).max(axis=0))
    # the planes carry different loads (the track is 0.6 m off the centre line, towards the far plane)
    nm = len(ref.member_ids) // 2
    assert a.member_max[nm:].max() > 1.2 * a.member_max[:nm].max()


@pytest.mark.parametrize("condense", ("vertical",) + REDUCED)
def test_response_at_rest_is_the_full_models(models, condense):
    """Wheel loads at deck joints, inside panels and off the centre line: the static solution of the
    working system, taken at rest (no rates), gives the full model's deflections, member forces and
    x displacements (every column of BridgeModel.response)."""
    full, red = models["none"], models[condense]
    x = np.array([[PANEL, 2.5 * PANEL, 3.3 * PANEL, 4 * PANEL, 6.75 * PANEL, 0.4 * PANEL]])
    lateral = np.array([0.0, 0.6, -1.2, 2.0, 0.3, -2.7])
    cm = ContactMap(full.deck_x, full.plane_spacing, lateral)
    idx, w = cm.weights(x)
    deck = np.vstack([cm.to_deck(np.eye(x.shape[1])[k:k + 1] * 1e5, idx, w) for k in range(x.shape[1])])
    deck = np.vstack([deck, deck.sum(0)])                          # each wheel alone, and all together
    got = red.response(red.static(-deck @ red.Jdeck))
    ref = full.response(full.static(-deck @ full.Jdeck))
    assert_per_column(got, ref, condense)


def test_serep_dynamics_is_the_mode_acceleration_method(scenario):
    """SEREP with the static correction: for any state in the lowest n_m modes (the reduced model's,
    exactly) and the load it is in equilibrium with, the responses are those of the full model's
    u = K⁻¹(F − M ü − C u̇), with the full model's own matrices (Rayleigh damping, 2 % at 2 and 20 Hz)."""
    damping = DampingSpec("rayleigh", 0.02, (2.0, 20.0))
    red = BridgeModel(scenario.bridge, condense="vertical_modal", damping=damping)
    full = BridgeModel(scenario.bridge, condense="none")
    wa, wb = 2 * np.pi * np.array(damping.frequencies)
    alpha, beta = 2 * 0.02 * wa * wb / (wa + wb), 2 * 0.02 / (wa + wb)
    K, M = full.K_full, full.M_full
    C = alpha * M + beta * K
    lam, Phi = sla.eigh(K, M, subset_by_index=[0, red.n - 1])
    rng = np.random.default_rng(20)
    q, qd, qdd = (rng.normal(size=(3, red.n)) / (1.0 + np.arange(red.n))) * np.array([[1e-3], [1e-2], [1e-1]])
    masters = np.flatnonzero(np.abs(red.T).sum(axis=1) == 1.0)    # the unit rows of T: the kept DOFs
    assert masters.size == red.n
    d, v, a = (Phi[masters] @ x for x in (q, qd, qdd))
    F = red.M @ a + red.C @ v + red.K @ d                          # the load on the working system
    F_full = np.zeros(full.n_full)
    F_full[masters] = F
    u = np.linalg.solve(K, F_full - M @ Phi @ qdd - C @ Phi @ qd)
    ref = full.response(u)
    got = red.response(d, rates=(v, a))
    assert_per_column(got[None], ref[None], "SEREP + static correction")
    # and the correction is doing something: the reduction's own kinematics (D through T) differ
    assert np.abs(red.T @ d - u).max() > 1e-3 * np.abs(u).max()


@pytest.fixture(scope="module")
def runs(scenario):
    out = {}
    for c in ("none",) + REDUCED:
        m = BridgeModel(scenario.bridge, condense=c, damping=scenario.damping)
        out[c] = simulate(scenario, model=m)[0]
    return out


@pytest.mark.parametrize("condense", REDUCED)
def test_reduced_run_keeps_the_full_statics_and_dynamics(runs, condense):
    """60 mph, bounce and roll, dt = 1 ms (the same for every model): the static side is the full
    model's exactly, and the dynamic peaks of each member's main sign are within 2 % of its static
    peak (the dynamic part the reduction leaves: docs/scenarios.md)."""
    a, b = runs["none"], runs[condense]
    assert a.dt == b.dt and a.n_steps == b.n_steps
    for key in ("member_max", "member_min", "joint_max", "joint_min"):
        what = key.split("_")[0]
        scale = np.maximum(np.abs(a.static[f"{what}_max"]), np.abs(a.static[f"{what}_min"]))
        assert_per_column(b.static[key][None], a.static[key][None], key, scale)
    peak = np.maximum(np.abs(a.static["member_max"]), np.abs(a.static["member_min"]))
    live = peak > 0.1 * peak.max()
    main_max = np.abs(a.static["member_max"]) >= np.abs(a.static["member_min"])
    dyn = {r: np.where(main_max, x.dynamic["member_max"], x.dynamic["member_min"]) for r, x in (("a", a), ("b", b))}
    err = np.abs(dyn["b"] - dyn["a"])[live] / peak[live]
    incr = np.abs(dyn["a"] - np.where(main_max, a.static["member_max"], a.static["member_min"]))[live] / peak[live]
    print(f"\n{condense}: main-sign dynamic peaks within {100 * err.max():.3f} % of the static peak "
          f"(largest dynamic increment {100 * incr.max():.1f} %)")
    assert incr.max() > 0.05                    # there is a dynamic part to get right
    assert err.max() < 0.02


def test_monolithic_records_the_corrected_response(scenario):
    """The monolithic loop feeds the recorder its own velocities and accelerations: with IRS it
    agrees with the partitioned loop as the full model's loops do (test_coupling.py: 0.5 %)."""
    m = BridgeModel(scenario.bridge, condense="vertical_irs", damping=scenario.damping)
    part = simulate(scenario, model=m)[0]
    scenario.solver.coupling = "monolithic"
    try:
        mono = simulate(scenario, model=m)[0]
    finally:
        scenario.solver.coupling = "partitioned"
    for what in ("member", "joint"):
        peak = np.maximum(np.abs(part.dynamic[f"{what}_max"]), np.abs(part.dynamic[f"{what}_min"]))
        moving = peak > 1e-12 * peak.max()
        d = np.maximum(np.abs(part.dynamic[f"{what}_max"] - mono.dynamic[f"{what}_max"]),
                       np.abs(part.dynamic[f"{what}_min"] - mono.dynamic[f"{what}_min"]))
        assert np.max(d[moving] / peak[moving]) < 0.005, what


def test_recorder_and_response_need_the_rates_of_a_reduced_model(models):
    """A dynamically condensed model's recorder refuses a state without its rates (it would record
    the state as if at rest), and records what BridgeModel.response gives, to the bit."""
    red = models["vertical_irs"]
    nm, nj = len(red.member_ids), len(red.joint_ids)
    rec = coupling.Recorder(red, 2, 3, np.arange(nm), np.arange(nj), True)
    rng = np.random.default_rng(3)
    D, V, A = (rng.normal(size=(2, red.n)) * s for s in (1e-3, 1e-2, 1e-1))
    with pytest.raises(ValueError, match="velocities and accelerations"):
        rec.record(0, 0.0, D, np.ones(2, bool))
    rec.record(1, 0.001, D, np.ones(2, bool), rates=(V, A))
    want = red.response(D, nj + nm, rates=(V, A))
    np.testing.assert_array_equal(rec.env_max, want)
    np.testing.assert_array_equal(rec.member[1], want[:, nj:])
    assert np.abs(want - red.response(D, nj + nm)).max() > 0      # the rates do count


def test_ros_response_of_a_reduced_model(models):
    """The bridge node's BridgeResponse of a dynamically condensed model carries the corrected
    responses, and is refused without the rates."""
    pytest.importorskip("bridge_sim_msgs")
    from rclpy.serialization import deserialize_message
    from bridge_sim.ros import messages as M
    red = models["vertical_modal"]
    out = M.ResponseOut(red, 0.001)
    rng = np.random.default_rng(4)
    D, V, A = (rng.normal(size=red.n) * s for s in (1e-3, 1e-2, 1e-1))
    with pytest.raises(ValueError, match="velocities and accelerations"):
        out.fill(1, D)
    defl, _, force, _ = M.response_arrays(deserialize_message(bytes(out.fill(1, D, (V, A))), out.type))
    defl_ref, _, force_ref, _ = red.split_response(red.response(D, rates=(V, A)))
    np.testing.assert_array_equal(defl, defl_ref)
    np.testing.assert_array_equal(force, force_ref)
