"""AREMA impact limits (R-447 Table 7): the formulas, and the Table 7 totals for the two bridges.

Reference formulas (percent of live load; L in ft, S the truss spacing in ft), written out here:
    diesel/electric:  40 − 3L²/1600 (L < 80),  16 + 600/(L − 30) (L ≥ 80)
    steam:            60 − L²/500 (L < 100), 1800/(L − 40) + 10 (L ≥ 100)  beams, stringers, floor beams, hangers
                      4000/(L + 25) + 15                                     truss members
    rocking:          100/S;   ballasted deck: 90 % of the vertical effect
"""
import numpy as np
import pytest
import yaml

from bridge_sim import arema
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_bridge

FT = 0.3048
PRIEST = dict(span=200.0, panel=25.0, S=19 + 4 / 12)
DEVIL = dict(span=300.0, panel=30.0, S=22.0)
TRUSS_KINDS = ("bottom_chord", "top_chord", "diagonal", "end_post")


def ref_vertical(L, steam=False, truss=False):
    if steam:
        if truss:
            return 4000 / (L + 25) + 15
        return 60 - L * L / 500 if L < 100 else 1800 / (L - 40) + 10
    return 40 - 3 * L * L / 1600 if L < 80 else 16 + 600 / (L - 30)


def limit(kind, bridge, **kw):
    return arema.limit_percent(kind, bridge["span"] * FT, bridge["panel"] * FT, bridge["S"] * FT, **kw)


@pytest.mark.parametrize("L", [10.0, 25.0, 30.0, 50.0, 79.9, 80.0, 80.1, 99.9, 100.0, 150.0, 200.0, 300.0, 400.0])
@pytest.mark.parametrize("steam", [False, True])
@pytest.mark.parametrize("truss", [False, True])
def test_vertical_effect_formulas(L, steam, truss):
    assert float(arema.vertical_effect(L, steam=steam, truss=truss)) == pytest.approx(ref_vertical(L, steam, truss), rel=1e-12)


def test_branch_values_at_the_breaks():
    """Actual values at the breaks: the two diesel branches meet at 80 ft (28 % from both: 40 − 12
    and 16 + 12), and so do the two steam beam branches at 100 ft (40 %) — the value is continuous,
    only the slope jumps (−0.30 %/ft below 80 ft, −0.24 %/ft above)."""
    below, above = 40 - 3 * 80.0**2 / 1600, 16 + 600 / (80.0 - 30)
    assert below == pytest.approx(28.0) and above == pytest.approx(28.0)
    assert float(arema.vertical_effect(80.0)) == pytest.approx(28.0, rel=1e-12)
    assert float(arema.vertical_effect(80.0 - 1e-9)) == pytest.approx(28.0, rel=1e-9)
    h = 1e-4
    slope_below = (float(arema.vertical_effect(80 - h)) - float(arema.vertical_effect(80 - 2 * h))) / h
    slope_above = (float(arema.vertical_effect(80 + 2 * h)) - float(arema.vertical_effect(80 + h))) / h
    assert slope_below == pytest.approx(-0.30, abs=1e-3)
    assert slope_above == pytest.approx(-0.24, abs=1e-3)
    assert float(arema.vertical_effect(100.0, steam=True)) == pytest.approx(40.0, rel=1e-12)
    assert float(arema.vertical_effect(100.0 - 1e-9, steam=True)) == pytest.approx(40.0, rel=1e-9)


def test_rocking_and_ballast():
    S = 19 + 4 / 12
    assert arema.rocking_effect(S) == pytest.approx(100 / S)
    for kind, L in (("diagonal", 200.0), ("hanger", 25.0)):
        full = arema.limit_percent(kind, 200 * FT, 25 * FT, S * FT)
        ballasted = arema.limit_percent(kind, 200 * FT, 25 * FT, S * FT, ballasted=True)
        assert full == pytest.approx(ref_vertical(L) + 100 / S, rel=1e-12)
        assert ballasted == pytest.approx(0.9 * ref_vertical(L) + 100 / S, rel=1e-12)   # rocking not reduced
    # steam: truss members use 4000/(L+25)+15 with the span, hangers the beam formula with the panel
    assert arema.limit_percent("top_chord", 200 * FT, 25 * FT, S * FT, steam=True) == pytest.approx(4000 / 225 + 15 + 100 / S)
    assert arema.limit_percent("hanger", 200 * FT, 25 * FT, S * FT, steam=True) == pytest.approx(60 - 625 / 500 + 100 / S)
    assert arema.limit_percent("girder", 120 * FT, 10 * FT, 8 * FT, steam=True) == pytest.approx(1800 / 80 + 10 + 100 / 8)


@pytest.mark.parametrize("kind", TRUSS_KINDS)
def test_table7_priest_river_truss_members(kind):
    value = limit(kind, PRIEST)
    assert value == pytest.approx(16 + 600 / 170 + 100 / PRIEST["S"], rel=1e-12)
    assert round(value, 1) == 24.7


def test_table7_priest_river_hanger():
    value = limit("hanger", PRIEST)                  # L = the 25 ft panel
    assert value == pytest.approx(40 - 3 * 625 / 1600 + 100 / PRIEST["S"], rel=1e-12)
    assert round(value, 1) == 44.0


@pytest.mark.parametrize("kind", TRUSS_KINDS)
def test_table7_devils_river_truss_members(kind):
    value = limit(kind, DEVIL)
    assert value == pytest.approx(16 + 600 / 270 + 100 / 22, rel=1e-12)
    assert round(value, 1) == 22.8


def test_table7_devils_river_hanger_discrepancy():
    """Table 7 prints 42.8 % for the Devil's River hangers. With 30 ft panels the formula gives
    38.3125 + 4.5455 = 42.858 %, which rounds to 42.9, not 42.8. Rounding to 42.8 needs a panel
    between about 30.07 and 30.94 ft. Asserted as the formula gives it; the mismatch is reported."""
    value = limit("hanger", DEVIL)
    assert value == pytest.approx(40 - 3 * 900 / 1600 + 100 / 22, rel=1e-12)
    assert value == pytest.approx(42.857955, abs=1e-6)
    assert round(value, 1) == 42.9
    lo, hi = [np.sqrt((40 + 100 / 22 - p) * 1600 / 3) for p in (42.85, 42.75)]
    assert 30.06 < lo < 30.08 and 30.93 < hi < 30.95
    for L_ft in (lo + 0.01, 30.5, hi - 0.01):
        assert round(arema.limit_percent("hanger", 300 * FT, L_ft * FT, 22 * FT), 1) == 42.8
    assert round(arema.limit_percent("hanger", 300 * FT, (lo - 0.01) * FT, 22 * FT), 1) == 42.9


def _pratt(tmp_path, panels_ft, height_ft, spacing):
    """A Pratt truss with hangers (verticals) at every interior deck joint, written as bridge YAML."""
    xs = np.concatenate([[0.0], np.cumsum(panels_ft)])
    n = len(panels_ft)
    joints = [{"id": i + 1, "x": f"{x} ft", "y": "0 ft"} for i, x in enumerate(xs)]
    top = {i: n + 1 + i for i in range(1, n)}           # top joint above bottom joint i (0-based)
    joints += [{"id": top[i], "x": f"{xs[i]} ft", "y": f"{height_ft} ft"} for i in range(1, n)]
    members, mid = [], 0

    def add(a, b, kind):
        nonlocal mid
        mid += 1
        members.append({"id": mid, "start": a, "end": b, "area": "20 in^2", "kind": kind})
    for i in range(n):
        add(i + 1, i + 2, "bottom_chord")
    for i in range(1, n - 1):
        add(top[i], top[i + 1], "top_chord")
    add(1, top[1], "end_post")
    add(top[n - 1], n + 1, "end_post")
    for i in range(1, n):
        add(top[i], i + 1, "hanger")
    for i in range(1, n - 1):                           # Pratt diagonals towards midspan
        add(top[i], i + 2, "diagonal") if i < n / 2 else add(top[i + 1], i + 1, "diagonal")
    data = {"name": "Pratt with hangers", "kind": "truss", "plane_spacing": spacing,
            "material": {"E": "29000 ksi", "density": "490 lb/ft^3"}, "joints": joints, "members": members,
            "supports": [{"joint": 1, "type": "pin"}, {"joint": n + 1, "type": "roller"}],
            "deck_joints": list(range(1, n + 2))}
    path = tmp_path / "pratt.yaml"
    path.write_text(yaml.safe_dump(data))
    return BridgeModel(load_bridge(path))


def test_member_limits_priest_river_geometry(tmp_path):
    model = _pratt(tmp_path, [25.0] * 8, 30.0, "19 ft 4 in")
    lim = arema.member_limits(model) * 100
    for kind, pct in zip(model.member_kinds, lim):
        if kind == "hanger":
            assert pct == pytest.approx(40 - 3 * 625 / 1600 + 100 / PRIEST["S"], rel=1e-9)
        else:
            assert pct == pytest.approx(16 + 600 / 170 + 100 / PRIEST["S"], rel=1e-9)
    assert sum(k == "hanger" for k in model.member_kinds) == 14          # 7 per plane


def test_member_limits_use_longer_adjacent_panel(tmp_path):
    """Hangers take L = the longer of the two panels beside their deck joint."""
    panels = [20.0, 30.0, 25.0, 25.0, 30.0, 20.0]
    model = _pratt(tmp_path, panels, 25.0, "22 ft")
    lim = arema.member_limits(model) * 100
    span = sum(panels)
    hangers = [(m, pct) for m, k, pct in zip(model.member_ids, model.member_kinds, lim) if k == "hanger"]
    spec = model.spec
    by_id = {m.id: m for m in spec.members}
    xs = np.concatenate([[0.0], np.cumsum(panels)])
    for mid, pct in hangers[:5]:                      # near plane
        k = int(by_id[mid].end) - 1                   # the hanger's deck joint (0-based)
        L = max(panels[k - 1], panels[k])
        assert pct == pytest.approx(ref_vertical(L) + 100 / 22, rel=1e-9), (mid, xs[k])
    for m, k, pct in zip(model.member_ids, model.member_kinds, lim):
        if k != "hanger":
            assert pct == pytest.approx(ref_vertical(span) + 100 / 22, rel=1e-9)
    # the far plane's hangers get the same limits as the near plane's
    assert [p for _, p in hangers[5:]] == pytest.approx([p for _, p in hangers[:5]])
