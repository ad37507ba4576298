"""Multiple tracks, reversed direction and damping models (issue 2), against superposition,
symmetry and modal theory."""
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim.analysis import simulate
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_scenario

CONFIG = Path(__file__).resolve().parent.parent / "config"


def _tree(tmp_path, scenario):
    for d in ("bridges", "trains", "scenarios"):
        (tmp_path / d).mkdir(exist_ok=True)
    (tmp_path / "bridges/test_warren.yaml").write_text((CONFIG / "bridges/test_warren.yaml").read_text())
    (tmp_path / "trains/axle.yaml").write_text(yaml.safe_dump({
        "name": "two axles", "vehicle_types": {"a": {"model": "moving_force", "axles": ["0 ft", "10 ft"],
                                                       "axle_loads": ["60 kip", "40 kip"]}},
        "consist": [{"vehicle": "a"}]}))
    p = tmp_path / "scenarios/s.yaml"
    p.write_text(yaml.safe_dump(scenario))
    return load_scenario(p)


BASE = {"name": "t", "bridge": "test_warren", "speeds": ["45 mph"],
        "outputs": {"history": True, "vehicle_history": False}}


def _run(tmp_path, **kw):
    return simulate(_tree(tmp_path, {**BASE, **kw}))[0]


def test_two_tracks_superpose(tmp_path):
    """A linear bridge under moving forces: two trains on two tracks = the sum of each alone."""
    tracks = [{"name": "up", "offset": "-4 ft", "rail_spacing": "5 ft"}, {"name": "down", "offset": "4 ft", "rail_spacing": "5 ft"}]
    both = _run(tmp_path, tracks=tracks, trains=[{"train": "axle", "track": "up"},
                                                  {"train": "axle", "track": "down", "start": "-20 ft"}])
    up = _run(tmp_path, tracks=tracks, trains=[{"train": "axle", "track": "up"}])
    down = _run(tmp_path, tracks=tracks, trains=[{"train": "axle", "track": "down", "start": "-20 ft"}])
    n = min(len(up.history["t"]), len(down.history["t"]))
    total = both.history["member_force"][:n]
    parts = up.history["member_force"][:n] + down.history["member_force"][:n]
    assert np.max(np.abs(total - parts)) <= 1e-9 * np.max(np.abs(total))


def test_lever_rule_between_planes(tmp_path):
    """A track nearer the near plane loads it more: static midspan deflections split as 1-λ : λ."""
    tracks = [{"name": "t", "offset": "-4 ft", "rail_spacing": "5 ft"}]
    r = _run(tmp_path, tracks=tracks, trains=[{"train": "axle", "track": "t"}])
    near, far = r.joint_ids.index("3"), r.joint_ids.index("12")
    c = 20.0
    lam = ((-4 - 2.5 + c / 2) / c + (-4 + 2.5 + c / 2) / c) / 2          # mean far share of the two rails
    ratio = r.static["joint_max"][far] / r.static["joint_max"][near]
    assert ratio == pytest.approx(lam / (1 - lam), rel=1e-9)


def test_reverse_direction_mirrors(tmp_path):
    """Crossing in reverse the mirror image of the truss (supports swapped: pin and roller differ in
    the longitudinal DOF, so the dynamics mirror only with them) gives the mirrored envelope
    (member 2 <-> member 3)."""
    tracks = [{"name": "t", "offset": "0 ft", "rail_spacing": "5 ft"}]
    fwd = _run(tmp_path, tracks=tracks, trains=[{"train": "axle", "track": "t"}])
    mirrored = yaml.safe_load((CONFIG / "bridges/test_warren.yaml").read_text())
    mirrored["supports"] = [{"joint": 1, "type": "roller"}, {"joint": 5, "type": "pin"}]
    (tmp_path / "bridges").mkdir(exist_ok=True)
    (tmp_path / "bridges/mirror.yaml").write_text(yaml.safe_dump(mirrored))
    sc = {**BASE, "bridge": "mirror", "tracks": tracks, "trains": [{"train": "axle", "track": "t", "direction": "reverse"}]}
    _tree(tmp_path, sc)
    (tmp_path / "bridges/mirror.yaml").write_text(yaml.safe_dump(mirrored))
    rev = simulate(load_scenario(tmp_path / "scenarios/s.yaml"))[0]
    i2, i3 = fwd.member_ids.index("2"), fwd.member_ids.index("3")
    for key in ("member_max", "member_min"):
        assert rev.dynamic[key][i3] == pytest.approx(fwd.dynamic[key][i2], rel=1e-6, abs=1e-6 * abs(fwd.dynamic["member_max"][i2]))
        assert rev.static[key][i3] == pytest.approx(fwd.static[key][i2], rel=1e-9, abs=1e-9 * abs(fwd.static["member_max"][i2]))


def _modal_damping(model):
    modes = model.modes()
    Phi = modes.shapes
    w = 2 * np.pi * modes.frequencies
    c = np.diag(Phi.T @ model.C @ Phi)
    return c / (2 * w), w, Phi.T @ model.C @ Phi


def test_proportional_damping_eq1(tmp_path):
    """C = a ω1 M (eq. 1) with a = 2ζ: the first mode has damping ratio ζ, mode j has ζ ω1/ωj."""
    sc = _tree(tmp_path, {**BASE, "tracks": [{"name": "t"}], "trains": [{"train": "axle"}],
                          "damping": {"model": "proportional", "ratio": 0.03}})
    model = BridgeModel(sc.bridge, damping=sc.damping)
    zeta, w, _ = _modal_damping(model)
    assert zeta[0] == pytest.approx(0.03, rel=1e-9)
    assert np.allclose(zeta, 0.03 * w[0] / w, rtol=1e-8)


def test_rayleigh_damping_hits_both_frequencies(tmp_path):
    sc = _tree(tmp_path, {**BASE, "tracks": [{"name": "t"}], "trains": [{"train": "axle"}],
                          "damping": {"model": "rayleigh", "ratio": 0.02, "frequencies": ["8 Hz", "40 Hz"]}})
    model = BridgeModel(sc.bridge, damping=sc.damping)
    zeta, w, modal = _modal_damping(model)
    # Rayleigh damping is classical: diagonal in the modes
    assert np.max(np.abs(modal - np.diag(np.diag(modal)))) < 1e-8 * np.max(np.abs(modal))
    for f in (8.0, 40.0):
        wf = 2 * np.pi * f
        alpha = 2 * 0.02 * (2 * np.pi * 8) * (2 * np.pi * 40) / (2 * np.pi * 48)
        beta = 2 * 0.02 / (2 * np.pi * 48)
        assert (alpha / (2 * wf) + beta * wf / 2) == pytest.approx(0.02, rel=1e-12)
    expected = (2 * 0.02 * (2 * np.pi * 8) * (2 * np.pi * 40) / (2 * np.pi * 48)) / (2 * w) + (2 * 0.02 / (2 * np.pi * 48)) * w / 2
    assert np.allclose(zeta, expected, rtol=1e-8)


def test_damping_decays_free_vibration(tmp_path):
    """After the load leaves, the response decays at the first mode's rate exp(-ζ ω1 t)."""
    tracks = [{"name": "t", "offset": "0 ft", "rail_spacing": "5 ft"}]
    sc = _tree(tmp_path, {**BASE, "tracks": tracks, "trains": [{"train": "axle"}], "speeds": ["90 mph"],
                          "damping": {"model": "proportional", "ratio": 0.05},
                          "solver": {"extra_time": "1.5 s", "dt": "0.5 ms"}})
    r = simulate(sc)[0]
    model = BridgeModel(sc.bridge, damping=sc.damping)
    w1 = 2 * np.pi * model.modes().frequencies[0]
    t, y = r.history["t"], r.history["joint_deflection"][:, r.history["joint_ids"].index("3")]
    leave = t[-1] - 1.5
    free = t > leave + 0.1
    # envelope of |y| over successive periods, fit log-decay rate
    T = 2 * np.pi / w1
    starts = np.arange(leave + 0.1, t[-1] - T, T)
    peaks = np.array([np.max(np.abs(y[(t >= a) & (t < a + T)])) for a in starts])
    rate = -np.polyfit(starts + T / 2, np.log(peaks), 1)[0]
    assert free.any()
    assert rate == pytest.approx(0.05 * w1, rel=0.05)
