"""Every output of a girder sweep with histories (issue 20: it ended in KeyError 'member_force_N'
in report.py after the whole run, since a girder's histories hold moments, not axial forces).

A 24 m girder of 12 elements (each plane one girder) crossed on the centre track by one sprung
mass (40 t, test/fixtures/sprung_mass.yaml), through ``bridge-sim sweep`` with npz histories:
the tables, Table 7, the impact plots and the history plots are written; the history plot of a
member shows its midpoint moment in the scenario's unit, read from ``member_moment_Nm``; the
static pass in the history file has the closed-form peak moment of a panel-point girder; the
Foxglove layout's member plot calls it a moment. The
member quantity follows the bridge's kind, not its members' kind names: a truss whose members
are all labelled ``girder`` keeps axial forces (``member_force_N``) and its report too.
"""
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim import cli, foxglove, plotting
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_bridge

FIXTURES = Path(__file__).resolve().parent / "fixtures"
ROOT = Path(__file__).resolve().parent.parent
L, ELEMENTS, MASS = 24.0, 12, 40000.0
G = 9.80665


def write_girder(d, section_modulus=None):
    g = {"length": L, "elements": ELEMENTS, "EI": 8.0e9, "mass_per_length": 4500.0}
    if section_modulus:
        g["section_modulus"] = section_modulus
    (d / "girder.yaml").write_text(yaml.safe_dump({"name": "Test girder, 24 m", "kind": "girder",
                                                   "plane_spacing": 6.0, "girder": g}))
    return d / "girder.yaml"


def write_scenario(d, bridge, history_format="npz"):
    path = d / "scenario.yaml"
    path.write_text(yaml.safe_dump({
        "name": "Sprung mass on a girder", "bridge": str(bridge),
        "tracks": [{"name": "centre", "offset": 0.0, "rail_spacing": 1.5}],
        "trains": [{"train": str(FIXTURES / "sprung_mass.yaml"), "track": "centre"}],
        "speeds": [25.0, 45.0],
        "outputs": {"members": "all", "joints": "all", "history": True, "history_format": history_format,
                    "vehicle_history": True, "units": {"moment": "kN*m", "speed": "km/h"}}}))
    return path


def sweep(tmp_path, scenario, monkeypatch):
    """`bridge-sim sweep`; the history plots' data captured on the way (the plots still drawn)."""
    drawn = []
    original = plotting.history_vs_static

    def capture(path, t, dynamic, t_static, static, title, ylabel):
        drawn.append((Path(path).name, np.array(dynamic), np.array(static), ylabel))
        return original(path, t, dynamic, t_static, static, title, ylabel)

    monkeypatch.setattr(plotting, "history_vs_static", capture)
    out = tmp_path / "out"
    assert cli.main(["sweep", str(scenario), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    return out, drawn


def test_girder_sweep_with_histories_writes_its_report(tmp_path, monkeypatch):
    out, drawn = sweep(tmp_path, write_scenario(tmp_path, write_girder(tmp_path)), monkeypatch)
    for name in ("impact.csv", "impact.md", "cases.csv", "tables.md", "table_none.csv", "table7.md", "table7.csv"):
        assert (out / name).stat().st_size > 100, name
    plots = {p.name for p in (out / "plots").glob("*.png")}
    assert {"impact_girder.png", "impact_nodes.png"} <= plots
    hist = sorted(p for p in plots if p.startswith("history_"))
    assert len(hist) == 2 and hist[0].startswith("history_member_") and hist[1].startswith("history_node_"), plots
    assert "MOMENT [kN*m]" in (out / "tables.md").read_text()

    # the member history plot: that member's midpoint moment, in kN*m, dynamic and static
    name, dyn, stat, ylabel = next(x for x in drawn if x[0].startswith("history_member_"))
    assert ylabel == "moment [kN*m]"
    mid, case = name[len("history_member_"):-len(".png")].split("_", 1)
    with np.load(out / f"history_{case}.npz") as h:
        assert "member_force_N" not in h and "static_member_force_N" not in h
        col = [str(x) for x in h["member_ids"]].index(mid)
        np.testing.assert_allclose(dyn, h["member_moment_Nm"][:, col] / 1e3, rtol=1e-12)
        np.testing.assert_allclose(stat, h["static_member_moment_Nm"][:, col] / 1e3, rtol=1e-12)
        static_all = h["static_member_moment_Nm"]
        ids = [str(x) for x in h["member_ids"]]
    # closed form: each plane takes half the weight (centre track); the static pass is exact at the
    # joints, and an element's midpoint moment peaks with the load at one of its ends
    P = MASS * G / 2
    a = L / ELEMENTS
    for k in (0, ELEMENTS // 2 - 1, ELEMENTS - 2):
        xe, xm, xf = k * a, (k + 0.5) * a, (k + 1) * a
        peak = max(P * xe * (L - xm) / L, P * xm * (L - xf) / L)
        for far in (False, True):
            col = ids.index(f"F{k + 1}" if far else str(k + 1))
            assert static_all[:, col].max() == pytest.approx(peak, rel=1e-9)


def test_girder_csv_histories_name_the_moment(tmp_path, monkeypatch):
    """CSV histories of a girder name the member columns moments, in the moment unit."""
    out, _ = sweep(tmp_path, write_scenario(tmp_path, write_girder(tmp_path, "0.02 m^3"), "csv"), monkeypatch)
    head = (out / "history_25.0_none.csv").read_text().splitlines()[0].split(",")
    assert "member 1 moment [kN*m]" in head and not any(" force [" in c for c in head)
    assert (out / "tables.md").is_file() and (out / "table7.csv").is_file()


def test_truss_of_girder_kind_members_keeps_axial_forces(tmp_path, monkeypatch):
    """The quantity is the bridge's (truss: axial force), whatever its members' kind names."""
    b = yaml.safe_load((ROOT / "config" / "bridges" / "test_warren.yaml").read_text())
    for m in b["members"]:
        m["kind"] = "girder"
    b["report"] = {"members": [2, 5], "joints": [3]}
    (tmp_path / "truss.yaml").write_text(yaml.safe_dump(b, sort_keys=False))
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "test_warren.yaml").read_text())
    sc.update(bridge=str(tmp_path / "truss.yaml"), speeds=["60 mph"], initial_conditions=[{"name": "none"}])
    sc["trains"][0]["train"] = str(ROOT / "config" / "trains" / "test_two_cars.yaml")
    (tmp_path / "scenario.yaml").write_text(yaml.safe_dump(sc, sort_keys=False))
    out, drawn = sweep(tmp_path, tmp_path / "scenario.yaml", monkeypatch)
    with np.load(out / "history_60_mph_none.npz") as h:
        assert "member_force_N" in h and "static_member_force_N" in h and "member_moment_Nm" not in h
    assert any(x[0].startswith("history_member_") and x[3].startswith("stress") for x in drawn)


def test_foxglove_layout_names_a_girders_moment(tmp_path):
    model = BridgeModel(load_bridge(write_girder(tmp_path)))
    title = foxglove.layout(model)["configById"]["Plot!hanger"]["foxglovePanelTitle"]
    assert "midpoint moment" in title and title.endswith("(N m)") and "axial" not in title
