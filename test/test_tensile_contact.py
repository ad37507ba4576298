"""Contact in tension: R-447's wheels never leave the rail (§2.2), so a contact force can go below
zero (the wheel pulls on the rail). Every table and summary states, per speed, the share of cases
in which that happened, and warns that those results assume a wheel that cannot lift.

The cases are built to go tensile or not, and the share the tables give is checked against the
contact-force histories of the same cases (outputs.vehicle_history), recorded apart from the
engine's own count:
* a light car (10 t body on the test car's springs) on a harmonic profile whose wavelength puts its
  bounce in resonance at 60 mph: with 3 mm the contact stays compressive without an initial
  condition and goes tensile with the 0.5 in bounce and 0.04 rad roll (a share of 1 of 2 at each
  speed); with 20 mm it goes tensile in every case;
* the test scenario's own 100 t cars on level rails: never tensile, no warning.
"""
import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest

from bridge_sim import cli, results
from bridge_sim.analysis import simulate
from bridge_sim.config import load_scenario
from test_bad_input import make_tree

ASSUMPTION = "assume a wheel that cannot leave the rail"
K_WHEEL = 11200 * 4.4482216152605 / 0.0254          # the test car's spring, N/m
BODY = 10000.0                                       # kg: a light car
RESONANT = 60 * 0.44704 / (math.sqrt(4 * K_WHEEL / BODY) / (2 * math.pi))   # m: bounce in resonance at 60 mph


def light(d):
    d["vehicle_types"]["car"].update(body_mass=f"{BODY:g} kg", pitch_inertia="2.0e6 kg*m^2", roll_inertia="1.5e4 kg*m^2")


def harmonic_tree(tmp_path, amplitude, speeds=("40 mph", "60 mph"), ics=None):
    def scenario(d):
        d["speeds"] = list(speeds)
        if ics is not None:
            d["initial_conditions"] = ics
        d["tracks"][0]["irregularity"] = {"model": "harmonic", "amplitude": amplitude, "wavelength": f"{RESONANT} m",
                                          "approach": "50 m"}
    return make_tree(tmp_path, scenario=scenario, train=light)["scenarios"]


def contact_minima(path):
    """{(ic, speed m/s): the smallest contact force of any wheel at any step} from the histories."""
    sc = load_scenario(path)
    sc.outputs.vehicle_history = True
    out = {}
    for ic in sc.initial_conditions:
        for r in simulate(sc, ic=ic):
            out[(ic.name, r.speed)] = float(np.min(r.history["contact_force"]))
    return out


def shares_from_histories(minima):
    """{speed m/s: (tensile, cases)} from contact_minima."""
    out = {}
    for (_, v), lowest in minima.items():
        k, n = out.get(v, (0, 0))
        out[v] = (k + (lowest < 0.0), n + 1)
    return out


def line_of(text):
    m = re.search(r"Contact in tension \(cases in which a wheel's contact force went below zero, per speed\): (.*)\.", text)
    assert m, text[:2000]
    return m.group(1)


def sweep(path, out, capsys):
    capsys.readouterr()
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    return capsys.readouterr()


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_sweep_states_the_share_of_tensile_cases_per_speed_and_warns(tmp_path, capsys):
    path = harmonic_tree(tmp_path, "3 mm")
    minima = contact_minima(path)
    # the cases are what they were built to be: compressive without, tensile with the initial bounce
    assert all(v > 5e3 for (ic, _), v in minima.items() if ic == "none"), minima
    assert all(v < -5e4 for (ic, _), v in minima.items() if ic == "bounce_roll"), minima
    want = shares_from_histories(minima)
    assert sorted(want.values()) == [(1, 2), (1, 2)]
    out = tmp_path / "out"
    cap = sweep(path, out, capsys)
    expected = "40 mph 1 of 2 (50 %); 60 mph 1 of 2 (50 %)"
    for name in ("tables.md", "table7.md", "impact.md"):
        text = (out / name).read_text()
        assert line_of(text) == expected, name
        assert "**Warning:** a contact force went below zero in 2 of 4 cases" in text and ASSUMPTION in text, name
    assert expected in cap.out
    assert "warning: a contact force went below zero in 2 of 4 cases" in cap.err and ASSUMPTION in cap.err
    # the CSVs: per case, per speed, per table
    cases = rows(out / "cases.csv")
    for r in cases:
        ic = r["initial_condition"]
        v = next(v for (i, v) in minima if i == ic and f"{v / 0.44704:.0f}" == r["speed [mph]"])
        assert (int(r["tensile_contact_steps [-]"]) > 0) == (minima[(ic, v)] < 0)
        assert float(r["tensile_contact_share_at_speed [-]"]) == 0.5
    steps = {(r["initial_condition"], r["speed [mph]"]): r["tensile_contact_steps [-]"] for r in cases}
    for r in rows(out / "impact.csv"):
        assert r["tensile_contact_steps [-]"] == steps[(r["initial_condition"], r["speed [mph]"])]
    for ic, share in (("none", 0.0), ("bounce_roll", 1.0)):
        table = rows(out / f"table_{ic}.csv")
        assert table and all(float(r[f"tensile_contact_share @ {h} [-]"]) == share for r in table for h in ("40 mph", "60 mph"))
    t7 = rows(out / "table7.csv")
    assert t7 and all(float(r["tensile_contact_share_at_speed [-]"]) == 0.5 for r in t7)


def test_a_level_track_sweep_states_zero_and_gives_no_warning(tmp_path, capsys):
    path = make_tree(tmp_path)["scenarios"]
    assert all(v > 1e4 for v in contact_minima(path).values())
    out = tmp_path / "out"
    cap = sweep(path, out, capsys)
    for name in ("tables.md", "table7.md", "impact.md"):
        text = (out / name).read_text()
        assert line_of(text) == "40 mph 0 of 2 (0 %); 60 mph 0 of 2 (0 %)", name
        assert "Warning" not in text and ASSUMPTION not in text, name
    assert "warning" not in cap.err.lower()
    assert {r["tensile_contact_share_at_speed [-]"] for r in rows(out / "cases.csv")} == {"0.0"}
    assert {r["tensile_contact_steps [-]"] for r in rows(out / "impact.csv")} == {"0"}


@pytest.mark.parametrize("amplitude, tensile", [("20 mm", True), (None, False)])
def test_a_single_run_says_it_too(tmp_path, capsys, amplitude, tensile):
    ics = [{"name": "none"}]
    if amplitude is None:
        path = make_tree(tmp_path, scenario=lambda d: d.update(initial_conditions=ics))["scenarios"]
    else:
        path = harmonic_tree(tmp_path, amplitude, ics=ics)
    lowest = contact_minima(path)
    got = {v: m for (_, v), m in lowest.items()}[60 * 0.44704]
    assert (got < 0) == tensile, got
    capsys.readouterr()
    out = tmp_path / "run"
    assert cli.main(["run", str(path), "--speed", "60 mph", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    md = (out / "impact.md").read_text()
    assert line_of(md) == ("60 mph 1 of 1 (100 %)" if tensile else "60 mph 0 of 1 (0 %)")
    assert (ASSUMPTION in md) == tensile and ("**Warning:**" in md) == tensile
    assert (ASSUMPTION in err) == tensile and ("tensile contact force" in err) == tensile


def test_contact_forces_not_seen_are_not_counted_as_compressive():
    """A ROS run whose vehicle states did not all arrive (analysis.streamed_case_result) does not
    know its contact: the share leaves it out and says so, rather than counting it as 0."""
    from types import SimpleNamespace
    seen = [SimpleNamespace(speed=20.0, tensile_steps=0, tensile_known=True),
            SimpleNamespace(speed=20.0, tensile_steps=5, tensile_known=True),
            SimpleNamespace(speed=30.0, tensile_steps=0, tensile_known=False),
            SimpleNamespace(speed=20.0, tensile_steps=0, tensile_known=False)]
    shares = results.tensile_shares(seen, [30.0, 20.0])
    assert shares == [(30.0, 1, 0, 1), (20.0, 3, 1, 1)]
    assert np.isnan(results.share_of(shares[0])) and results.share_of(shares[1]) == 0.5
    text = results.tensile_line(shares, lambda v: f"{v:g} m/s")
    assert text.endswith("30 m/s not known; 20 m/s 1 of 2 (50 %), 1 case(s) not known.")
    assert results.tensile_warning(shares).startswith("a contact force went below zero in 1 of 2 cases")
    assert results.tensile_warning(shares[:1]) == ""
