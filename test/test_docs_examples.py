"""docs/scenarios.md must not rot: its example files load and build, and every key the loaders know
is documented.

A ```yaml block whose first line is `# file: KIND/NAME.yaml` (KIND: scenarios, bridges, trains) is a
complete file: it is written to tmp_path/config/KIND/NAME.yaml, so the scenarios find their bridge
and train by name, and loaded. Any other yaml block must at least parse.
"""
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim.bridge import BridgeModel
from bridge_sim.config import load_bridge, load_scenario, load_train
from bridge_sim.coupling import setup
from bridge_sim.errors import InputError
from bridge_sim.vehicles import build_fleet

DOC = Path(__file__).resolve().parent.parent / "docs" / "scenarios.md"
TEXT = DOC.read_text()
BLOCKS = re.findall(r"^```yaml\n(.*?)^```", TEXT, flags=re.S | re.M)
FILE = re.compile(r"# file: (scenarios|bridges|trains)/([A-Za-z0-9_]+)\.yaml\n")
FILES = {}
for block in BLOCKS:
    m = FILE.match(block)
    if m:
        FILES[(m.group(1), m.group(2))] = block
FT, IN, LB, KIP = 0.3048, 0.0254, 0.45359237, 4448.2216152605


@pytest.fixture
def tree(tmp_path):
    for (kind, name), text in FILES.items():
        d = tmp_path / "config" / kind
        d.mkdir(parents=True, exist_ok=True)
        (d / f"{name}.yaml").write_text(text)
    return tmp_path / "config"


def test_the_doc_has_each_example():
    kinds = {k for k, _ in FILES}
    assert kinds == {"scenarios", "bridges", "trains"}
    bridges = [yaml.safe_load(t) for (k, _), t in FILES.items() if k == "bridges"]
    assert {b["kind"] for b in bridges} == {"truss", "girder"}
    models = {v["model"] for (k, _), t in FILES.items() if k == "trains" for v in yaml.safe_load(t)["vehicle_types"].values()}
    assert models == {"rigid_body", "moving_force", "sprung_mass"}
    for block in BLOCKS:                        # fragments too
        assert yaml.safe_load(block) is not None


@pytest.mark.parametrize("name", sorted(n for k, n in FILES if k == "bridges"))
def test_bridge_example_builds(tree, name):
    spec = load_bridge(tree / "bridges" / f"{name}.yaml")
    model = BridgeModel(spec)                   # refuses mechanisms and unsupported structures
    f = model.modes(3).frequencies
    assert np.all(f > 0)


@pytest.mark.parametrize("name", sorted(n for k, n in FILES if k == "trains"))
def test_train_example_loads(tree, name):
    train = load_train(tree / "trains" / f"{name}.yaml")
    assert train.vehicles and train.length >= 0


@pytest.mark.parametrize("name", sorted(n for k, n in FILES if k == "scenarios"))
def test_scenario_example_sets_up(tree, name):
    sc = load_scenario(tree / "scenarios" / f"{name}.yaml")
    case = setup(sc)                            # builds the damped model, the fleet, dt and the steps
    assert case.dt > 0 and np.all(case.n_steps > 0)


def test_pratt_example_is_what_the_doc_says(tree):
    sc = load_scenario(tree / "scenarios" / "doc_pratt.yaml")
    b = sc.bridge
    assert b.plane_spacing == pytest.approx(19 * FT + 4 * IN)
    assert b.span == pytest.approx(150 * FT)
    assert b.floor_mass == pytest.approx(1000 * LB / FT * 150 * FT)
    # 12 joints and 21 bars, 3 reactions: statically determinate, m + r = 2 j
    assert len(b.members) + 3 == 2 * len(b.joints)
    model = BridgeModel(b)
    assert model.joint_ids[len(b.joints) + 3] == "16"           # far-plane joint 4
    assert model.member_ids[len(b.members) + 2] == "24"         # far-plane member 3
    i40 = model.member_ids.index("40")
    assert model.member_area[i40] == pytest.approx(16 * IN**2)  # far_plane.areas
    assert model.member_area[model.member_ids.index("19")] == pytest.approx(14 * IN**2)
    assert sc.speeds == pytest.approx([20 * 0.44704, 40 * 0.44704, 60 * 0.44704])
    assert sc.speed_labels == ["20 mph", "40 mph", "60 mph"]
    assert sc.tracks[0].offset == pytest.approx(1 * FT) and sc.tracks[0].rail_spacing == pytest.approx(6.5 * FT)
    assert [c.name for c in sc.initial_conditions] == ["none", "bounce", "pitch_roll"]
    assert sc.initial_conditions[1].bounce == pytest.approx(0.5 * IN)


def test_train_example_is_what_the_doc_says(tree):
    t = load_train(tree / "trains" / "doc_mixed.yaml")
    assert [v.name for v in t.vehicles] == ["loco", "load_car_1", "load_car_2", "hopper"]
    # The axle positions the doc lists, by hand: loco 0..54 ft; +12 ft gap; load car 5 ft 10 in long;
    # +20 ft between the copies and before the hopper.
    want = [[0, 6.5, 13, 41, 47.5, 54], [66, 71 + 10 / 12], [91 + 10 / 12, 97 + 8 / 12], [117 + 8 / 12]]
    for got, exp in zip(t.axle_offsets(), want):
        assert np.allclose(got, np.array(exp) * FT, rtol=0, atol=1e-9)
    loco = t.vehicles[0]
    kp, ks = 30000 * KIP / 1000 / IN, 12000 * KIP / 1000 / IN
    assert loco.stiffness == pytest.approx(kp * ks / (kp + ks))
    assert loco.centroid == pytest.approx(27 * FT) and loco.half_gauge == pytest.approx(2 * FT + 5.5 * IN)
    assert t.vehicles[1].axle_loads == pytest.approx([65 * KIP, 65 * KIP])
    assert t.vehicles[3].body_mass == pytest.approx(80000 * LB)
    sc = load_scenario(tree / "scenarios" / "doc_pratt.yaml")
    _, layout = build_fleet(sc)
    assert layout.n_wheels == 21                # 12 + 4 + 4 + 1, as the doc says


def test_girder_example_is_what_the_doc_says(tree):
    b = load_bridge(tree / "bridges" / "doc_girder.yaml")
    assert [j.id for j in b.joints] == [str(i) for i in range(1, 14)]
    assert b.deck_joints == [j.id for j in b.joints]
    assert np.allclose([j.x for j in b.joints], np.arange(13) * 5 * FT)
    assert b.supports == [("1", "pin"), ("13", "roller")]
    model = BridgeModel(b)
    assert model.joint_ids[13] == "F1" and model.member_ids[-1] == "F12"
    # First frequency against the continuous simply supported beam, f1 = π/(2L²) √(EI/m). Per plane, m is
    # the girder plus its share of the floor, which goes equally to all 13 deck joints of the two planes
    # (§2.1), two of them on the supports: 12/13 of half the floor per length moves.
    EI = 1.45e9 * KIP * IN**2
    m = 450 * LB / FT + 1500 * LB / FT / 2 * 12 / 13
    L = 60 * FT
    f1 = math.pi / (2 * L**2) * math.sqrt(EI / m)
    # 12 beam elements with lumped mass: the discretisation error is a few 0.1 %
    assert model.modes(1).frequencies[0] == pytest.approx(f1, rel=1e-2)


# --- every key the loaders know is in a table row of the doc -------------------------------------
DOC_KEYS = set(re.findall(r"^\| `([A-Za-z_.]+)`", TEXT, flags=re.M))
DOC_KEYS |= {k.split(".")[-1] for k in DOC_KEYS}
for row in re.findall(r"^\| (`[^|]+`(?:, `[^|]+`)+) \|", TEXT, flags=re.M):   # rows naming several keys
    DOC_KEYS |= set(re.findall(r"`([A-Za-z_.]+)`", row))

PROBES = [
    ("scenarios", "doc_pratt", ()), ("scenarios", "doc_pratt", ("tracks", 0)), ("scenarios", "doc_pratt", ("trains", 0)),
    ("scenarios", "doc_pratt", ("initial_conditions", 0)), ("scenarios", "doc_pratt", ("speeds",)),
    ("scenarios", "doc_girder", ("damping",)), ("scenarios", "doc_pratt", ("solver",)),
    ("scenarios", "doc_pratt", ("outputs",)), ("scenarios", "doc_pratt", ("outputs", "units")),
    ("bridges", "doc_pratt", ()), ("bridges", "doc_pratt", ("floor",)), ("bridges", "doc_pratt", ("material",)),
    ("bridges", "doc_pratt", ("joints", 0)), ("bridges", "doc_pratt", ("members", 0)), ("bridges", "doc_pratt", ("supports", 0)),
    ("bridges", "doc_pratt", ("numbering",)), ("bridges", "doc_pratt", ("report",)), ("bridges", "doc_pratt", ("far_plane",)),
    ("bridges", "doc_girder", ("girder",)),
    ("trains", "doc_mixed", ()), ("trains", "doc_mixed", ("consist", 0)),
    ("trains", "doc_mixed", ("vehicle_types", "loco")), ("trains", "doc_mixed", ("vehicle_types", "load_car")),
    ("trains", "doc_mixed", ("vehicle_types", "hopper")), ("trains", "doc_mixed", ("vehicle_types", "loco", "stiffness")),
]


@pytest.mark.parametrize("kind,name,path", PROBES, ids=[f"{k}/{n}:{'.'.join(map(str, p)) or 'top'}" for k, n, p in PROBES])
def test_every_known_key_is_documented(tree, kind, name, path):
    """Put an unknown key into one section of an example; the loader's reply lists the keys it knows
    there ('known here: ...'), and each must be documented."""
    file = tree / kind / f"{name}.yaml"
    data = yaml.safe_load(file.read_text())
    node = data
    for p in path:
        node = node[p]
    node["zz_probe"] = 1
    file.write_text(yaml.safe_dump(data, sort_keys=False))
    loader = {"scenarios": load_scenario, "bridges": load_bridge, "trains": load_train}[kind]
    with pytest.raises(InputError) as e:
        loader(file)
    assert e.value.key.endswith("zz_probe") and "unknown key" in e.value.problem
    known = e.value.problem.split("known here: ")[1].rstrip(")").split(", ")
    assert known and known != ["none"]
    missing = [k for k in known if k not in DOC_KEYS]
    assert not missing, f"{kind} {'.'.join(map(str, path)) or '(top)'}: undocumented keys {missing}"
