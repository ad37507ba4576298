"""Time integrators on the bridge's own M and K (the Warren test truss, full model, undamped):
energy conservation, second-order convergence against the exact modal solution, and the engine's
central-difference stability check (dt < 2/ω_max).
"""
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import yaml

from bridge_sim.analysis import simulate
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_bridge, load_scenario
from bridge_sim.errors import InputError
from bridge_sim.integrators import CentralDifference, Newmark

ROOT = Path(__file__).resolve().parent.parent
BRIDGE = ROOT / "config" / "bridges" / "test_warren.yaml"
TRAIN = ROOT / "config" / "trains" / "test_two_cars.yaml"


@pytest.fixture(scope="module")
def system():
    model = BridgeModel(load_bridge(BRIDGE))
    M, K = model.M, model.K
    w2, V = sla.eigh(K, M)                      # the exact modal solution, independent of model.modes()
    w = np.sqrt(w2)
    F = -1e5 * model.Jv[model.joint_ids.index("3")]          # 100 kN down at midspan, near plane
    return dict(model=model, M=M, K=K, C=np.zeros_like(M), w=w, V=V, T1=2 * np.pi / w[0],
                d_static=np.linalg.solve(K, F))


def energy(M, K, d, v):
    return 0.5 * v @ M @ v + 0.5 * d @ K @ d


@pytest.mark.parametrize("periods_per_step", [50, 10, 2])
def test_newmark_conserves_energy(system, periods_per_step):
    """Average acceleration is energy-conserving for linear undamped systems, at any dt."""
    M, K, C = system["M"], system["K"], system["C"]
    d0 = system["d_static"]
    dt = system["T1"] / periods_per_step
    integ = Newmark(M, C, K, dt)
    zero = np.zeros((1, M.shape[0]))
    state = integ.start(d0[None], zero, zero)
    E0 = energy(M, K, d0, 0 * d0)
    dev = 0.0
    for _ in range(5000):
        integ.step(state, zero)
        dev = max(dev, abs(energy(M, K, state[0][0], state[1][0]) / E0 - 1))
    assert dev < 1e-10
    assert np.abs(state[0]).max() > 0.01 * np.abs(d0).max()   # it did move


@pytest.mark.parametrize("fraction", [0.5, 0.99])
def test_central_difference_modified_energy(system, fraction):
    """Leapfrog conserves H = ½ v_{n+½}ᵀ M v_{n+½} + ½ d_nᵀ K d_{n+1} exactly; the true energy
    stays bounded (no drift) below the limit."""
    M, K, C, w = system["M"], system["K"], system["C"], system["w"]
    d0 = system["d_static"]
    dt = fraction * 2 / w[-1]
    integ = CentralDifference(M, C, K, dt)
    zero = np.zeros((1, M.shape[0]))
    state = integ.start(d0[None], zero, zero)
    E0 = energy(M, K, d0, 0 * d0)
    H, E = [], []
    for _ in range(20000):
        d_prev = state[0][0].copy()
        integ.step(state, zero)
        vh = (state[0][0] - d_prev) / dt            # v_{n+½}, from the displacements alone
        H.append(0.5 * vh @ M @ vh + 0.5 * d_prev @ K @ state[0][0])
        d, v, _ = integ.kinematics(state)
        E.append(energy(M, K, d[0], v[0]))
    H, E = np.array(H), np.array(E)
    assert np.abs(H / H[0] - 1).max() < 1e-10
    dev = np.abs(E / E0 - 1)
    assert dev.max() < 0.05                         # O((ω dt)²) oscillation of the true energy
    assert dev[-2000:].max() < 1.1 * dev[:2000].max() + 1e-12   # bounded: no growth


def _convergence(system, cls, steps_per_period):
    """Max over two fundamental periods of ‖d_n − d(t_n)‖_M / ‖d0‖_M, d0 in modes 1, 2 and 5."""
    M, K, C, w, V, T1 = (system[k] for k in ("M", "K", "C", "w", "V", "T1"))
    amp = np.zeros(M.shape[0])
    amp[[0, 1, 4]] = (1.0, 0.3, 0.5)
    d0 = V @ amp
    norm = np.sqrt(d0 @ M @ d0)
    out = []
    for N in steps_per_period:
        dt = T1 / N
        integ = cls(M, C, K, dt)
        zero = np.zeros((1, M.shape[0]))
        state = integ.start(d0[None], zero, zero)
        err = 0.0
        for i in range(1, 2 * N + 1):
            integ.step(state, zero)
            e = state[0][0] - V @ (amp * np.cos(w * i * dt))
            err = max(err, np.sqrt(e @ M @ e))
        out.append(err / norm)
    return np.array(out)


@pytest.mark.parametrize("cls, steps", [(Newmark, [50, 100, 200, 400]), (CentralDifference, [80, 160, 320, 640])])
def test_second_order(system, cls, steps):
    if cls is CentralDifference:   # T1/80 is below 2/ω_max (about T1/62 for this truss)
        assert system["T1"] / steps[0] < 2 / system["w"][-1]
    err = _convergence(system, cls, steps)
    orders = np.log2(err[:-1] / err[1:])
    print(f"\n{cls.__name__}: errors {err}, observed orders {orders}")
    assert np.all(np.abs(orders - 2) < 0.2), orders
    assert err[-1] < 1e-2


def _scenario(tmp_path, **solver):
    data = {"name": "CD stability check", "bridge": str(BRIDGE),
            "tracks": [{"name": "main", "offset": "0 ft"}],
            "trains": [{"train": str(TRAIN), "track": "main"}],
            "speeds": ["40 mph"], "solver": solver,
            "outputs": {"members": "report", "joints": "report", "history": False}}
    path = tmp_path / "cd.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_central_difference_limit_enforced(tmp_path, system):
    """dt above 2/ω_max is refused with a one-line InputError naming solver.dt and the limit."""
    limit = 2 / system["w"][-1]      # the vehicles' own frequencies (≈ 12 rad/s) are far lower
    path = _scenario(tmp_path, integrator="central_difference", dt=float(1.05 * limit))
    scenario = load_scenario(path)
    with pytest.raises(InputError) as exc:
        simulate(scenario)
    msg = str(exc.value)
    assert "solver.dt" in msg and str(path) in msg
    assert "stability limit" in msg
    numbers = [float(x) for x in re.findall(r"\d+\.?\d*(?:e[-+]?\d+)?", msg)]
    assert any(abs(x / limit - 1) < 1e-5 for x in numbers if x > 0), msg     # the limit, in seconds
    assert "\n" not in msg


def test_central_difference_below_limit_is_stable(tmp_path, system):
    """Just below the limit the engine runs, and the free vibration after the train has left
    (1 s, undamped) does not grow. The peaks agree with Newmark at the same dt to within 5 % —
    a sanity bound only: both carry O(dt²) period errors at twice the default dt (measured
    difference 0.8 % of the largest member force)."""
    limit = 2 / system["w"][-1]
    runs = {}
    for integrator in ("central_difference", "newmark"):
        path = _scenario(tmp_path, integrator=integrator, dt=float(0.95 * limit), extra_time="1 s")
        data = yaml.safe_load(path.read_text())
        data["outputs"]["history"] = True
        path.write_text(yaml.safe_dump(data))
        runs[integrator] = simulate(load_scenario(path))[0]
    cd, nm = runs["central_difference"], runs["newmark"]
    h = cd.history
    assert np.all(np.isfinite(h["joint_deflection"]))
    t_exit = cd.n_steps * cd.dt - 1.0
    after = h["t"] > t_exit + 0.1
    late = h["t"] > t_exit + 0.6
    amp_after = np.abs(h["joint_deflection"][after]).max()
    assert 0 < np.abs(h["joint_deflection"][late]).max() <= 1.05 * amp_after
    assert amp_after < np.abs(h["joint_deflection"]).max()          # free vibration below the forced peak
    scale = np.abs(nm.dynamic["member_max"]).max()
    np.testing.assert_allclose(cd.dynamic["member_max"], nm.dynamic["member_max"], rtol=0, atol=0.05 * scale)
    np.testing.assert_allclose(cd.dynamic["member_min"], nm.dynamic["member_min"], rtol=0, atol=0.05 * scale)


def test_central_difference_above_limit_diverges(system):
    """The limit is real: 2 % above 2/ω_max the highest mode grows without bound."""
    M, K, C, w, V = system["M"], system["K"], system["C"], system["w"], system["V"]
    d0 = system["d_static"]
    E0 = energy(M, K, d0, 0 * d0)
    growth = {}
    for fraction in (0.98, 1.02):
        integ = CentralDifference(M, C, K, fraction * 2 / w[-1])
        zero = np.zeros((1, M.shape[0]))
        state = integ.start(d0[None], zero, zero)
        for _ in range(200):                  # growth ≈ 1.5× per step at 1.02: no overflow yet
            integ.step(state, zero)
        growth[fraction] = energy(M, K, state[0][0], 0 * d0) / E0
    assert growth[0.98] < 1.5
    assert growth[1.02] > 1e6
