"""Impact factors (R-447 §5): I = Γd/Γsm − 1 for each sign, NaN where a sign has no static value,
and the running ImpactMonitor."""
import numpy as np
import pytest

from bridge_sim.impact import ImpactMonitor, impact


def test_table3_member_22_both_signs():
    """Table 3, member 22, "3970(−166)" psi: static max 3970, static min −166.
    30 mph: dynamic −178 → compression impact −178/−166 − 1 = 7.23 %;
    60 mph: dynamic 4059 → tension impact 4059/3970 − 1 = 2.24 %.
    (The table prints 7.269 and 2.260, computed from unrounded stresses.)"""
    st_max, st_min = 3970.0, -166.0
    pos, neg, gov = impact([3950.0], [-178.0], [st_max], [st_min])      # 30 mph; its max stays below static
    assert neg[0] == pytest.approx(-178 / -166 - 1, rel=1e-12)
    assert round(100 * neg[0], 2) == 7.23
    assert pos[0] == pytest.approx(3950 / 3970 - 1, rel=1e-12) and pos[0] < 0
    assert gov[0] == neg[0]                                             # the larger governs
    pos, neg, gov = impact([4059.0], [-160.0], [st_max], [st_min])      # 60 mph
    assert pos[0] == pytest.approx(4059 / 3970 - 1, rel=1e-12)
    assert round(100 * pos[0], 2) == 2.24
    assert neg[0] == pytest.approx(-160 / -166 - 1, rel=1e-12) and neg[0] < 0
    assert gov[0] == pos[0]


def test_undefined_sign_is_nan():
    # tension-only member: no compression impact; compression-only: no tension impact
    pos, neg, gov = impact([110.0, -5.0, 0.0], [-3.0, -120.0, 0.0], [100.0, 0.0, 0.0], [0.0, -100.0, 0.0])
    assert pos[0] == pytest.approx(0.10) and np.isnan(neg[0]) and gov[0] == pytest.approx(0.10)
    assert np.isnan(pos[1]) and neg[1] == pytest.approx(0.20) and gov[1] == pytest.approx(0.20)
    assert np.isnan(pos[2]) and np.isnan(neg[2]) and np.isnan(gov[2])
    # a static extreme that is round-off against the other sign counts as zero (relative 1e-6)
    pos, neg, _ = impact([1000.0], [-1e-7], [1000.0], [-1e-9])
    assert np.isnan(neg[0]) and pos[0] == pytest.approx(0.0)
    pos, neg, _ = impact([1000.0], [-1.1e-2], [1000.0], [-1e-2])       # 1e-5 of the max: defined
    assert neg[0] == pytest.approx(0.1)


def test_arrays_broadcast_and_signs():
    rng = np.random.default_rng(1)
    st_max = rng.uniform(1, 10, 50)
    st_min = -rng.uniform(1, 10, 50)
    dyn_max = st_max * rng.uniform(0.9, 1.3, 50)
    dyn_min = st_min * rng.uniform(0.9, 1.3, 50)
    pos, neg, gov = impact(dyn_max, dyn_min, st_max, st_min)
    np.testing.assert_allclose(pos, dyn_max / st_max - 1)
    np.testing.assert_allclose(neg, dyn_min / st_min - 1)
    np.testing.assert_allclose(gov, np.maximum(pos, neg))


def test_impact_monitor_running_envelopes():
    rng = np.random.default_rng(7)
    n_out, n_steps = 6, 400
    t = np.linspace(0, 4 * np.pi, n_steps)[:, None]
    amp = np.array([3970.0, -3884.0, 100.0, 0.0, 500.0, -20.0])
    stream = amp * np.sin(t) ** 2 + 50 * rng.standard_normal((n_steps, n_out))
    st_max = np.array([3970.0, 0.0, 100.0, 0.0, 500.0, 10.0])
    st_min = np.array([-166.0, -3884.0, 0.0, 0.0, -50.0, -20.0])
    mon = ImpactMonitor(st_max, st_min)
    for k, row in enumerate(stream):
        mon.update(row)
        if k in (0, 57, n_steps - 1):          # the envelope is running, not only final
            np.testing.assert_array_equal(mon.dyn_max, stream[:k + 1].max(0))
            np.testing.assert_array_equal(mon.dyn_min, stream[:k + 1].min(0))
    assert mon.steps == n_steps
    pos, neg, gov = mon.impacts()
    rp, rn, rg = impact(stream.max(0), stream.min(0), st_max, st_min)
    np.testing.assert_array_equal(np.isnan(pos), np.isnan(rp))
    np.testing.assert_allclose(pos[~np.isnan(rp)], rp[~np.isnan(rp)])
    np.testing.assert_allclose(neg[~np.isnan(rn)], rn[~np.isnan(rn)])
    assert np.isnan(pos[1]) and np.isnan(neg[2]) and np.isnan(gov[3])
    assert pos[0] == pytest.approx(stream[:, 0].max() / 3970 - 1)
    assert neg[0] == pytest.approx(stream[:, 0].min() / -166 - 1)


def test_simulation_impacts_both_signs(tmp_path):
    """In a run, every member's impacts are its dynamic extremes over its static ones, per sign;
    bottom chords (tension only under a downward load) have no compression impact, while the
    interior diagonals have both."""
    from pathlib import Path

    import yaml

    from bridge_sim.analysis import simulate
    from bridge_sim.config import load_scenario

    root = Path(__file__).resolve().parent.parent
    data = {"name": "one axle", "bridge": str(root / "config" / "bridges" / "test_warren.yaml"),
            "tracks": [{"name": "t", "offset": "0 ft"}],
            "trains": [{"train": str(root / "test" / "fixtures" / "one_axle.yaml"), "track": "t"}],
            "speeds": ["60 mph"], "outputs": {"history": False}}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    res = simulate(load_scenario(path))[0]
    st, dy, im = res.static, res.dynamic, res.impact
    defined = st["member_max"] > 1e-6 * np.maximum(st["member_max"], -st["member_min"])
    np.testing.assert_allclose(im["member_pos"][defined], dy["member_max"][defined] / st["member_max"][defined] - 1)
    defined_n = st["member_min"] < -1e-6 * np.maximum(st["member_max"], -st["member_min"])
    np.testing.assert_allclose(im["member_neg"][defined_n], dy["member_min"][defined_n] / st["member_min"][defined_n] - 1)
    chords = [i for i, k in enumerate(res.member_kinds) if k == "bottom_chord"]
    assert len(chords) == 8
    assert np.all(np.isnan(im["member_neg"][chords])) and np.all(np.isfinite(im["member_pos"][chords]))
    # interior diagonals (10-13) see both signs; the end-panel diagonals 9 and 14 only one
    diagonals = [res.member_ids.index(m) for m in ("10", "11", "12", "13")]
    assert np.all(np.isfinite(im["member_pos"][diagonals])) and np.all(np.isfinite(im["member_neg"][diagonals]))
