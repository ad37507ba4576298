"""A train that starts with axles on the span (docs/scenarios.md, `trains[i].start`).

At t = 0 the bridge is at rest and undeflected, so axles already on the span load it as a step,
and the response to that sudden load is part of every impact of the run: on the test Warren truss
(a 100 ft span) two test cars starting 75 ft onto it give its bottom chords about 200 % against 9 %
from the default start. By default a train starts off the span (its first axle on the first deck
joint, a support); a start on the span is warned about, naming the train and how far onto the span
its first axle is, and every report it writes carries the same line.
"""
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim.analysis import simulate
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_scenario
from bridge_sim.errors import InputWarning

ROOT = Path(__file__).resolve().parent.parent
FT = 0.3048
SPAN = 100 * FT                    # config/bridges/test_warren.yaml: deck joints at 0 ... 100 ft


def scenario(tmp_path, start=None, direction="forward", units=None, speeds=("40 mph",)):
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "test_warren.yaml").read_text())
    sc["bridge"] = str(ROOT / "config" / "bridges" / "test_warren.yaml")
    train = {"train": str(ROOT / "config" / "trains" / "test_two_cars.yaml"), "track": "main", "direction": direction}
    if start is not None:
        train["start"] = start
    sc["trains"] = [train]
    sc["speeds"] = list(speeds)
    sc["outputs"] = {"members": "all", "joints": "report", "history": False, "units": units or {}}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(sc))
    return path


def loaded(path):
    """The scenario and the input warnings its loading gave."""
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        sc = load_scenario(path)
    return sc, [str(w.message) for w in got if issubclass(w.category, InputWarning)]


@pytest.mark.parametrize("start", [None, "0 ft", "-5 ft", "-200 ft"])
def test_a_train_off_the_span_gives_no_warning(tmp_path, start):
    sc, got = loaded(scenario(tmp_path, start))
    assert got == [] and sc.warnings == []


def test_a_train_starting_on_the_span_is_named_with_how_far(tmp_path):
    """First axle 30 ft onto the span: 9.144 m (outputs in m), the start as written; axles 0, 6 ft
    of the first car are on it (40 and 46 ft behind are not), 2 of the train's 8."""
    path = scenario(tmp_path, "30 ft")
    sc, got = loaded(path)
    assert len(got) == 1
    line = got[0]
    assert line.startswith(f"{path}: trains[0].start: train 'Two test cars' starts with its first axle 9.144 m onto "
                           f"the span (start '30 ft'), 2 of its 8 axles on it: ")
    assert "sudden load" in line and "at or before x = 0 m" in line
    assert sc.warnings == [line[len(f"{path}: "):]]


def test_the_distance_is_in_the_outputs_length_unit_and_reverse_counts_from_the_far_end(tmp_path):
    """Reverse, first axle at 80 ft: 20 ft onto the span from its far end (outputs in ft)."""
    sc, got = loaded(scenario(tmp_path, "80 ft", direction="reverse", units={"length": "ft"}))
    assert len(got) == 1
    assert "starts with its first axle 20 ft onto the span (start '80 ft'), 2 of its 8 axles on it" in got[0]
    assert "at or beyond x = 100 ft" in got[0]


def test_a_train_whose_first_axle_is_past_the_span_but_others_on_it_is_named(tmp_path):
    """First axle at 120 ft, past the far end: the axles 0, 6, 40, 46 ft behind it and the second
    car's 54, 60, 94, 100 ft are at 120, 114, 80, 74, 66, 60, 26, 20 ft: 6 on the span."""
    sc, got = loaded(scenario(tmp_path, "120 ft"))
    assert len(got) == 1
    assert "first axle 36.58 m onto the span, past its far end (30.48 m long)" in got[0]
    assert "6 of its 8 axles on it" in got[0]


def test_the_warning_is_about_a_real_effect(tmp_path):
    """Why it is worth a warning: started 75 ft onto the span, the bottom chords' impact is a step
    response, many times that of the same train run on from the span's end."""
    impacts = {}
    for name, start in (("default", None), ("on span", "75 ft")):
        (tmp_path / name).mkdir()
        sc, _ = loaded(scenario(tmp_path / name, start))
        model = BridgeModel(sc.bridge)
        chords = [i for i, k in enumerate(model.member_kinds) if k == "bottom_chord"]
        r = simulate(sc, ic=sc.initial_conditions[0])[0]
        impacts[name] = float(np.nanmax(r.impact["member_gov"][chords])) * 100
    print(f"\nbottom chord impact: from the span's end {impacts['default']:.1f} %, 75 ft onto it {impacts['on span']:.1f} %")
    assert impacts["default"] < 20 and impacts["on span"] > 5 * impacts["default"]


def test_a_sweep_warns_once_and_every_report_carries_the_warning(tmp_path):
    """bridge-sim sweep with two workers and one case a batch (each worker loads the scenario
    again): one warning line on stderr, and the same line heads impact.md, tables.md and table7.md."""
    path = scenario(tmp_path, "30 ft", speeds=("40 mph", "60 mph"))
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "bridge_sim.cli", "sweep", str(path), "--out", str(out), "--quiet",
                        "--workers", "2", "--batch", "1"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    # the sudden load also pulls a wheel off the rail: that is the contact-tension warning, a line of its own
    lines = [line for line in p.stderr.splitlines() if line.strip() and "a contact force went below zero" not in line]
    assert len(lines) == 1 and lines[0].startswith(f"warning: {path}: trains[0].start: train 'Two test cars' "
                                                   "starts with its first axle 9.144 m onto the span"), p.stderr
    problem = lines[0][len("warning: "):]
    for name in ("impact.md", "tables.md", "table7.md"):
        assert f"**Warning: {problem}**" in (out / name).read_text(), name
