"""Bad input through the CLI: exit code 2 and one line `error: FILE: KEY: PROBLEM`, never a traceback.

Each case copies the test scenario, bridge and train (config/scenarios/test_warren.yaml,
config/bridges/test_warren.yaml, config/trains/test_two_cars.yaml) into tmp_path/config/..., so the
names resolve as in a real tree, breaks one thing and runs `bridge-sim`. Most cases call
`bridge_sim.cli.main` in process; the cases marked SUB run `python -m bridge_sim.cli` in a real
subprocess, so that nothing (a warning, a traceback) can reach the terminal unseen.
"""
import copy
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import yaml

from bridge_sim import cli
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_scenario
from bridge_sim.coupling import setup
from bridge_sim.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
BASE = {
    "scenarios": yaml.safe_load((ROOT / "config/scenarios/test_warren.yaml").read_text()),
    "bridges": yaml.safe_load((ROOT / "config/bridges/test_warren.yaml").read_text()),
    "trains": yaml.safe_load((ROOT / "config/trains/test_two_cars.yaml").read_text()),
}
NAMES = {"scenarios": "test_warren", "bridges": "test_warren", "trains": "test_two_cars"}
FT = 0.3048

GIRDER = {"name": "Girder for bad input", "kind": "girder", "plane_spacing": "20 ft",
          "floor": {"stringer_spacing": "7 ft 6 in"},
          "girder": {"length": "100 ft", "elements": 8, "EI": "1.0e10 N*m^2", "mass_per_length": "5000 kg/m"}}


def make_tree(tmp_path, scenario=None, bridge=None, train=None):
    """Write the three files (each optionally mutated in place by a function) under tmp_path/config."""
    paths = {}
    for kind, mutate in (("scenarios", scenario), ("bridges", bridge), ("trains", train)):
        data = copy.deepcopy(BASE[kind])
        if mutate is not None:
            data = mutate(data) or data
        d = tmp_path / "config" / kind
        d.mkdir(parents=True, exist_ok=True)
        paths[kind] = d / f"{NAMES[kind]}.yaml"
        paths[kind].write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    return paths


def run_inprocess(argv, capsys):
    capsys.readouterr()
    rc = cli.main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.err


def run_subprocess(argv, cwd):
    p = subprocess.run([sys.executable, "-m", "bridge_sim.cli", *map(str, argv)], cwd=cwd,
                       capture_output=True, text=True, timeout=120)
    return p.returncode, p.stderr


def assert_one_line(rc, err, file, key, *words):
    """Exit 2; stderr is one line 'error: FILE: KEY: PROBLEM' with every word of the problem in it."""
    assert "Traceback" not in err, err
    assert rc == 2, (rc, err)
    lines = err.splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    prefix = f"error: {file}: {key}: "
    assert line.startswith(prefix), f"{line!r} does not start with {prefix!r}"
    problem = line[len(prefix):].lower()
    for w in words:
        assert w.lower() in problem, f"{w!r} not in {line!r}"
    return line


def setk(value, *path):
    def mutate(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return mutate


def delk(*path):
    def mutate(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]
    return mutate


def add(**kv):
    return lambda d: d.update(kv)


SUB = "sub"     # run this case in a real subprocess
# (id, file mutated: scenario|bridge|train, mutation, command, extra args, file named: kind, key, words, how)
CASES = [
    # unknown keys, at the top and nested
    ("unknown-key-scenario", "scenario", add(speed=["40 mph"]), "modes", [], "scenarios", "speed", ["unknown key", "speeds"], None),
    ("unknown-key-bridge", "bridge", add(plane_spaceing="20 ft"), "modes", [], "bridges", "plane_spaceing", ["unknown key", "plane_spacing"], None),
    ("unknown-key-train", "train", add(consists=[]), "modes", [], "trains", "consists", ["unknown key", "consist"], None),
    ("unknown-key-solver-dtt", "scenario", add(solver={"dtt": "1 ms"}), "modes", [], "scenarios", "solver.dtt", ["unknown key", "dt"], SUB),
    ("unknown-key-vehicle", "train", setk("50 lbf*s/in", "vehicle_types", "car", "dampng"), "modes", [], "trains",
     "vehicle_types.car.dampng", ["unknown key", "damping"], None),
    ("unknown-key-member", "bridge", setk("20 in^2", "members", 0, "areas"), "modes", [], "bridges", "members[0].areas", ["unknown key"], None),
    ("unknown-key-units", "scenario", setk("kN", "outputs", "units", "forces"), "modes", [], "scenarios", "outputs.units.forces", ["unknown key", "force"], None),
    # missing keys
    ("missing-plane-spacing", "bridge", delk("plane_spacing"), "modes", [], "bridges", "plane_spacing", ["missing key"], None),
    ("missing-member-area", "bridge", delk("members", 3, "area"), "modes", [], "bridges", "members[3].area", ["missing key"], None),
    ("missing-consist", "train", delk("consist"), "modes", [], "trains", "consist", ["missing key"], None),
    ("missing-body-mass", "train", delk("vehicle_types", "car", "body_mass"), "modes", [], "trains", "vehicle_types.car.body_mass", ["missing key"], None),
    ("missing-gap", "train", setk([{"vehicle": "car"}, {"vehicle": "car"}], "consist"), "modes", [], "trains", "consist[0].gap_after", ["missing key"], None),
    ("missing-tracks", "scenario", delk("tracks"), "modes", [], "scenarios", "tracks", ["missing key"], None),
    # a quantity of the wrong dimension
    ("kg-for-length", "bridge", setk("25 kg", "joints", 1, "x"), "modes", [], "bridges", "joints[1].x", ["'25 kg'", "not a length", "kg"], None),
    ("kg-for-plane-spacing", "bridge", setk("25 kg", "plane_spacing"), "modes", [], "bridges", "plane_spacing", ["not a length"], SUB),
    ("length-for-stiffness", "train", setk("25 ft", "vehicle_types", "car", "stiffness"), "modes", [], "trains",
     "vehicle_types.car.stiffness", ["not a stiffness", "ft"], None),
    ("mass-for-speed", "scenario", setk(["40 mph", "25 kg"], "speeds"), "modes", [], "scenarios", "speeds[1]", ["not a speed"], None),
    ("bare-string-for-length", "bridge", setk("25", "plane_spacing"), "modes", [], "bridges", "plane_spacing", ["'25'", "has no unit"], None),
    # zero or negative sizes, one each
    ("zero-body-mass", "train", setk("0 kg", "vehicle_types", "car", "body_mass"), "modes", [], "trains",
     "vehicle_types.car.body_mass", ["greater than zero", "'0 kg'"], None),
    ("negative-joint-mass", "bridge", setk("-3 kg", "joints", 0, "mass"), "modes", [], "bridges", "joints[0].mass", ["must not be negative"], None),
    ("negative-floor-mass", "bridge", setk("-40000 kg", "floor", "mass"), "modes", [], "bridges", "floor.mass", ["must not be negative"], None),
    ("negative-stiffness", "train", setk("-5 lbf/in", "vehicle_types", "car", "stiffness"), "modes", [], "trains",
     "vehicle_types.car.stiffness", ["greater than zero", "-5 lbf/in"], None),
    ("zero-secondary-stiffness", "train", setk({"primary": "20000 lbf/in", "secondary": 0}, "vehicle_types", "car", "stiffness"),
     "modes", [], "trains", "vehicle_types.car.stiffness.secondary", ["greater than zero"], None),
    ("zero-area", "bridge", setk("0 in^2", "members", 0, "area"), "modes", [], "bridges", "members[0].area", ["greater than zero"], None),
    ("negative-area", "bridge", setk("-2 in^2", "members", 5, "area"), "modes", [], "bridges", "members[5].area", ["greater than zero", "-2 in^2"], None),
    ("zero-modulus", "bridge", setk({"E": "0 ksi", "density": "490 lb/ft^3"}, "material"), "modes", [], "bridges", "material.E", ["greater than zero"], None),
    ("zero-plane-spacing", "bridge", setk("0 ft", "plane_spacing"), "modes", [], "bridges", "plane_spacing", ["greater than zero"], None),
    ("negative-rail-spacing", "scenario", setk([{"name": "main", "rail_spacing": "-5 ft"}], "tracks"), "modes", [], "scenarios",
     "tracks[0].rail_spacing", ["greater than zero"], None),
    ("negative-girder-length", "bridge", lambda d: {**GIRDER, "girder": {**GIRDER["girder"], "length": "-100 ft"}},
     "modes", [], "bridges", "girder.length", ["greater than zero"], None),
    ("fractional-girder-elements", "bridge", lambda d: {**GIRDER, "girder": {**GIRDER["girder"], "elements": 8.5}},
     "modes", [], "bridges", "girder.elements", ["whole number"], None),
    ("zero-inertia", "train", setk(0, "vehicle_types", "car", "pitch_inertia"), "modes", [], "trains", "vehicle_types.car.pitch_inertia", ["greater than zero"], None),
    ("zero-count", "train", setk(0, "consist", 0, "count"), "modes", [], "trains", "consist[0].count", ["greater than zero"], None),
    ("fractional-count", "train", setk(1.5, "consist", 0, "count"), "modes", [], "trains", "consist[0].count", ["whole number"], None),
    # topology
    ("member-missing-joint", "bridge", setk(42, "members", 0, "end"), "modes", [], "bridges", "members[0].end", ["joint '42'", "not in joints"], None),
    ("zero-length-member", "bridge", setk("37.5 ft", "joints", 5, "x"), "modes", [], "bridges", "members[4].end", ["zero length", "coincide"], SUB),
    ("mechanism-no-diagonal", "bridge", delk("members", 10), "modes", [], "bridges", "supports", ["mechanism", "singular stiffness"], SUB),
    ("unsupported-no-supports", "bridge", setk([], "supports"), "modes", [], "bridges", "supports", ["unsupported", "singular stiffness"], None),
    ("unsupported-roller-only", "bridge", setk([{"joint": 5, "type": "roller"}], "supports"), "modes", [], "bridges", "supports", ["singular stiffness"], None),
    ("support-missing-joint", "bridge", setk(99, "supports", 0, "joint"), "modes", [], "bridges", "supports[0].joint", ["'99'", "not in joints"], None),
    # wheels on no track
    ("unknown-track", "scenario", setk("side", "trains", 0, "track"), "modes", [], "scenarios", "trains[0].track",
     ["no track named 'side'", "main", "on no track"], None),
    ("rail-outside-planes", "scenario", setk("8 ft", "tracks", 0, "offset"), "modes", [], "scenarios", "tracks[0].offset",
     # rail at 8 ft + 7.5 ft / 2 = 11.75 ft = 3.581 m; planes at ±10 ft = ±3.048 m
     [f"{11.75 * FT:.3f} m", f"±{10 * FT:.3f} m", "outside the planes", "on no track"], SUB),
    # speeds
    ("zero-speed-scenario", "scenario", setk(["0 mph"], "speeds"), "run", [], "scenarios", "speeds[0]", ["greater than zero", "'0 mph'"], None),
    ("negative-speed-scenario", "scenario", setk(["40 mph", "-5 mph"], "speeds"), "run", [], "scenarios", "speeds[1]", ["greater than zero"], None),
    ("zero-speed-range", "scenario", setk({"from": "0 mph", "to": "60 mph", "step": "10 mph", "unit": "mph"}, "speeds"), "run", [],
     "scenarios", "speeds.from", ["greater than zero"], None),
    ("speed-range-backwards", "scenario", setk({"from": "60 mph", "to": "40 mph", "step": "10 mph"}, "speeds"), "run", [],
     "scenarios", "speeds.to", ["below speeds.from"], None),
    ("speed-range-unit", "scenario", setk({"from": "40 mph", "to": "60 mph", "step": "10 mph", "unit": "kg"}, "speeds"), "run", [],
     "scenarios", "speeds.unit", ["'kg' is not a unit of speed"], None),
    ("zero-speed-cli", None, None, "run", ["--speed", "0 mph"], "--speed", "speed", ["greater than zero", "'0 mph'"], SUB),
    ("negative-speed-cli", None, None, "run", ["--speed", "-5 mph"], "--speed", "speed", ["greater than zero", "'-5 mph'"], SUB),
    ("bare-zero-speed-cli", None, None, "run", ["--speed", "0"], "--speed", "speed", ["'0' has no unit"], None),
    ("kg-speed-cli", None, None, "run", ["--speed", "5 kg"], "--speed", "speed", ["not a speed"], None),
    ("zero-dt-cli", None, None, "run", ["--dt", "0 s"], "--dt", "dt", ["greater than zero"], None),
    ("dt-with-ros-mode", None, None, "run", ["--mode", "ros", "--dt", "1 ms"], "--dt", "dt",
     ["not passed to the ROS nodes", "solver.dt"], None),
    ("coupling-with-ros-mode", None, None, "run", ["--mode", "ros", "--composed", "--coupling", "monolithic"], "--coupling",
     "coupling", ["not passed to the ROS nodes"], None),
    # central difference beyond its stability limit (the message is checked against 2/ω_max below)
    ("central-difference-dt", "scenario", add(solver={"integrator": "central_difference", "dt": "0.1 s"}), "run", ["--speed", "40 mph"],
     "scenarios", "solver.dt", ["stability limit", "2/ω_max", "newmark"], SUB),
    ("central-difference-dt-sweep", "scenario", add(solver={"integrator": "central_difference", "dt": "0.1 s"}), "sweep", ["--quiet", "--workers", "1"],
     "scenarios", "solver.dt", ["stability limit"], None),
    # units
    ("unit-not-a-unit", "bridge", setk("25 furlongz", "plane_spacing"), "modes", [], "bridges", "plane_spacing", ["'furlongz' is not a known unit"], SUB),
    ("units-stress-in", "scenario", setk("in", "outputs", "units", "stress"), "modes", [], "scenarios", "outputs.units.stress", ["'in' is not a unit of stress"], None),
    ("units-not-a-unit", "scenario", setk("furlongz", "outputs", "units", "deflection"), "modes", [], "scenarios",
     "outputs.units.deflection", ["'furlongz' is not a unit of length"], None),
    # names that resolve to nothing
    ("unknown-bridge", "scenario", setk("nope", "bridge"), "modes", [], "scenarios", "bridge", ["no bridge file named 'nope'"], None),
    ("unknown-train", "scenario", setk("nope", "trains", 0, "train"), "modes", [], "scenarios", "trains[0].train", ["no train file named 'nope'"], None),
    ("unknown-vehicle-type", "train", setk("van", "consist", 0, "vehicle"), "modes", [], "trains", "consist[0].vehicle", ["unknown vehicle type 'van'", "car"], None),
    ("unknown-case", None, None, "run", ["--case", "nope"], "scenarios", "initial_conditions", ["no initial condition named 'nope'", "none, bounce_roll"], None),
    ("outputs-members-missing", "scenario", setk([2, 99], "outputs", "members"), "run", [], "scenarios", "outputs.members", ["no member '99'"], SUB),
    ("outputs-members-missing-sweep", "scenario", setk([2, 99], "outputs", "members"), "sweep", ["--quiet", "--workers", "1"], "scenarios",
     "outputs.members", ["no member '99'"], None),
    ("report-joints-missing", "bridge", setk([3, 77], "report", "joints"), "run", [], "bridges", "report.joints", ["no joint '77'"], None),
    # other checks that used to pass silently or end in a traceback
    ("far-plane-unknown-member", "bridge", add(far_plane={"areas": {99: "10 in^2"}}), "modes", [], "bridges", "far_plane.areas.99", ["no truss member '99'"], None),
    ("far-plane-typo", "bridge", add(far_plane={"area": {2: "10 in^2"}}), "modes", [], "bridges", "far_plane.area", ["unknown key"], None),
    ("far-plane-area-zero", "bridge", add(far_plane={"areas": {2: "0 in^2"}}), "modes", [], "bridges", "far_plane.areas.2", ["greater than zero"], None),
    ("numbering-not-integer", "bridge", setk("nine", "numbering", "far_joint_offset"), "modes", [], "bridges", "numbering.far_joint_offset", ["expected a number"], None),
    ("report-not-a-list", "bridge", setk(5, "report", "members"), "modes", [], "bridges", "report.members", ["expected a list of ids"], None),
    ("girder-section-on-truss", "bridge", add(girder={"length": "100 ft"}), "modes", [], "bridges", "girder", ["not used for kind: truss"], None),
    ("history-not-boolean", "scenario", setk("no", "outputs", "history"), "modes", [], "scenarios", "outputs.history", ["expected true or false"], None),
    ("duplicate-track", "scenario", setk([{"name": "main"}, {"name": "main", "offset": "1 ft"}], "tracks"), "modes", [], "scenarios",
     "tracks[1].name", ["'main' is used twice"], None),
    ("duplicate-case", "scenario", setk([{"name": "a"}, {"name": "a", "roll": "0.01 rad"}], "initial_conditions"), "modes", [], "scenarios",
     "initial_conditions[1].name", ["'a' is used twice"], None),
    ("fractional-modes-kept", "scenario", add(solver={"modes_kept": 2.5}), "modes", [], "scenarios", "solver.modes_kept", ["whole number"], None),
    ("bad-count-cli", None, None, "modes", ["--count", "0"], "--count", "count", ["greater than zero"], None),
    ("bad-workers-cli", None, None, "sweep", ["--workers", "-1", "--quiet"], "--workers", "workers", ["greater than zero"], None),
    ("bad-batch-cli", None, None, "sweep", ["--batch", "0", "--quiet"], "--batch", "batch", ["greater than zero"], None),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input(case, tmp_path, capsys):
    name, which, mutate, cmd, extra, file_kind, key, words, how = case
    kw = {which: mutate} if which else {}
    paths = make_tree(tmp_path, **kw)
    argv = [cmd, paths["scenarios"], *extra]
    if cmd in ("run", "sweep"):
        argv += ["--out", tmp_path / "out"]
    rc, err = run_subprocess(argv, tmp_path) if how == SUB else run_inprocess(argv, capsys)
    file = paths[file_kind] if file_kind in paths else file_kind
    assert_one_line(rc, err, file, key, *words)
    # Refused before any result was written.
    assert not (tmp_path / "out" / "impact.csv").exists()


def test_fixed_far_plane_area_is_used(tmp_path):
    """far_plane.areas used to reach the model unparsed ('10 in^2' as a string → numpy TypeError)."""
    paths = make_tree(tmp_path, bridge=add(far_plane={"areas": {2: "10 in^2"}}))
    model = BridgeModel(load_scenario(paths["scenarios"]).bridge)
    i_far = model.member_ids.index("17")           # far_member_offset 15: member 2 → 17
    i_near = model.member_ids.index("2")
    assert model.member_area[i_far] == pytest.approx(10 * 0.0254**2, rel=1e-12)
    assert model.member_area[i_near] == pytest.approx(20 * 0.0254**2, rel=1e-12)


def test_central_difference_message_states_the_true_limit(tmp_path, capsys):
    """The limit printed is 2/ω_max with ω_max from an independent generalized eigen-solve of (K, M);
    a dt just under it is accepted and one just over it refused."""
    paths = make_tree(tmp_path, scenario=add(solver={"integrator": "central_difference", "dt": "0.1 s"}))
    rc, err = run_inprocess(["run", paths["scenarios"], "--speed", "40 mph", "--out", tmp_path / "out"], capsys)
    assert rc == 2
    sc = load_scenario(paths["scenarios"])
    model = BridgeModel(sc.bridge)
    w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
    omega = math.sqrt(w2.max())
    # The vehicles (k_y = 11200 lbf/in on 1000 kg unsprung, 100 t bodies) are far slower than the truss.
    assert math.sqrt(11200 * 175.126835 / 1000) < 0.1 * omega
    limit = 2 / omega
    printed = float(err.split("2/ω_max = ")[1].split(" s")[0])
    assert printed == pytest.approx(limit, rel=1e-5)
    assert f"use dt < {printed:.6g} s" in err
    sc.solver.dt = 0.99 * limit
    case = setup(sc)
    assert case.dt == pytest.approx(0.99 * limit)
    sc.solver.dt = 1.01 * limit
    with pytest.raises(InputError, match="stability limit"):
        setup(sc)


def test_malformed_yaml(tmp_path, capsys):
    paths = make_tree(tmp_path)
    paths["scenarios"].write_text("name: broken\nbridge: test_warren\ntracks: [{name: main\n")
    rc, err = run_subprocess(["modes", paths["scenarios"]], tmp_path)
    assert_one_line(rc, err, paths["scenarios"], "line 4", "not valid yaml")
    paths = make_tree(tmp_path / "b")
    paths["bridges"].write_text("name: x\n  kind: : truss\n")
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["bridges"], "line 2", "not valid yaml", "mapping values")


def test_yaml_key_given_twice(tmp_path, capsys):
    """PyYAML keeps the last of two equal keys silently; the loader refuses it."""
    paths = make_tree(tmp_path)
    paths["scenarios"].write_text(paths["scenarios"].read_text() + "speeds: [\"90 mph\"]\n")
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"line {len(paths['scenarios'].read_text().splitlines())}",
                    "key 'speeds' is given twice")


def test_not_utf8(tmp_path, capsys):
    paths = make_tree(tmp_path)
    paths["trains"].write_bytes(b"name: \xff\xfe car\n")
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["trains"], "<top>", "not a utf-8 text file")


def test_missing_file(tmp_path, capsys):
    missing = tmp_path / "config" / "scenarios" / "nope.yaml"
    rc, err = run_subprocess(["run", missing, "--out", tmp_path / "out"], tmp_path)
    assert_one_line(rc, err, missing, "scenario", "file not found")
    rc, err = run_inprocess(["modes", tmp_path], capsys)      # a directory is not a scenario file
    assert_one_line(rc, err, tmp_path, "scenario", "file not found")


def test_empty_file(tmp_path, capsys):
    paths = make_tree(tmp_path)
    paths["bridges"].write_text("# nothing here\n")
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["bridges"], "<top>", "expected a mapping")


def test_unusable_output_directory(tmp_path):
    paths = make_tree(tmp_path)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    rc, err = run_subprocess(["run", paths["scenarios"], "--out", blocker / "out"], tmp_path)
    assert_one_line(rc, err, "--out", "out", "cannot create the output directory", "not a directory")


def test_good_input_still_runs(tmp_path, capsys):
    """The checks refuse only bad input: the unmodified copies load and the CLI prints the modes."""
    paths = make_tree(tmp_path)
    rc = cli.main(["modes", str(paths["scenarios"]), "--count", "3"])
    out = capsys.readouterr()
    assert rc == 0 and out.err == ""
    sc = load_scenario(paths["scenarios"])
    f1 = BridgeModel(sc.bridge).modes(1).frequencies[0]
    assert f"{f1:14.4f}" in out.out
    assert sc.speeds == pytest.approx([40 * 0.44704, 60 * 0.44704])
    assert sc.bridge.plane_spacing == pytest.approx(20 * FT)
    assert np.isclose(sc.tracks[0].rail_spacing, 7.5 * FT)
