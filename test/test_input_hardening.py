"""Issue 12, input holes: hostile strings, unusable local files, absurd but finite values, structure
checks and size caps. Each case failed before its fix (a traceback, a hang, a silent acceptance, a
built-in file used in place of a broken local one, or an over-long or multi-line message).

The trees are built as in test_bad_input (copies of config/ test_warren + test_two_cars under tmp_path).
"""
import copy
import ctypes
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim import cli
from bridge_sim.bridge import BridgeModel
from bridge_sim.config import CONFIG_DIR, load_bridge, load_scenario, load_train
from bridge_sim.errors import InputError, InputWarning
from bridge_sim.units import PLAUSIBLE, quantity
from test_bad_input import BASE, GIRDER, add, assert_one_line, make_tree, run_inprocess, setk

ROOT = Path(__file__).resolve().parent.parent
MAX_LINE = 300


def one_line(capsys, argv, file, key, *words):
    rc, err = run_inprocess(argv, capsys)
    line = assert_one_line(rc, err, file, key, *words)
    assert len(line) < MAX_LINE + len(str(file)), line
    return line


# ------------------------------------------------------------------ hostile strings
HOSTILE = [
    ("pow-overflow", "bridge", setk("10**10**3 ft", "plane_spacing"), "bridges", "plane_spacing", ["powers"]),
    ("pow-huge-int", "scenario", setk(["10**10**10 mph"], "speeds"), "scenarios", "speeds[0]", ["powers"]),
    ("pow-400", "train", setk("10**400", "vehicle_types", "car", "pitch_inertia"), "trains",
     "vehicle_types.car.pitch_inertia", ["powers"]),
    ("long-number", "bridge", setk("1" * 100_000 + " ft", "plane_spacing"), "bridges", "plane_spacing", ["longer than 100 characters"]),
    ("padded-unit", "bridge", setk("20" + " " * 50_000 + "ft", "plane_spacing"), "bridges", "plane_spacing", ["longer than 100"]),
    ("long-name", "bridge", setk("n" * 1_000_000, "name"), "bridges", "name", ["longer than the limit of 200"]),
    ("long-id", "bridge", setk("7" * 100_000, "members", 0, "id"), "bridges", "members[0].id", ["longer than the limit of 80"]),
    ("long-unknown-value", "bridge", setk("x" * 100_000, "members", 0, "kind"), "bridges", "members[0].kind", ["must be one of"]),
    ("nul-in-value", "bridge", setk("20 ft\0", "plane_spacing"), "bridges", "plane_spacing", ["NUL"]),
    ("nul-in-name", "train", setk("two\0cars", "name"), "trains", "name", ["NUL"]),
]


@pytest.mark.parametrize("case", HOSTILE, ids=[c[0] for c in HOSTILE])
def test_hostile_strings(case, tmp_path, capsys):
    name, which, mutate, kind, key, words = case
    paths = make_tree(tmp_path, **{which: mutate})
    one_line(capsys, ["modes", paths["scenarios"]], paths[kind], key, *words)


@pytest.mark.parametrize("speed", ["10**10**3 mph", "10**10**10 mph", "1" * 100_000 + " mph"])
def test_hostile_speed_on_the_command_line(speed, tmp_path, capsys):
    paths = make_tree(tmp_path)
    one_line(capsys, ["run", paths["scenarios"], "--speed", speed, "--out", tmp_path / "out"], "--speed", "speed", "cannot read")
    assert not (tmp_path / "out" / "impact.csv").exists()


def test_long_key_is_cut(tmp_path, capsys):
    """A 100 kB unknown key is named, cut to 80 characters."""
    paths = make_tree(tmp_path, bridge=add(**{"k" * 100_000: 1}))
    line = one_line(capsys, ["modes", paths["scenarios"]], paths["bridges"], "k" * 77 + "...", "unknown key")
    assert line.count("k") < 200


def test_billion_laughs(tmp_path, capsys):
    """Nested aliases used as a name are refused before anything expands them."""
    paths = make_tree(tmp_path)
    laughs = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    laughs += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]
    text = paths["bridges"].read_text().replace("name: ", "name: *a8\nold_name: ", 1)
    paths["bridges"].write_text("\n".join(laughs) + "\n" + text)
    one_line(capsys, ["modes", paths["scenarios"]], paths["bridges"], "<top>", "aliases expand to more than")


def test_raw_nul_byte_names_the_key(tmp_path, capsys):
    paths = make_tree(tmp_path)
    text = paths["bridges"].read_text()
    paths["bridges"].write_bytes(text.replace("plane_spacing: 20 ft", "plane_spacing: 20\0 ft").encode())
    assert b"\0" in paths["bridges"].read_bytes()
    one_line(capsys, ["modes", paths["scenarios"]], paths["bridges"], "plane_spacing", "contains a NUL character")


def test_aliases_of_shipped_trains_still_load():
    """Aliases within the size limit stay allowed: two shipped trains share a car by &car / *car."""
    t = load_train(CONFIG_DIR / "trains" / "sp_test_train_400ft.yaml")
    assert "*car" in (CONFIG_DIR / "trains" / "sp_test_train_400ft.yaml").read_text()
    by_name = {v.name: v for v in t.vehicles}
    assert by_name["car_10"].body_mass == by_name[next(n for n in by_name if n.startswith("car") and n != "car_10")].body_mass


def test_compound_length_is_the_sum():
    """'19 ft 4 in' is 19 ft + 4 in (pint's sum), and a sign on the first term only."""
    assert quantity("19 ft 4 in", "length") == pytest.approx((19 * 12 + 4) * 0.0254, rel=1e-15)
    assert quantity("-19 ft 4 in", "length") == pytest.approx((-19 * 12 + 4) * 0.0254, rel=1e-15)
    assert quantity("2 ft 5.5 in", "length") == pytest.approx(29.5 * 0.0254, rel=1e-15)


# ------------------------------------------------------------------ unusable local files
def _break(kind, target, tmp_path):
    if target.exists() or target.is_symlink():
        target.unlink()
    if kind == "directory":
        target.mkdir()
    elif kind == "fifo":
        os.mkfifo(target)
    elif kind == "dangling":
        target.symlink_to(tmp_path / "nowhere.yaml")
    elif kind == "loop":
        target.symlink_to(target)
    elif kind == "devzero":
        target.symlink_to("/dev/zero")


@pytest.mark.parametrize("kind, words", [("directory", "a directory"), ("fifo", "a FIFO"), ("dangling", "dangling symbolic link"),
                                         ("loop", "symbolic link loop"), ("devzero", "a device")])
@pytest.mark.parametrize("which", ["bridges", "trains"])
def test_unusable_local_file_is_not_replaced(kind, words, which, tmp_path, capsys):
    """A broken bridges/test_warren.yaml beside the scenario used to be passed over for config/'s."""
    paths = make_tree(tmp_path)
    assert (CONFIG_DIR / which / paths[which].name).is_file()       # the built-in one that used to be taken
    _break(kind, paths[which], tmp_path)
    key = "bridge" if which == "bridges" else "trains[0].train"
    line = one_line(capsys, ["modes", paths["scenarios"]], paths["scenarios"], key, words, str(paths[which]))
    assert "resolves to" in line


def _as_unprivileged_root():
    """subprocess preexec_fn: drop CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH from the capability
    bounding set, so that root's next exec runs subject to file permissions, like any user (root
    otherwise reads a file of mode 000, and CI runs as root)."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH):
        if libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), f"prctl(PR_CAPBSET_DROP, {cap})")


PR_CAPBSET_DROP, CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH = 24, 1, 2     # <linux/prctl.h>, <linux/capability.h>


def test_unreadable_local_file(tmp_path, capsys):
    paths = make_tree(tmp_path)
    paths["bridges"].chmod(0)
    argv, words = ["modes", paths["scenarios"]], (paths["scenarios"], "bridge", "not readable")
    if os.geteuid() != 0:
        one_line(capsys, argv, *words)
        return
    p = subprocess.run([sys.executable, "-m", "bridge_sim.cli", *map(str, argv)], cwd=ROOT, capture_output=True,
                       text=True, timeout=120, preexec_fn=_as_unprivileged_root)
    line = assert_one_line(p.returncode, p.stderr, *words)
    assert len(line) < MAX_LINE + len(str(paths["scenarios"])), line


def test_resolved_files_are_printed(tmp_path, capsys):
    """modes/run/sweep say first which file each name resolved to: the local copy, else config/'s."""
    paths = make_tree(tmp_path)
    rc, _ = run_inprocess(["modes", paths["scenarios"], "--count", "1"], capsys)
    assert rc == 0
    rc = cli.main(["modes", str(paths["scenarios"]), "--count", "1"])
    first = capsys.readouterr().out.splitlines()[0]
    assert f"bridge test_warren = {paths['bridges']}" in first and f"trains[0].train test_two_cars = {paths['trains']}" in first
    paths["trains"].unlink()                                       # now the built-in train is found
    rc = cli.main(["modes", str(paths["scenarios"]), "--count", "1"])
    first = capsys.readouterr().out.splitlines()[0]
    assert rc == 0 and f"trains[0].train test_two_cars = {CONFIG_DIR / 'trains' / 'test_two_cars.yaml'}" in first
    assert load_scenario(paths["scenarios"]).files == {"bridge": str(paths["bridges"]),
                                                        "trains[0].train": str(CONFIG_DIR / "trains" / "test_two_cars.yaml")}


# ------------------------------------------------------------------ absurd but finite
ABSURD = [
    ("bounce-1km", "scenario", setk("1 km", "initial_conditions", 1, "bounce"), "scenarios", "initial_conditions[1].bounce", ["plausible range"]),
    ("bounce-1e300", "scenario", setk(1e300, "initial_conditions", 1, "bounce"), "scenarios", "initial_conditions[1].bounce", ["plausible range"]),
    ("speed-1e9-mph", "scenario", setk(["1e9 mph"], "speeds"), "scenarios", "speeds[0]", ["plausible range of a speed"]),
    ("unsprung-1e12", "train", setk("1e12 kg", "vehicle_types", "car", "unsprung_mass"), "trains",
     "vehicle_types.car.unsprung_mass", ["plausible range of a mass", "1e+08 kg"]),
    ("centroid-1000ft", "train", setk("1000 ft", "vehicle_types", "car", "centroid"), "trains",
     "vehicle_types.car.centroid", ["plausible range", "14.0208"]),             # its last axle, 46 ft
    ("gap-1e300", "train", setk(1e300, "consist", 0, "gap_after"), "trains", "consist[0].gap_after", ["plausible range"]),
    ("stiffness-1e300", "train", setk(1e300, "vehicle_types", "car", "stiffness"), "trains", "vehicle_types.car.stiffness", ["plausible"]),
    ("test-max-nan", "bridge", setk({"diagonal": float("nan")}, "report", "test_max_impact"), "bridges",
     "report.test_max_impact.diagonal", ["not a finite number"]),
    ("test-max-negative", "bridge", setk({"diagonal": -50}, "report", "test_max_impact"), "bridges",
     "report.test_max_impact.diagonal", ["must not be negative"]),
    ("test-max-huge", "bridge", setk({"diagonal": 1e6}, "report", "test_max_impact"), "bridges",
     "report.test_max_impact.diagonal", ["plausible range"]),
    ("joint-x-1e300", "bridge", setk(1e300, "joints", 3, "x"), "bridges", "joints[3].x", ["plausible range of a length"]),
    ("E-1e300", "bridge", setk(1e300, "material", "E"), "bridges", "material.E", ["plausible range of a modulus"]),
    ("area-1e300", "bridge", setk(1e300, "members", 3, "area"), "bridges", "members[3].area", ["plausible range of an area"]),
    ("dt-1e-12", "scenario", add(solver={"dt": "1e-12 s"}), "scenarios", "solver.dt", ["plausible range of a time"]),
    ("extra-time-1e9", "scenario", add(solver={"extra_time": "1e9 s"}), "scenarios", "solver.extra_time", ["plausible range"]),
    ("speed-step-1e-6", "scenario", setk({"from": "40 mph", "to": "60 mph", "step": "1e-6 mph"}, "speeds"), "scenarios",
     "speeds.step", ["plausible range"]),
]


@pytest.mark.parametrize("case", ABSURD, ids=[c[0] for c in ABSURD])
def test_absurd_values_are_refused(case, tmp_path, capsys):
    name, which, mutate, kind, key, words = case
    paths = make_tree(tmp_path, **{which: mutate})
    one_line(capsys, ["modes", paths["scenarios"]], paths[kind], key, *words)


def test_allow_extreme_warns_instead(tmp_path, capsys):
    """solver.allow_extreme: true accepts implausible values, with one warning line each."""
    def mutate(d):
        d["initial_conditions"][1]["bounce"] = "1 km"
        d["solver"] = {"allow_extreme": True}
    paths = make_tree(tmp_path, scenario=mutate, train=setk("1e12 kg", "vehicle_types", "car", "unsprung_mass"))
    rc = cli.main(["modes", str(paths["scenarios"]), "--count", "1"])
    err = capsys.readouterr().err.splitlines()
    assert rc == 0
    assert err == [f"warning: {paths['trains']}: vehicle_types.car.unsprung_mass: '1e12 kg' is outside the plausible range of a mass, "
                   "1e-06 to 1e+08 kg in magnitude (solver.allow_extreme: true accepts it with a warning)",
                   f"warning: {paths['scenarios']}: initial_conditions[1].bounce: '1 km' is outside the plausible range of a length, "
                   "0 to 0.25 m in magnitude (solver.allow_extreme: true accepts it with a warning)"]
    with pytest.warns(InputWarning):
        sc = load_scenario(paths["scenarios"])
    assert sc.initial_conditions[1].bounce == 1000.0 and sc.traffic[0].train.vehicles[0].unsprung_mass == 1e12
    assert sc.solver.allow_extreme


def test_the_doc_lists_the_ranges():
    """docs/scenarios.md's table of plausible ranges is PLAUSIBLE's."""
    text = (ROOT / "docs" / "scenarios.md").read_text()
    rows = dict(re.findall(r"^\| ([a-z ]+) \| ([0-9.e+-]+ to [0-9.e+-]+) ", text, flags=re.M))
    for dim, (lo, hi) in PLAUSIBLE.items():
        if dim in ("stress", "moment", "dimensionless"):
            continue
        assert rows[dim.replace("_", " ")] == f"{lo:g} to {hi:g}", dim


# ------------------------------------------------------------------ structure checks and size caps
def girder(elements):
    g = copy.deepcopy(GIRDER)
    g["girder"]["elements"] = elements
    return lambda d: g


STRUCTURE = [
    ("members-empty", "bridge", setk([], "members"), "modes", "bridges", "members", ["at least one member"]),
    ("girder-1-element-run", "bridge", girder(1), "run", "bridges", "girder.elements", ["at least 2 elements"]),
    ("girder-1-element-modes", "bridge", girder(1), "modes", "bridges", "girder.elements", ["at least 2 elements"]),
    ("girder-1e8-elements", "bridge", girder(1e8), "modes", "bridges", "girder.elements", ["above the limit of 1000"]),
    ("count-1e8", "train", setk(1e8, "consist", 0, "count"), "modes", "trains", "consist[0].count", ["above the limit of 1000"]),
    ("report-member-unknown", "bridge", setk([2, "10**10**10 mph"], "report", "members"), "modes", "bridges", "report.members",
     ["no member '10**10**10 mph'"]),
]


@pytest.mark.parametrize("case", STRUCTURE, ids=[c[0] for c in STRUCTURE])
def test_structure_checks(case, tmp_path, capsys):
    name, which, mutate, cmd, kind, key, words = case
    paths = make_tree(tmp_path, **{which: mutate})
    argv = ["modes", paths["scenarios"]] if cmd == "modes" else ["run", paths["scenarios"], "--out", tmp_path / "out"]
    one_line(capsys, argv, paths[kind], key, *words)


def test_no_members_in_the_model():
    """BridgeModel refuses a spec without members itself (it indexed an empty array before)."""
    spec = load_bridge(CONFIG_DIR / "bridges" / "test_warren.yaml")
    spec.members = []
    with pytest.raises(InputError, match="no members"):
        BridgeModel(spec)


def _girder_spec(tmp_path, elements):
    g = copy.deepcopy(GIRDER)
    g["girder"]["elements"] = elements
    path = tmp_path / f"girder_{elements}.yaml"
    path.write_text(yaml.safe_dump(g))
    return load_bridge(path)


def test_fine_girders_are_not_mechanisms(tmp_path):
    """A 400-element girder's stiffness has λmin/λmax below the old fixed 1e-10 (so it was refused);
    the scaled pivots accept it, and a 1000-element girder too, with the exact midspan deflection
    of a point load, P L³ / (48 EI) (cubic beam elements are exact at the nodes)."""
    m400 = BridgeModel(_girder_spec(tmp_path, 400))
    w = np.linalg.eigvalsh(m400.K_full)
    assert w[0] <= 1e-10 * w[-1]
    spec = _girder_spec(tmp_path, 1000)
    model = BridgeModel(spec)
    assert model.n == 2 * 999                                    # the vertical DOFs of both planes
    L, EI, P = 100 * 0.3048, 1.0e10, 1.0e5
    mid = model.joint_ids.index("501")
    F = -P * model.Jv[mid]                                       # down, on the near plane
    v = -model.static(F) @ model.Jv[mid]
    assert v == pytest.approx(P * L**3 / (48 * EI), rel=1e-6)


@pytest.mark.parametrize("dropped", range(8, 14))
def test_truss_missing_one_diagonal_is_refused(dropped):
    """Without any one diagonal the Warren is a mechanism; the joint named is an end of the missing bar."""
    data = copy.deepcopy(BASE["bridges"])
    bar = data["members"].pop(dropped)
    assert bar["kind"] == "diagonal"
    spec = load_bridge(_write(data))
    with pytest.raises(InputError, match="mechanism or unsupported") as e:
        BridgeModel(spec)
    joint = re.search(r"at joint (\S+) \(near plane", e.value.problem).group(1)
    assert joint in (str(bar["start"]), str(bar["end"]))


def _write(data, _count=[0]):
    import tempfile
    _count[0] += 1
    path = Path(tempfile.mkdtemp()) / f"bridge_{_count[0]}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
