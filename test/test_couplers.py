"""Couplers between adjacent car bodies (R-447 §2.2, bridge_sim/couplers.py).

* Two identical cars on rigid ground joined by a stiff universal joint have the free-vibration
  frequencies of the joined system, worked out by hand below (mirror-symmetric modes carry no
  coupler force; the antisymmetric one is constrained to y = e·φ).
* Partitioned coupling (exact coupler forces in the vehicle step) equals monolithic (eq. 6 with
  k_c Cᵀ C) on the test Warren truss.
* Bad input gets the one-line error.
"""
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.linalg import block_diag

from bridge_sim import coupling
from bridge_sim.analysis import simulate
from bridge_sim.case import Case
from bridge_sim.config import InitialCondition, load_scenario
from bridge_sim.errors import InputError
from bridge_sim.vehicles import VehicleComponent, entry_steps

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "config" / "scenarios" / "test_warren.yaml"
BRIDGE = ROOT / "config" / "bridges" / "test_warren.yaml"
TRAIN = ROOT / "config" / "trains" / "test_two_cars.yaml"
FT, LBF_IN = 0.3048, 175.126835


def coupled_scenario(tmp_path, stiffness=None, couplers="universal_joint", damping=True, integrator="newmark",
                     ramp=None):
    train = yaml.safe_load(TRAIN.read_text())
    train["couplers"] = couplers
    if stiffness is not None:
        train["coupler_stiffness"] = stiffness
    if not damping:
        train["vehicle_types"]["car"]["damping"] = "0 lbf*s/in"
    (tmp_path / "train.yaml").write_text(yaml.safe_dump(train))
    sc = yaml.safe_load(SCENARIO.read_text())
    sc["bridge"] = str(BRIDGE)
    sc["trains"] = [{"train": str(tmp_path / "train.yaml"), "track": "main"}]
    sc["speeds"] = ["60 mph"]
    sc["solver"] = {"integrator": integrator, **({} if ramp is None else {"coupler_ramp": ramp})}
    sc["outputs"] = {"members": "all", "joints": "all"}
    (tmp_path / "scenario.yaml").write_text(yaml.safe_dump(sc))
    return tmp_path / "scenario.yaml"


def hand_frequencies():
    """ω (rad/s) of two test cars joined rigidly, from test_two_cars.yaml by hand.

    Per car: m, I; 8 wheels of stiffness k at l = ±20 ft (axles 0 and 6 ft) and ±(20 − 6) ft... the
    axles are at 0, 6, 40, 46 ft, centroid 23 ft, so l = 23, 17, −17, −23 ft, two wheels each.
    Bounce K_b = 8k, pitch K_p = 2k Σ l², no bounce–pitch coupling (symmetric car).
    Coupler points midway in the 8 ft gap: e = 23 + 4 = 27 ft from each centroid.
      mirror-symmetric (y1 = y2, φ1 = −φ2): δ = 0, no coupler force: ω_b² = K_b/m, ω_p² = K_p/I;
      antisymmetric (y1 = −y2 = y, φ1 = φ2 = φ) with δ = 2(y − eφ) = 0: y = eφ, one DOF,
      T = (m e² + I) φ̇², V = (K_b e² + K_p) φ²  ->  ω_a² = (K_b e² + K_p) / (m e² + I).
    """
    m, I, k = 1.0e5, 2.0e7, 11200 * LBF_IN
    lever = np.array([23.0, 17.0, -17.0, -23.0]) * FT
    Kb, Kp = 8 * k, 2 * k * np.sum(lever ** 2)
    e = 27.0 * FT
    return {"bounce": np.sqrt(Kb / m), "pitch": np.sqrt(Kp / I), "antisymmetric": np.sqrt((Kb * e ** 2 + Kp) / (m * e ** 2 + I))}


def free_vibration(path, q0, periods=6, steps_per_period=800, omega=1.0):
    """Bodies of the scenario's train on rigid ground (w = 0) from displacement q0 (3V), at rest."""
    case = Case(str(path))
    s = case.setup
    dt = 2 * np.pi / omega / steps_per_period
    comp = VehicleComponent(s.fleet, s.layout, "newmark", dt, s.speeds, None, s.entry_x)
    nw = s.layout.n_wheels
    zero = tuple(np.zeros((1, nw)) for _ in range(3))
    comp.start(zero)
    comp.state[0][0] = q0
    comp.integ.reset_acceleration(comp.state, comp.couplers.body_force(comp.state[0]))
    out = [comp.state[0][0].copy()]
    for _ in range(periods * steps_per_period):
        comp.step(zero)
        out.append(comp.state[0][0].copy())
    return dt, np.array(out), comp


def measured_omega(t, x):
    """Angular frequency from the zero crossings of x(t) (linear interpolation between samples)."""
    s = np.sign(x)
    i = np.flatnonzero(s[:-1] * s[1:] < 0)
    tz = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    half = np.diff(tz).mean()
    return np.pi / half


@pytest.mark.parametrize("mode", ["bounce", "pitch", "antisymmetric"])
def test_two_cars_joined_have_the_hand_frequencies(tmp_path, mode):
    w = hand_frequencies()[mode]
    path = coupled_scenario(tmp_path, stiffness="1e12 N/m", damping=False)
    e = 27.0 * FT
    phi = 1e-3
    q0 = {"bounce": [0.01, 0, 0, 0.01, 0, 0],
          "pitch": [0, phi, 0, 0, -phi, 0],
          "antisymmetric": [e * phi, phi, 0, -e * phi, phi, 0]}[mode]
    dt, q, comp = free_vibration(path, np.array(q0, float), omega=w)
    t = dt * np.arange(q.shape[0])
    got = measured_omega(t, q[:, 1] if mode != "bounce" else q[:, 0])
    # Newmark's period error at 800 steps a period is (ω dt)² / 12 = 5e-6; the coupler is 1e12 N/m
    print(f"\n{mode}: hand {w:.6f} rad/s, simulated {got:.6f} rad/s, error {got / w - 1:.2e}")
    assert got == pytest.approx(w, rel=5e-5)
    # the joint holds: the coupler points move together, but for the stretch λ/k_c of a 1e12 N/m spring
    delta = q @ comp.couplers.C.T
    assert np.max(np.abs(delta)) < 1e-4 * np.max(np.abs(q))
    if mode == "antisymmetric":     # the spring law of the joint: λ = k_c δ
        np.testing.assert_allclose(comp.coupler_force[0], 1e12 * delta[-1], rtol=1e-6)
    else:                           # no coupler force in the mirror-symmetric modes (round-off only)
        assert np.max(np.abs(comp.coupler_force)) < 1e-6 * 1e5 * 9.81


def test_uncoupled_antisymmetric_motion_is_not_a_mode(tmp_path):
    """Without couplers the cars are independent: the 'antisymmetric' start splits into bounce and
    pitch (so the test above really sees the joint)."""
    path = coupled_scenario(tmp_path, couplers="none", damping=False)
    w = hand_frequencies()
    case = Case(str(path))
    assert case.setup.fleet.couplers is None
    e, phi = 27.0 * FT, 1e-3
    s = case.setup
    dt = 2 * np.pi / w["antisymmetric"] / 800
    comp = VehicleComponent(s.fleet, s.layout, "newmark", dt, s.speeds, None, s.entry_x)
    zero = tuple(np.zeros((1, s.layout.n_wheels)) for _ in range(3))
    comp.start(zero)
    comp.state[0][0] = [e * phi, phi, 0, -e * phi, phi, 0]
    comp.integ.reset_acceleration(comp.state, np.zeros((1, 6)))
    for _ in range(200):
        comp.step(zero)
    y, p = comp.state[0][0, 0], comp.state[0][0, 1]
    assert abs(y - e * p) > 0.05 * abs(e * phi)      # y = eφ no longer holds


def peak_difference(a, b):
    out = {}
    for what in ("member", "joint"):
        peak = np.maximum(np.abs(b.dynamic[f"{what}_max"]), np.abs(b.dynamic[f"{what}_min"]))
        moving = peak > 1e-12 * peak.max()
        d = np.maximum(np.abs(a.dynamic[f"{what}_max"] - b.dynamic[f"{what}_max"]),
                       np.abs(a.dynamic[f"{what}_min"] - b.dynamic[f"{what}_min"]))
        out[what] = float(np.max(d[moving] / peak[moving]))
    return out


@pytest.fixture(scope="module")
def coupled_runs(tmp_path_factory):
    path = coupled_scenario(tmp_path_factory.mktemp("coupled"))
    runs = {}
    for name in ("partitioned", "monolithic"):
        s = load_scenario(path)
        s.solver.coupling = name
        runs[name] = simulate(s, ic=s.initial_conditions[1])[0]
    s = load_scenario(coupled_scenario(tmp_path_factory.mktemp("free"), couplers="none"))
    runs["uncoupled"] = simulate(s, ic=s.initial_conditions[1])[0]
    return runs


def test_partitioned_equals_monolithic_with_couplers(coupled_runs):
    d = peak_difference(coupled_runs["partitioned"], coupled_runs["monolithic"])
    print(f"\ncoupled, partitioned vs monolithic: members {d['member']:.2e}, joints {d['joint']:.2e}")
    assert d["member"] < 0.005 and d["joint"] < 0.005      # the tolerance of test_coupling's uncoupled runs


def test_couplers_change_the_response(coupled_runs):
    """Joined cars move differently from free ones (the joint transfers force, and takes the jump
    of each car's entry): the answer moves."""
    d = peak_difference(coupled_runs["partitioned"], coupled_runs["uncoupled"])
    assert d["member"] > 0.01


def test_partitioned_equals_monolithic_with_the_jump_taken_at_once(tmp_path):
    """solver.coupler_ramp: 0 (each entry's jump on the joint at once): the same agreement."""
    path = coupled_scenario(tmp_path, ramp="0 m")
    runs = {}
    for name in ("partitioned", "monolithic"):
        s = load_scenario(path)
        s.solver.coupling = name
        runs[name] = simulate(s, ic=s.initial_conditions[1])[0]
    d = peak_difference(runs["partitioned"], runs["monolithic"])
    print(f"\ncoupled, jump at once, partitioned vs monolithic: members {d['member']:.2e}, joints {d['joint']:.2e}")
    assert d["member"] < 0.005 and d["joint"] < 0.005


def ramped_runs(tmp_path, stiffness, ramps):
    """Peak responses of the coupled test case (60 mph, bounce and roll) for each ramp (m)."""
    path = coupled_scenario(tmp_path, stiffness=stiffness)
    out = []
    for ramp in ramps:
        s = load_scenario(path)
        s.solver.coupler_ramp = ramp
        out.append(simulate(s, ic=s.initial_conditions[1])[0])
    return out


def test_a_short_ramp_converges_to_the_jump_at_once(tmp_path):
    """As the ramp shortens the response tends to the jump's at once: halving a ramp of 16 steps of
    travel down to 2 at least halves the change of every peak each time (first order or better), and
    a ramp of one step or less is the jump at once, to the bit. A 2e8 N/m joint (a spring whose own
    period, about 85 ms, the steps resolve: its response to the jump is itself converged)."""
    s = coupling.setup(load_scenario(coupled_scenario(tmp_path)))
    travel = float(s.speeds[0]) * s.dt                      # m per step
    steps = [16, 8, 4, 2]
    ref, half, one, *ramped = ramped_runs(tmp_path, "2e8 N/m", [0.0, 0.5 * travel, travel] + [k * travel for k in steps])
    for r in (half, one):
        for key in ("member_max", "member_min", "joint_max", "joint_min"):
            assert np.array_equal(r.dynamic[key], ref.dynamic[key])
    d = [peak_difference(r, ref) for r in ramped]
    for what in ("member", "joint"):
        print(f"\n{what}s, ramp of {steps} steps: change of the peaks {[f'{x[what]:.2e}' for x in d]}")
        assert d[0][what] > 1e-3                              # the ramp does something
        for longer, shorter in zip(d, d[1:]):
            assert shorter[what] < 0.5 * longer[what]


def test_the_ramp_frees_a_stiff_joint_from_its_stiffness(tmp_path):
    """Why a stiff joint takes up an entry's jump over a ramp by default: the jump at once rings the
    joint in its own mode (about 100 Hz for the default stiffness, on this truss among the bridge's),
    so the peaks depend on a stiffness that only stands for 'rigid' (here by more than 10 % between
    the default and 1e12 N/m); over the default 1.5 m ramp the joint's mode is not excited and the
    two agree within 0.5 %."""
    from bridge_sim.config import COUPLER_RAMP
    (tmp_path / "default").mkdir(), (tmp_path / "stiffer").mkdir()
    default = ramped_runs(tmp_path / "default", None, [0.0, COUPLER_RAMP])
    stiffer = ramped_runs(tmp_path / "stiffer", "1e12 N/m", [0.0, COUPLER_RAMP])
    at_once, ramped = (peak_difference(a, b)["member"] for a, b in zip(default, stiffer))
    print(f"\ndefault vs 1e12 N/m joint, member peaks: jump at once {at_once:.3f}, over the ramp {ramped:.4f}")
    assert at_once > 0.1
    assert ramped < 0.005


@pytest.mark.parametrize("value, problem", [
    ("-1 m", "must not be negative"),
    ("2 kg", "not a length"),
    ("fast", "cannot read 'fast' as a length"),
    ([1, 2], "expected a length"),
])
def test_bad_coupler_ramp_is_refused(tmp_path, value, problem):
    path = coupled_scenario(tmp_path, ramp=value)
    with pytest.raises(InputError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: solver.coupler_ramp: ") and problem in str(e.value)
    assert "\n" not in str(e.value)


def test_coupler_ramp_without_couplers_is_refused(tmp_path):
    path = coupled_scenario(tmp_path, couplers="none", ramp="1 m")
    with pytest.raises(InputError, match=r"solver.coupler_ramp: given, but no train has couplers"):
        load_scenario(path)


def test_monolithic_stiffness_has_the_coupler_block(tmp_path):
    path = coupled_scenario(tmp_path, stiffness="2e8 N/m")
    fleet = Case(str(path)).setup.fleet
    Kc = fleet.couplers.stiffness_matrix(2, fleet.active)
    e = 27.0 * FT
    # δ = y1 − e φ1 − (y2 + e φ2): k_c [1, −e, 0, −1, −e, 0]ᵀ [1, −e, 0, −1, −e, 0]
    c = np.array([1.0, -e, 0.0, -1.0, -e, 0.0])
    np.testing.assert_allclose(Kc, 2e8 * np.outer(c, c), rtol=1e-12)


@pytest.mark.parametrize("change, key", [
    ({"couplers": "chain"}, "couplers"),
    ({"coupler_stiffness": "1e8 N/m"}, "coupler_stiffness"),
    ({"couplers": "universal_joint", "coupler_stiffness": "-5 N/m"}, "coupler_stiffness"),
])
def test_bad_coupler_keys(tmp_path, change, key):
    train = yaml.safe_load(TRAIN.read_text())
    train.update(change)
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(train))
    from bridge_sim.config import load_train
    with pytest.raises(InputError) as e:
        load_train(path)
    assert key in str(e.value) and "train.yaml" in str(e.value)


def test_couplers_refuse_central_difference(tmp_path):
    s = load_scenario(coupled_scenario(tmp_path, integrator="central_difference"))
    with pytest.raises(InputError, match="newmark"):
        coupling.setup(s)


def test_each_coupled_vehicle_gets_its_initial_condition_at_its_own_entry(tmp_path):
    """R-447 §5: the initial conditions "were specified at the time of the entry of each vehicle on
    the span", couplers or not: a coupled car gets them when its own first axle enters, the step it
    gets them at without couplers (in a vehicle node's share of the train too)."""
    (tmp_path / "c").mkdir(), (tmp_path / "f").mkdir()
    coupled = Case(str(coupled_scenario(tmp_path / "c")), "60 mph", "bounce_roll")
    free = Case(str(coupled_scenario(tmp_path / "f", couplers="none")), "60 mph", "bounce_roll")
    s = free.setup
    entry = entry_steps(s.layout, s.speeds, s.dt, s.entry_x)[0]
    # by hand: car 2's first axle is 46 + 8 ft behind car 1's, which starts on the span's first joint
    assert list(entry) == [0, int(np.ceil(54 * FT / (s.speeds[0] * s.dt) - 1e-9))]
    for case in (coupled, free):
        assert list(case.vehicle_component([0, 1]).entry_step[0]) == list(entry)
        assert [int(case.vehicle_component([v]).entry_step[0, 0]) for v in (0, 1)] == list(entry)


def rigid_ground_cars(tmp_path, stiffness, ic):
    """The two test cars without dampers on rigid ground (w = 0), coupled by `stiffness`, taking up an
    entry's jump at once (couplers.Couplers.ramp = 0), one component; and their zero kinematics."""
    s = Case(str(coupled_scenario(tmp_path, stiffness=stiffness, damping=False))).setup
    s.fleet.couplers.ramp = 0.0
    comp = VehicleComponent(s.fleet, s.layout, "newmark", s.dt, s.speeds, ic, s.entry_x)
    zero = tuple(np.zeros((1, s.layout.n_wheels)) for _ in range(3))
    comp.start(zero)
    return comp, zero


def coupled_step(comp, zero):
    """VehicleComponent.step in its three parts (couplers.py), through calls the base commit has too;
    returns λ at n after the entries of step n (taken in the free step), before the step to n+1."""
    comp.free_step(zero)
    at_n = comp.coupler_force.copy()
    points = np.empty((comp.S, comp.couplers.count, 2))
    comp.part.scatter(comp.coupler_points(), points)
    comp.finish_step(comp.couplers.forces(points))
    return at_n


def test_a_trailing_car_entering_stretches_its_coupler_by_its_offset(tmp_path):
    """When the second car enters, its front coupler point (on its centreline, 27 ft ahead of its
    centroid) drops by the imposed bounce plus the lever times the pitch, and the first car's rear
    point does not move: λ = k_c δ jumps by −k_c (bounce + 27 ft · pitch) at once (hand statics of
    the spring; roll moves no coupler point)."""
    k_c, bounce, pitch = 2.0e8, -0.5 * 0.0254, 0.004
    ic = InitialCondition("ic", bounce=bounce, pitch=pitch, roll=0.04)
    comp, zero = rigid_ground_cars(tmp_path, f"{k_c} N/m", ic)
    n_in = int(entry_steps(comp.layout, comp.speeds, comp.dt, comp.entry_x)[0, 1])   # the second car's own entry
    assert n_in > 10
    for n in range(n_in):
        coupled_step(comp, zero)
    before = comp.coupler_force.copy()
    at_entry = coupled_step(comp, zero)
    expected = -k_c * (bounce + 27.0 * FT * pitch)
    print(f"\nλ before {before[0, 0]:.6e} N, after the second car's entry {at_entry[0, 0]:.6e} N, jump "
          f"{at_entry[0, 0] - before[0, 0]:.6e} N, by hand {expected:.6e} N")
    assert at_entry[0, 0] - before[0, 0] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("stiffness", ["2e8 N/m", None])
def test_energy_jumps_by_the_hand_value_at_each_entry_and_is_kept_between(tmp_path, stiffness):
    """Undamped cars on rigid ground, with a soft and the default stiff joint: average-acceleration
    Newmark keeps E = ½vᵀMv + ½qᵀ(K + k_c CᵀC)q exactly between entries, and at the second car's
    entry E jumps by ΔqᵀKq + ½ΔqᵀKΔq (its imposed offset Δq, the velocities unchanged), the joint's
    share included. A car whose acceleration were not made consistent with the new coupler force
    (the first car, which does not enter) would break the balance after the jump."""
    ic = InitialCondition("ic", bounce=-0.5 * 0.0254, pitch=0.002, roll=0.04)
    comp, zero = rigid_ground_cars(tmp_path, stiffness, ic)
    f = comp.fleet
    M, K = block_diag(*f.M), block_diag(*f.K) + f.couplers.stiffness_matrix(2, f.active)
    n_in = int(entry_steps(comp.layout, comp.speeds, comp.dt, comp.entry_x)[0, 1])   # the second car's own entry
    E, q_in = [], None
    for n in range(2 * n_in):
        d, v = comp.state[0][0], comp.state[1][0]
        E.append(0.5 * v @ M @ v + 0.5 * d @ K @ d)
        if n == n_in:
            q_in = d.copy()                      # the state at the second car's entry, before its offset
        coupled_step(comp, zero)
    E = np.array(E)
    dq = np.zeros(6)
    dq[3:] = np.where(f.active[1], [ic.bounce, ic.pitch, ic.roll], 0.0)
    jump = dq @ K @ q_in + 0.5 * dq @ K @ dq
    q0 = np.where(f.active[0], [ic.bounce, ic.pitch, ic.roll], 0.0)
    E0 = 0.5 * q0 @ K[:3, :3] @ q0                # the first car's offset at step 0, the second at rest
    print(f"\nE0 {E0:.6e} J, jump at the second entry {jump:.6e} J (by hand), "
          f"drift before {np.ptp(E[1:n_in + 1]) / E0:.1e}, after {np.ptp(E[n_in + 1:]) / E0:.1e}")
    assert E[1:n_in + 1] == pytest.approx(np.full(n_in, E0), rel=1e-9)
    assert E[n_in + 1:] == pytest.approx(np.full(E.size - n_in - 1, E0 + jump), rel=1e-9)
    assert abs(jump) > 0.1 * E0                  # the second entry really adds energy


def three_car_scenario(tmp_path):
    """The coupled scenario with a three-car train (two couplers: the middle car has both points)."""
    path = coupled_scenario(tmp_path)
    train = yaml.safe_load((tmp_path / "train.yaml").read_text())
    train["consist"][0]["count"] = 3
    (tmp_path / "train.yaml").write_text(yaml.safe_dump(train))
    return path


def split_run(case, order=None):
    """The nodes' protocol in process: one exchange sender and one vehicle end per vehicle
    (Case.vehicle_end, as every vehicle node builds it), the coupler points of every vehicle handed
    to every other end (in `order`), then the forces. Returns the histories (D, bodies, contact)."""
    ex = case.exchange()
    V = len(case.vehicle_ids)
    ends = [case.vehicle_end([v]) for v in range(V)]
    order = list(range(V)) if order is None else order
    D, body, contact = [], [], []
    for n in range(case.n_steps + 1):
        cf = [end.take(n, ex.kinematics(v)) for v, end in enumerate(ends)]
        D.append(ex.displacement[0].copy())
        body.append(np.concatenate([end.component.state[0][0] for end in ends]))
        contact.append(np.concatenate([c[0] for c in cf]))
        if n == case.n_steps:
            break
        points = {}
        for v in order:
            points.update(ends[v].free())
        for v in order:
            for u, z in points.items():
                if u not in ends[v].own:
                    ends[v].put_points(u, n, z)
        for v in order:
            ex.put(v, n, ends[v].give())
        ex.advance()
    return np.array(D), np.array(body), np.array(contact)


def whole_run(case):
    """The in-process partitioned loop's step (coupling.run_partitioned): one end holds every vehicle."""
    ex = case.exchange()
    end = case.vehicle_end(np.arange(len(case.vehicle_ids)))
    D, body, contact = [], [], []
    for n in range(case.n_steps + 1):
        kin = ex.kinematics()
        cf = end.take(n, kin)
        D.append(ex.displacement[0].copy())
        body.append(end.component.state[0][0].copy())
        contact.append(cf[0].copy())
        if n == case.n_steps:
            break
        forces = end.give()
        for v, sl in enumerate(case.wheels):
            ex.put(v, n, forces[:, sl])
        ex.advance()
    return np.array(D), np.array(body), np.array(contact)


@pytest.fixture(scope="module")
def three_cars(tmp_path_factory):
    case = Case(str(three_car_scenario(tmp_path_factory.mktemp("three"))), "60 mph", "bounce_roll")
    return case, whole_run(case)


def test_the_split_step_equals_the_whole_step(three_cars):
    """A vehicle node's share of a coupled train (Case.vehicle_end of one car: free step, the other
    cars' coupler points, the same solve, its own correction) gives the in-process run's numbers,
    and in any order the points arrive."""
    case, (D, body, contact) = three_cars
    assert case.vehicle_component([1]).part.count == 2 and case.vehicle_component([0]).part.count == 1
    for order in ([0, 1, 2], [2, 0, 1]):
        d2, b2, c2 = split_run(case, order)
        for a, b, what in ((d2, D, "bridge DOFs"), (b2, body, "bodies"), (c2, contact, "contact forces")):
            err = np.max(np.abs(a - b)) / np.max(np.abs(b))
            print(f"\nsplit {order} vs whole, {what}: max rel {err:.2e}")
            assert err <= 1e-12, what
    # the joint really acts: the cars' coupler points move together, but while a joint takes up the
    # offset of a car's entry (solver.coupler_ramp, 1.5 m by default: about 56 steps here)
    from bridge_sim.couplers import ramp_left, ramp_steps
    comp = case.vehicle_component([0, 1, 2])
    delta = body @ comp.couplers.C.T
    n = np.arange(body.shape[0])
    steps = ramp_steps(comp.couplers.couplers.ramp, comp.speeds, comp.dt)
    taking_up = np.array([ramp_left(comp.fleet_entry, m, steps, m).any() for m in n])
    assert 100 < taking_up.sum() < 0.2 * n.size
    assert np.max(np.abs(delta[~taking_up])) < 1e-3 * np.max(np.abs(body[:, [0, 3, 6]]))


def test_the_whole_end_is_the_partitioned_run(three_cars):
    """coupling.run_partitioned (what `bridge-sim run` and the ROS tests' reference use) goes
    through the same split: its bridge history is the whole end's, bit for bit."""
    case, (D, _, _) = three_cars
    sc = case.scenario
    s = case.setup
    model = s.model
    rec = coupling.Recorder(model, 1, case.n_steps, np.arange(len(model.member_ids)),
                            np.arange(len(model.joint_ids)), True, s.fleet, True)
    coupling.run_partitioned(s, sc, case.ic, rec)
    ref = model.response(D)
    nj = len(model.joint_ids)
    assert np.array_equal(rec.joint[:, 0], ref[:, :nj])


def test_coupler_points_are_refused_when_wrong(three_cars):
    """An end takes each other coupled vehicle's points once per step, of the right size, and
    gives its forces only with all of them."""
    from bridge_sim.exchange import Refused
    case, _ = three_cars
    ex = case.exchange()
    ends = [case.vehicle_end([v]) for v in range(3)]
    for v, end in enumerate(ends):
        end.take(0, ex.kinematics(v))
    own = ends[1].free()
    assert set(own) == {1} and own[1].shape == (1, 2)
    with pytest.raises(Refused, match="incomplete: step 0: coupler points still due from vehicle car_1, vehicle car_3"):
        ends[1].give()
    z0 = ends[0].free()[0]
    with pytest.raises(Refused, match="wrong_step"):
        ends[1].put_points(0, 1, z0)
    with pytest.raises(Refused, match="wrong_size"):
        ends[1].put_points(0, 0, np.zeros((1, 2)))
    with pytest.raises(Refused, match="unknown_vehicle"):
        ends[1].put_points(1, 0, own[1])
    assert ends[1].put_points(0, 0, z0) == 1
    with pytest.raises(Refused, match="duplicate"):
        ends[1].put_points(0, 0, z0)
    assert ends[1].points_due == [2]


def test_a_whole_train_component_still_steps_alone(tmp_path):
    """VehicleComponent.step (every coupled car in one component) and a share of a train refused there."""
    case = Case(str(coupled_scenario(tmp_path)))
    assert case.vehicle_component([0, 1]).couplers is not None
    s = case.setup
    part = case.vehicle_component([0])
    zero = tuple(np.zeros((1, s.layout.subset([0]).n_wheels)) for _ in range(3))
    part.start(zero)
    with pytest.raises(ValueError, match="exchange.VehicleEnd"):
        part.step(zero)
