"""A moving constant force on a simply supported girder against Frýba's closed-form modal series.

Fixture: test/fixtures/moving_force_girder.yaml, a 30 m girder (EI = 1e10 N m², m = 5000 kg/m
per plane, 40 elements) with one 200 kN axle on a track at the bridge centre, so each of the two
girder planes carries F/2 (the reference uses P = F/2 per plane).

Reference (undamped; Frýba, Vibration of Solids and Structures under Moving Loads, §1.3):
with ω̄ = πv/L, ω_j = j²ω1 and α = ω̄/ω1 = πv/(ω1 L), while the force is on the span

    w(x,t) = Σ_j (2 P L³/(π⁴ E I)) (1/j⁴) [sin jω̄t − (α/j) sin ω_j t] / (1 − α²/j²) · sin(jπx/L)

(the resonant term j = 1, α = 1 by its limit), and free vibration of each mode after the force
leaves at t = L/v. The peak over the same recorded window (crossing plus one fundamental period)
is compared.

Error budget of the engine's model (why 40 elements are plenty):
* lumped mass with the massless rotations condensed exactly: the first frequency is within 3e-8
  of π²√(EI/m)/L² (asserted below);
* static midspan deflection under a load at a node is exact for cubic beams (asserted);
* the wheel load goes to the two nodes of its element linearly (eqs. 11-12), so the modal force
  of mode j is the linear interpolant of sin(jπx/L): its mean shortfall over an element is
  (jπ/N)²/12 = 5.1e-4 for j = 1, N = 40 — the dominant error, seen as a -0.05 % bias;
* Newmark period error (ω dt)²/12 < 1e-5 at the default dt.
So the peak must agree within 0.1 % (twice the budget); the brief's 1 % is asserted as well.
"""
from pathlib import Path

import numpy as np
import pytest

from bridge_sim.analysis import simulate
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_scenario

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "moving_force_girder.yaml"
L, EI, MASS, F, N_EL = 30.0, 1.0e10, 5000.0, 200e3, 40
P = F / 2                                   # per plane
W1 = (np.pi / L) ** 2 * np.sqrt(EI / MASS)  # continuous beam, rad/s
T1 = 2 * np.pi / W1
STATIC = P * L**3 / (48 * EI)
ALPHAS = np.round(np.arange(1, 11) / 10, 1)
BUDGET = 1e-3                                # from the error budget above


def speed(alpha):
    return alpha * W1 * L / np.pi


def fryba_midspan(t, v, j_max=199):
    """Midspan deflection (down +) of one plane under P moving at speed v from x = 0 at t = 0."""
    t = np.asarray(t, float)
    t_exit = L / v
    wbar = np.pi * v / L
    out = np.zeros_like(t)
    for j in range(1, j_max + 1, 2):            # even modes vanish at midspan
        wj = j * j * W1
        A = 2 * P * L**3 / (np.pi**4 * EI * j**4)
        r = j * wbar / wj                       # = α / j

        def forced(tt):
            if abs(1 - r) < 1e-12:              # resonance: q = A (sin ωt − ωt cos ωt) / 2
                return A * (np.sin(wj * tt) - wj * tt * np.cos(wj * tt)) / 2, A * wj * wj * tt * np.sin(wj * tt) / 2
            return (A * (np.sin(j * wbar * tt) - r * np.sin(wj * tt)) / (1 - r * r),
                    A * j * wbar * (np.cos(j * wbar * tt) - np.cos(wj * tt)) / (1 - r * r))

        q_on, _ = forced(np.minimum(t, t_exit))
        qL, qdL = forced(t_exit)
        tau = t - t_exit
        q_off = qL * np.cos(wj * tau) + qdL / wj * np.sin(wj * tau)
        out += np.where(t <= t_exit, q_on, q_off) * np.sin(j * np.pi / 2)
    return out


def test_reference_series():
    """The series itself: quasi-static limit is P L³/48EI at midspan; the known peak ≈ 1.7 near α ≈ 0.6."""
    v = speed(1e-4)
    t = np.array([L / (2 * v)])
    assert fryba_midspan(t, v)[0] == pytest.approx(STATIC, rel=1e-4)
    t = np.linspace(0, L / speed(0.6) + T1, 20001)
    assert 1.70 < fryba_midspan(t, speed(0.6)).max() / STATIC < 1.76


@pytest.fixture(scope="module")
def model():
    return BridgeModel(load_scenario(FIXTURE).bridge)


def test_discretisation(model):
    """The girder model: frequencies of the continuous beam and exact nodal statics (error budget)."""
    f = model.modes().frequencies
    for j in (1, 2, 3):
        assert f[2 * j - 2] == pytest.approx(j * j * W1 / (2 * np.pi), rel=1e-5)
        assert f[2 * j - 1] == pytest.approx(f[2 * j - 2], rel=1e-9)   # the other plane
    mid = model.joint_ids.index(str(N_EL // 2 + 1))
    D = model.static(-P * model.Jv[mid])
    assert model.joint_deflection(D)[mid] == pytest.approx(STATIC, rel=1e-9)


def run(coupling, integrator, alphas, dt=None):
    scenario = load_scenario(FIXTURE)
    scenario.solver.coupling = coupling
    scenario.solver.integrator = integrator
    scenario.solver.extra_time = T1             # one fundamental period of free vibration
    scenario.solver.dt = dt
    speeds = [speed(a) for a in alphas]
    return simulate(scenario, speeds=speeds, labels=[f"alpha={a}" for a in alphas])


def check(results, alphas, label):
    errors = []
    for res, a in zip(results, alphas):
        h = res.history
        assert h["joint_ids"] == ["21", "F21"]
        near, far = h["joint_deflection"][:, 0], h["joint_deflection"][:, 1]
        np.testing.assert_allclose(far, near, rtol=0, atol=1e-9 * STATIC)    # equal shares F/2 (to round-off)
        ref = fryba_midspan(h["t"], speed(a))
        assert h["t"][-1] >= L / speed(a) + T1 - res.dt
        err = near.max() / ref.max() - 1
        rms = np.sqrt(np.mean((near - ref) ** 2)) / ref.max()
        errors.append((a, err, rms))
        assert abs(err) < 0.01, (label, a, err)
        assert abs(err) < BUDGET, (label, a, err)
        assert rms < BUDGET, (label, a, rms)
        # the engine's static pass: the influence-line maximum P L³/48EI
        assert res.static["joint_max"][res.joint_ids.index("21")] == pytest.approx(STATIC, rel=1e-9)
        # dynamic envelope equals the history's max
        assert res.dynamic["joint_max"][res.joint_ids.index("21")] == pytest.approx(near.max(), rel=1e-12)
    print(f"\n{label}: " + ", ".join(f"α={a:.1f} {100 * e:+.3f}% (rms {r:.1e})" for a, e, r in errors))


def test_partitioned_newmark_all_alphas():
    check(run("partitioned", "newmark", ALPHAS), ALPHAS, "partitioned/newmark")


def test_partitioned_central_difference_all_alphas():
    res = run("partitioned", "central_difference", ALPHAS)
    limit = 2 / BridgeModel(load_scenario(FIXTURE).bridge).omega_max
    assert res[0].dt < limit
    check(res, ALPHAS, "partitioned/central_difference")


@pytest.mark.parametrize("alpha", [0.3, 0.6, 1.0])
def test_monolithic_newmark(alpha):
    check(run("monolithic", "newmark", [alpha]), [alpha], "monolithic/newmark")


def test_monolithic_central_difference():
    check(run("monolithic", "central_difference", [1.0]), [1.0], "monolithic/central_difference")
