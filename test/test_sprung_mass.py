"""A moving sprung mass crossing a simply supported girder, against an independent modal solution.

Engine: test/fixtures/sprung_mass_girder.yaml — the 30 m test girder (40 elements per plane,
EI = 1e10 N m², m = 5000 kg/m per plane), one sprung mass M = 40 t on a spring k (3 Hz on rigid
ground) and a damper c (ζ = 0.1), no unsprung mass, on the centre track (each plane takes F/2).

Reference (written here, no engine code): the continuous beam in its first J sine modes,
q̈_j + ω_j² q_j = −(2/(mL)) (F/2) sin(jπx_v/L), coupled to the mass, M ÿ = k(w_c − y) + c(ẇ_c − ẏ),
with F = Mg + k(w_c − y) + c(ẇ_c − ẏ), w_c = Σ q_j sin(jπx_v/L), integrated by solve_ivp (DOP853,
rtol 1e-9). ẇ_c is the bridge velocity at the contact point, Σ q̇_j sin(jπx_v/L), as R-447's eqs. 7-8
interpolate it (no convective v ∂w/∂x term, as in the engine).

Tolerances come from the measured discretisation error, not from the result: the same run on
a 20-element girder is the coarse reference. O(h²) convergence of the lumped, linearly
interpolated model means the 40-element error must be at least 3 times smaller than the
20-element one (4 expected) — asserted — and the 40-element errors must lie below the measured
20-element ones (peaks 0.23 % and 0.41 %, RMS 1.3e-3 and 1.9e-3 of the peak) and the brief's 1 %.
"""
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from bridge_sim.analysis import simulate
from bridge_sim.config import load_scenario

FIXTURES = Path(__file__).resolve().parent / "fixtures"
SCENARIO = FIXTURES / "sprung_mass_girder.yaml"
G = 9.80665
L, EI, MASS = 30.0, 1.0e10, 5000.0
MV, K, C = 40000.0, 1.4212e7, 1.5e5
J = 10            # modes: J = 10 and J = 20 agree to 5e-5 in both peaks (checked when writing the test)
EXTRA = 0.5       # s of free vibration after the mass leaves (mass then on rigid ground)
DT = 3.75e-4      # the fixture's default dt at 50 m/s (40 steps per element); fixed so grids match


def reference(v, t, c=C):
    """(midspan deflection down +, mass displacement up +) on the times t."""
    jj = np.arange(1, J + 1)
    kx = jj * np.pi / L
    w2 = (kx**2 * np.sqrt(EI / MASS)) ** 2
    t_exit = L / v
    out = np.empty(2 * J + 2)

    def rhs(time, s):
        q, qd, y, yd = s[:J], s[J:2 * J], s[2 * J], s[2 * J + 1]
        x = v * time
        if x > L:
            phi = np.zeros(J)
            wdc = 0.0
        else:
            phi = np.sin(kx * x)
            wdc = phi @ qd
        fs = K * (phi @ q - y) + c * (wdc - yd)       # spring + damper force, compressive +
        out[:J] = qd
        out[J:2 * J] = -w2 * q - (MV * G + fs) / (MASS * L) * phi   # (2/(mL)) (F/2)
        out[2 * J] = yd
        out[2 * J + 1] = fs / MV
        return out.copy()

    opts = dict(method="DOP853", rtol=1e-9, atol=1e-13, dense_output=True)
    on = solve_ivp(rhs, (0.0, t_exit), np.zeros(2 * J + 2), **opts)
    off = solve_ivp(rhs, (t_exit, max(t[-1], t_exit)), on.y[:, -1], **opts)
    S = np.where(t <= t_exit, on.sol(np.minimum(t, t_exit)), off.sol(np.maximum(t, t_exit)))
    return -(np.sin(jj * np.pi / 2) @ S[:J]), S[2 * J]


def scenario_for(tmp_path, elements=40, damping=C):
    """The fixture as is (40 elements, damper) or a variant written to tmp_path."""
    if elements == 40 and damping == C:
        s = load_scenario(SCENARIO)
    else:
        for name in ("girder_40.yaml", "sprung_mass.yaml", "sprung_mass_girder.yaml"):
            data = yaml.safe_load((FIXTURES / name).read_text())
            if name == "girder_40.yaml":
                data["girder"]["elements"] = elements
            elif name == "sprung_mass.yaml":
                data["vehicle_types"]["mass"]["damping"] = float(damping)
            else:
                data["outputs"]["joints"] = [str(elements // 2 + 1)]
            (tmp_path / name).write_text(yaml.safe_dump(data))
        s = load_scenario(tmp_path / "sprung_mass_girder.yaml")
    s.solver.extra_time = EXTRA
    s.solver.dt = DT
    return s


def errors(res, ref):
    h = res.history
    mid = h["joint_deflection"][:, 0]
    y = h["vehicle_state"][:, 0, 0].astype(float)       # bounce, float32 history
    mid_ref, y_ref = ref
    return {"mid_peak": mid.max() / mid_ref.max() - 1,
            "mass_peak": y.min() / y_ref.min() - 1,         # the mass sinks: its extreme is negative
            "mid_rms": np.sqrt(np.mean((mid - mid_ref) ** 2)) / mid_ref.max(),
            "mass_rms": np.sqrt(np.mean((y - y_ref) ** 2)) / np.abs(y_ref).max()}


@pytest.fixture(scope="module")
def refs():
    cache = {}

    def get(v, t, c=C):
        key = (v, t.size, c)
        if key not in cache:
            cache[key] = reference(v, t, c)
        return cache[key]
    return get


@pytest.fixture(scope="module")
def coarse(refs, tmp_path_factory):
    """Errors of the 20-element girder, monolithic, at 50 m/s: the measured discretisation level."""
    s = scenario_for(tmp_path_factory.mktemp("n20"), elements=20)
    s.solver.coupling = "monolithic"
    res = simulate(s, speeds=[50.0], labels=["50"])[0]
    e = errors(res, refs(50.0, res.history["t"]))
    print("\n20 elements, monolithic, 50 m/s: " + ", ".join(f"{k} {v:+.2e}" for k, v in e.items()))
    return e


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for coupling in ("partitioned", "monolithic"):
        s = scenario_for(tmp_path_factory.mktemp(coupling))
        s.solver.coupling = coupling
        out[coupling] = simulate(s)
    return out


def _check(e, coarse, label):
    print(f"\n{label}: " + ", ".join(f"{k} {v:+.2e}" for k, v in e.items()))
    for k in ("mid_peak", "mass_peak"):
        assert abs(e[k]) < 0.01, (label, k, e[k])                   # the brief's ~1 %
        assert abs(e[k]) < abs(coarse[k]), (label, k, e[k], coarse[k])
    for k in ("mid_rms", "mass_rms"):
        assert e[k] < max(coarse["mid_rms"], coarse["mass_rms"]), (label, k, e[k])


@pytest.mark.parametrize("coupling", ["partitioned", "monolithic"])
def test_sprung_mass_against_modal_solution(runs, refs, coarse, coupling):
    results = runs[coupling]
    assert [r.speed for r in results] == [20.0, 50.0]
    for res in results:
        h = res.history
        assert h["vehicle_ids"] == ["mass"]
        assert res.dt == DT
        np.testing.assert_allclose(h["joint_deflection"][:, 1], h["joint_deflection"][:, 0],
                                   rtol=0, atol=1e-9 * np.abs(h["joint_deflection"]).max())   # F/2 each
        assert h["t"][-1] >= L / res.speed + EXTRA - DT
        _check(errors(res, refs(res.speed, h["t"])), coarse, f"{coupling} {res.speed} m/s")


def test_spring_only(tmp_path, refs, coarse):
    """No damper: the contact is a pure spring."""
    res = simulate(scenario_for(tmp_path, damping=0.0), speeds=[50.0], labels=["50"])[0]
    _check(errors(res, refs(50.0, res.history["t"], c=0.0)), coarse, "spring only, 50 m/s")


def test_convergence_with_elements(runs, refs, coarse):
    """Halving the element length cuts the error by ≥ 3 (O(h²): 4): the residual is discretisation."""
    res = runs["monolithic"][1]
    fine = errors(res, refs(res.speed, res.history["t"]))
    for k in ("mid_peak", "mass_peak", "mid_rms", "mass_rms"):
        assert abs(fine[k]) * 3 <= abs(coarse[k]), (k, fine[k], coarse[k])
