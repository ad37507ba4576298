"""Statics of a determinate Warren truss against hand statics (method of joints and of sections)
and virtual work, the lever rule between the two planes (R-447 eqs. 7-12), and static
(Guyan) condensation to the vertical DOFs (§3).

The reference reads config/bridges/test_warren.yaml with PyYAML and its own unit factors, so
neither the engine's unit parser nor its stiffness assembly enters the reference values.
"""
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import yaml

from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_bridge
from bridge_sim.contact import ContactMap

ROOT = Path(__file__).resolve().parent.parent
WARREN = ROOT / "config" / "bridges" / "test_warren.yaml"
FT, IN = 0.3048, 0.0254
KSI = 6.894757293168361e6
UNIT = {"ft": FT, "in^2": IN * IN, "ksi": KSI}


def _si(text):
    number, unit = str(text).split(maxsplit=1)
    return float(number) * UNIT[unit.strip()]


@pytest.fixture(scope="module")
def hand():
    """Geometry of the Warren truss straight from the YAML, and a method-of-joints solver."""
    raw = yaml.safe_load(WARREN.read_text())
    ids = [str(j["id"]) for j in raw["joints"]]
    xy = np.array([[_si(j["x"]), _si(j["y"])] for j in raw["joints"]])
    members = [(str(m["id"]), ids.index(str(m["start"])), ids.index(str(m["end"])), _si(m["area"]))
               for m in raw["members"]]
    E = _si(raw["material"]["E"])
    supports = [(ids.index(str(s["joint"])), s["type"]) for s in raw["supports"]]
    # Equilibrium matrix: unknowns are the bar tensions and the reactions; 2 equations per joint.
    nj, nm = len(ids), len(members)
    cols = []
    L = np.zeros(nm)
    A = np.zeros(nm)
    for e, (_, i, j, area) in enumerate(members):
        d = xy[j] - xy[i]
        L[e], A[e] = np.hypot(*d), area
        u = d / L[e]
        col = np.zeros(2 * nj)
        col[2 * i:2 * i + 2] = u          # tension pulls joint i towards j
        col[2 * j:2 * j + 2] = -u
        cols.append(col)
    for k, kind in supports:
        for comp in ((0, 1) if kind == "pin" else (1,)):
            col = np.zeros(2 * nj)
            col[2 * k + comp] = 1.0
            cols.append(col)
    B = np.array(cols).T
    assert B.shape[0] == B.shape[1], "test truss must be statically determinate"

    def joints(loads):
        """Bar tensions (N) for downward joint loads {joint index: N} (method of joints, matrix form)."""
        P = np.zeros(2 * nj)
        for k, f in loads.items():
            P[2 * k + 1] = -f
        return np.linalg.solve(B, -P)[:nm]

    deck = [ids.index(str(d)) for d in raw["deck_joints"]]
    c = _si(raw["plane_spacing"])
    return dict(ids=ids, xy=xy, members=members, L=L, A=A, E=E, joints=joints, deck=deck, c=c,
                h=float(xy[:, 1].max()), span=float(xy[deck, 0].max() - xy[deck, 0].min()))


@pytest.fixture(scope="module")
def full():
    return BridgeModel(load_bridge(WARREN))


@pytest.fixture(scope="module")
def condensed():
    return BridgeModel(load_bridge(WARREN), condense="vertical")


def vertical_load(model, loads):
    """DOF load vector of downward joint loads {(plane, joint id): N} (Jv rows are up positive)."""
    nj = len(model.joint_ids) // 2
    F = np.zeros(model.n)
    for (plane, jid), f in loads.items():
        F -= f * model.Jv[plane * nj + model.joint_ids.index(jid)]
    return F


P = 100e3   # N


def test_sections_agree_with_joints(hand):
    """Two hand methods agree: a load P at midspan joint 3; sections about joints 7 and 2."""
    N = hand["joints"]({hand["ids"].index("3"): P})
    by_id = {m[0]: N[e] for e, m in enumerate(hand["members"])}
    h, x7, x2 = hand["h"], hand["xy"][hand["ids"].index("7"), 0], hand["xy"][hand["ids"].index("2"), 0]
    R = P / 2
    assert by_id["2"] == pytest.approx(R * x7 / h, rel=1e-12)          # bottom chord 2-3: M(x7) / h, tension
    assert by_id["5"] == pytest.approx(-R * x2 / h, rel=1e-12)         # top chord 6-7: -M(x2) / h
    Ld = hand["L"][[m[0] for m in hand["members"]].index("11")]
    assert abs(by_id["11"]) == pytest.approx(R * Ld / h, rel=1e-12)    # diagonal: V L_d / h
    assert by_id["8"] == pytest.approx(-R * Ld / h, rel=1e-12)         # end post in compression


@pytest.mark.parametrize("joint", ["2", "3", "4"])
def test_member_forces_and_deflection_point_load(hand, full, joint):
    """Load P at one deck joint of the near plane: member forces equal hand statics, the far plane
    carries nothing, and the midspan deflection equals virtual work Σ N n L / (E A)."""
    k = hand["ids"].index(joint)
    N = hand["joints"]({k: P})
    n_unit = hand["joints"]({hand["ids"].index("3"): 1.0})
    delta_mid = float(np.sum(N * n_unit * hand["L"] / (hand["E"] * hand["A"])))
    D = full.static(vertical_load(full, {(0, joint): P}))
    forces = full.member_force(D)
    nm = len(hand["members"])
    assert [full.member_ids[e] for e in range(nm)] == [m[0] for m in hand["members"]]
    np.testing.assert_allclose(forces[:nm], N, rtol=0, atol=1e-9 * P)
    np.testing.assert_allclose(forces[nm:], 0.0, atol=1e-9 * P)
    defl = full.joint_deflection(D)
    mid = full.joint_ids.index("3")
    assert defl[mid] == pytest.approx(delta_mid, rel=1e-9)
    assert delta_mid > 0
    # The same load on the far plane gives the mirror image.
    Df = full.static(vertical_load(full, {(1, joint): P}))
    np.testing.assert_allclose(full.member_force(Df)[nm:], N, rtol=0, atol=1e-9 * P)
    np.testing.assert_allclose(full.member_force(Df)[:nm], 0.0, atol=1e-9 * P)
    assert full.joint_deflection(Df)[len(hand["ids"]) + mid] == pytest.approx(delta_mid, rel=1e-9)


def test_deflection_all_joints_virtual_work(hand, full):
    """Every joint's vertical deflection under P at joint 2 (an unsymmetric case) by virtual work."""
    N = hand["joints"]({hand["ids"].index("2"): P})
    D = full.static(vertical_load(full, {(0, "2"): P}))
    defl = full.joint_deflection(D)
    for k, jid in enumerate(hand["ids"]):
        n_unit = hand["joints"]({k: 1.0})
        ref = float(np.sum(N * n_unit * hand["L"] / (hand["E"] * hand["A"])))
        assert defl[k] == pytest.approx(ref, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("y_ft", [-6.0, 0.0, 3.75, 10.0])
@pytest.mark.parametrize("x_ft", [50.0, 37.5, 80.0])
def test_lever_rule(hand, full, y_ft, x_ft):
    """A wheel at (x, y): far plane takes λ = (y + c/2)/c, near 1 − λ (eqs. 11-12), and within a
    panel the load splits linearly onto its two deck joints."""
    c = hand["c"]
    x, y = x_ft * FT, y_ft * FT
    lam = (y + c / 2) / c
    cm = ContactMap(full.deck_x, full.plane_spacing, np.array([y]))
    idx, w = cm.weights(np.array([[x]]))
    deck_loads = cm.to_deck(np.array([[P]]), idx, w)[0]      # downward joint loads, [near deck, far deck]
    D = full.static(-(deck_loads @ full.Jdeck))
    # hand: panel split, then lever rule
    dx = hand["xy"][hand["deck"], 0]
    p = int(np.searchsorted(dx, x, side="right") - 1)
    a = (x - dx[p]) / (dx[p + 1] - dx[p])
    loads = {hand["deck"][p]: (1 - a) * P, hand["deck"][p + 1]: a * P}
    N = hand["joints"](loads)
    nm = len(hand["members"])
    forces = full.member_force(D)
    np.testing.assert_allclose(forces[:nm], (1 - lam) * N, rtol=0, atol=1e-9 * P)
    np.testing.assert_allclose(forces[nm:], lam * N, rtol=0, atol=1e-9 * P)
    assert deck_loads.sum() == pytest.approx(P, rel=1e-12)
    assert deck_loads[full.n_deck:].sum() == pytest.approx(lam * P, rel=1e-12)


def test_condensed_statics_exact(full, condensed):
    """Static condensation is exact for loads at the retained (vertical) DOFs."""
    for loads in ({(0, "3"): P}, {(0, "2"): P, (1, "4"): 0.3 * P}, {(1, "5"): P}):
        Df, Dc = full.static(vertical_load(full, loads)), condensed.static(vertical_load(condensed, loads))
        ff, fc = full.member_force(Df), condensed.member_force(Dc)
        np.testing.assert_allclose(fc, ff, rtol=0, atol=1e-9 * P)
        jf, jc = full.joint_deflection(Df), condensed.joint_deflection(Dc)
        np.testing.assert_allclose(jc, jf, rtol=0, atol=1e-9 * np.abs(jf).max())


def test_condensed_frequencies(full, condensed):
    """Lowest frequencies, condensed against full.

    * Guyan reduction is a Rayleigh-Ritz projection, so by Courant-Fischer the k-th condensed
      eigenvalue is ≥ the k-th full one, for every k.
    * Tolerance for the first mode, derived (not tuned): write the exact full mode φ (φᵀMφ = 1) as
      u + e with u = T φ_v in the condensed space and e in the horizontal (slave) DOFs only. Then
      u ⊥_K e, and the slave rows of (K − λM)φ = 0 give K_cc e = λ M_cc φ_c (lumped M). With
      q = eᵀKe/λ: uᵀKu = λ(1 − q), uᵀMu ≥ 1 − 2q, so λ_G ≤ λ (1 − q)/(1 − 2q), and
      q = λ φ_cᵀ M_cc K_cc⁻¹ M_cc φ_c ≤ μ_c λ/λ_s, where λ_s is the lowest eigenvalue of the
      horizontal DOFs with the vertical ones held (K_cc, M_cc) and μ_c the mode's horizontal
      kinetic-energy share. Both come from the full model, so the bound is computed here.
      For this truss λ1/λ_s ≈ 0.31, μ_c ≈ 0.21: frequency error ≤ about 3.7 % (measured 2.3 %).
    """
    ff = full.modes().frequencies
    fc = condensed.modes().frequencies
    assert condensed.n == 14            # (9 joints − 2 supported) × 2 planes: the vertical DOFs
    assert np.all(fc >= ff[:fc.size] * (1 - 1e-12))
    K, M = full.K_full, full.M_full
    c = ~full.Jv.any(axis=0)            # horizontal DOFs
    lam_s = sla.eigh(K[np.ix_(c, c)], M[np.ix_(c, c)], eigvals_only=True)[0]
    phi = full.modes().shapes[:, 0]     # mass-normalised
    lam = (2 * np.pi * ff[0]) ** 2
    mu_c = float(phi[c] @ M[np.ix_(c, c)] @ phi[c])
    q = mu_c * lam / lam_s
    assert 0 < q < 0.5
    bound = np.sqrt((1 - q) / (1 - 2 * q))          # on the frequency ratio
    assert 1.0 <= fc[0] / ff[0] <= bound
    assert 1.0 <= fc[1] / ff[1] <= bound            # the far plane's twin
