"""Scenario, bridge and train files: YAML in, validated plain dataclasses (SI) out.

Every key is checked: unknown keys, missing keys, wrong dimensions and non-positive sizes
raise :class:`InputError` naming the file and the key. See docs/scenarios.md.
"""
import errno
import os
import stat
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .errors import InputError, warn_input
from .irregularity import check_start, default_start, parse_irregularity
from .sections import MAX_ID, MAX_NAME, Section, _id  # noqa: F401  (re-exported: the key-by-key reader lives in sections)
from .units import check_unit, quantity, show

PACKAGE = "bridge_sim"


def config_dir(module_dir=None, prefixes=None):
    """The built-in config/: the source tree's, else <prefix>/share/bridge_sim/config (setup.py's
    data_files) of the first of ``prefixes`` that has one; by default the prefix holding this
    package (<prefix>/lib/pythonX.Y/site-packages/bridge_sim) and the interpreter's."""
    here = Path(module_dir or Path(__file__).resolve().parent)
    source = here.parent / "config"
    if (source / "scenarios").is_dir():
        return source
    if prefixes is None:
        prefixes = ([here.parents[3]] if len(here.parents) > 3 and here.parents[2].name == "lib" else []) + [Path(sys.prefix)]
    for prefix in prefixes:
        d = Path(prefix) / "share" / PACKAGE / "config"
        if (d / "scenarios").is_dir():
            return d
    return source


CONFIG_DIR = config_dir()
MAX_FILE_BYTES = 10_000_000   # a scenario, bridge or train file
MAX_NODES = 200_000           # YAML nodes after aliases are expanded ("billion laughs")
MAX_ELEMENTS = 1000           # girder.elements; truss joints (the stiffness is dense)
MAX_VEHICLES = 1000           # vehicles in one train
MAX_SPEEDS = 1000             # cases of a speed range


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping (PyYAML would keep the last silently)
    and a document whose aliases expand to more than MAX_NODES nodes."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for k, _ in node.value:
            key = self.construct_object(k, deep=True)
            if not isinstance(key, (str, int, float, bool)):
                continue
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"key {show(key)} is given twice", k.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and _expanded_size(node) > MAX_NODES:
            raise _TooBig(f"its aliases expand to more than {MAX_NODES} nodes")
        return node


class _TooBig(Exception):
    pass


def _expanded_size(root):
    """Nodes in the YAML graph with every alias expanded (each shared node counted each time it is
    reached), by one pass over the distinct nodes."""
    size, order, stack = {}, [], [root]
    while stack:                                   # distinct nodes, parents before children
        node = stack.pop()
        if id(node) in size:
            continue
        size[id(node)] = 1
        order.append(node)
        if isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            stack.extend(x for kv in node.value for x in kv)
    for node in reversed(order):                   # children first; a cycle counts once
        if isinstance(node, yaml.SequenceNode):
            size[id(node)] = min(1 + sum(size[id(c)] for c in node.value), MAX_NODES + 1)
        elif isinstance(node, yaml.MappingNode):
            size[id(node)] = min(1 + sum(size[id(x)] for kv in node.value for x in kv), MAX_NODES + 1)
    return size[id(root)]


NUL_MARK = "\ue000"    # a raw NUL byte, swapped for a private-use character so that YAML can parse the rest


def _nul_path(data):
    """The key path of the first string (key or value) holding a NUL, or None."""
    stack = [("", data)]
    while stack:
        path, node = stack.pop()
        if isinstance(node, str) and ("\0" in node or NUL_MARK in node):
            return path or "<top>"
        if isinstance(node, dict):
            for k, v in node.items():
                kp = f"{path}.{k}" if path else str(k)
                if isinstance(k, str) and ("\0" in k or NUL_MARK in k):
                    return kp
                stack.append((kp, v))
        elif isinstance(node, list):
            stack.extend((f"{path}[{i}]", v) for i, v in enumerate(node))
    return None


def unusable(path):
    """Why ``path`` cannot be read as a file: None if it is a regular file; 'missing' if nothing is
    there; else what it is (a directory, a FIFO, a device, a dangling or looping symbolic link)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "a dangling symbolic link" if os.path.islink(path) else "missing"
    except OSError as e:
        return "a symbolic link loop" if e.errno == errno.ELOOP else f"not readable ({e.strerror})"
    if stat.S_ISREG(mode):
        return None if os.access(path, os.R_OK) else "not readable (permission denied)"
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def read_yaml(path, key="file"):
    """Read one YAML file into a mapping: a regular file of at most MAX_FILE_BYTES, UTF-8, with no
    NUL and no alias bomb; every failure is an InputError naming the file."""
    path = Path(path)
    why = unusable(path)
    if why == "missing":
        raise InputError(path, key, "file not found")
    if why is not None:
        raise InputError(path, key, f"file not found: it is {why}" if why == "a directory" else f"cannot read the file: it is {why}")
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise InputError(path, key, f"larger than {MAX_FILE_BYTES // 1_000_000} MB")
        text = raw.decode("utf-8")
        data = yaml.load(text.replace("\0", NUL_MARK), Loader=_Loader)
    except UnicodeDecodeError as e:
        raise InputError(path, "<top>", f"not a UTF-8 text file (byte {e.start})") from None
    except OSError as e:
        raise InputError(path, key, f"cannot read the file: {e.strerror}") from None
    except _TooBig as e:
        raise InputError(path, "<top>", f"refused: {e}") from None
    except RecursionError:
        raise InputError(path, "<top>", "nested too deeply") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "<top>"
        problem = str(getattr(e, "problem", None) or e).replace("\n", " ")
        raise InputError(path, where, f"not valid YAML: {show(problem)[1:-1]}") from None
    nul = _nul_path(data)
    if nul is not None:
        raise InputError(path, nul, "contains a NUL character")
    if not isinstance(data, dict):
        raise InputError(path, "<top>", "expected a mapping at the top level")
    return data


def resolve(ref, kind, base_file, key):
    """Find a bridge or train file: a path (relative to the scenario) or a name under config/<kind>/.
    A candidate that exists but is not a readable file is an error, never passed over for the next."""
    base_dir = Path(base_file).resolve().parent
    candidates = []
    ref = str(ref)
    if ref.endswith((".yaml", ".yml")):
        candidates += [base_dir / ref, Path(ref)]
    else:
        candidates += [base_dir.parent / kind / f"{ref}.yaml", base_dir / kind / f"{ref}.yaml", CONFIG_DIR / kind / f"{ref}.yaml"]
    for c in candidates:
        why = unusable(c)
        if why is None:
            return c
        if why != "missing":
            raise InputError(base_file, key, f"{kind[:-1]} {show(ref)} resolves to {c}, which is {why} "
                             "(it is not passed over for a file further down the search path)")
    raise InputError(base_file, key, f"no {kind[:-1]} file named {show(ref)} (looked in {', '.join(str(c.parent) for c in candidates)})")


# ---------------------------------------------------------------- bridge
MEMBER_KINDS = ("bottom_chord", "top_chord", "chord", "diagonal", "end_post", "hanger", "vertical",
                "floor_beam", "stringer", "girder", "other")


@dataclass
class JointSpec:
    id: str
    x: float
    y: float
    mass: float = 0.0          # extra lumped mass at the joint, kg (each plane)


@dataclass
class MemberSpec:
    id: str
    start: str
    end: str
    kind: str
    E: float
    A: float = 0.0             # truss: area, m^2
    density: float = 0.0       # kg/m^3 (truss)
    EI: float = 0.0            # girder: bending stiffness, N m^2
    mass_per_length: float = 0.0  # girder, kg/m
    section_modulus: float = 0.0  # girder, m^3 (0: stress not reported)


@dataclass
class BridgeSpec:
    name: str
    file: str
    kind: str                  # "truss" | "girder"
    plane_spacing: float       # c, m
    joints: list
    members: list
    supports: list             # [(joint id, "pin" | "roller")]
    deck_joints: list          # joint ids of the loaded chord, in order of x
    floor_mass: float          # total floor-system mass, kg (both planes)
    stringer_spacing: float
    deck: str                  # "open" | "ballasted"
    far_joint_offset: object   # int offset for far-plane ids, or None ("F" prefix)
    far_member_offset: object
    report_members: list
    report_joints: list
    far_plane: dict = field(default_factory=dict)   # per-member area overrides on the far plane
    test_max_impact: dict = field(default_factory=dict)  # field-test maximum impact (%) per member kind

    @property
    def deck_x(self):
        by_id = {j.id: j for j in self.joints}
        return [by_id[i].x for i in self.deck_joints]

    @property
    def span(self):
        xs = self.deck_x
        return max(xs) - min(xs)

    @property
    def panel_length(self):
        xs = sorted(self.deck_x)
        return max(b - a for a, b in zip(xs, xs[1:]))


def load_bridge(path, extreme=False):
    """Read a bridge file (docs/scenarios.md, "Bridge files"); ``extreme`` (the scenario's
    solver.allow_extreme) turns implausible values into warnings."""
    path = Path(path)
    s = Section(read_yaml(path), path, extreme=extreme)
    name = s.text("name")
    kind = s.choice("kind", ("truss", "girder"))
    c = s.q("plane_spacing", "length", positive=True)
    stringer_spacing, floor_mass, floor_mpl, deck = _floor(s)
    E_default, rho_default = _material(s)
    if kind == "truss":
        joints, members, supports, deck_joints = _truss(s, E_default, rho_default)
    else:
        joints, members, supports, deck_joints = _girder(s)
    xs = [next(j.x for j in joints if j.id == d) for d in deck_joints]
    if any(b <= a for a, b in zip(xs, xs[1:])):
        raise InputError(path, "deck_joints", "deck joints must be listed in increasing x")
    if floor_mpl:
        floor_mass = floor_mpl * (xs[-1] - xs[0])
    fjo, fmo = _numbering(s)
    rep_m, rep_j, test_max = _report(s)
    far = _far_plane(s, kind, members)
    s.raw("description", None)
    s.raw("notes", None)
    s.done()
    return BridgeSpec(name, str(path), kind, c, joints, members, supports, deck_joints, floor_mass,
                      stringer_spacing, deck, fjo, fmo, rep_m, rep_j, far, test_max)


def _floor(s):
    floor = s.sub("floor", default={})
    stringer_spacing = floor.q("stringer_spacing", "length", default=0.0, nonnegative=True)
    if floor.has("mass") and floor.has("mass_per_length"):
        raise InputError(s.file, floor.key("mass"), "give either floor.mass or floor.mass_per_length, not both")
    floor_mass = floor.q("mass", "mass", default=0.0, nonnegative=True)
    floor_mpl = floor.q("mass_per_length", "mass_per_length", default=0.0, nonnegative=True)
    deck = floor.choice("deck", ("open", "ballasted"), default="open")
    floor.done()
    return stringer_spacing, floor_mass, floor_mpl, deck


def _material(s):
    material = s.sub("material", default={})
    E_default = material.q("E", "modulus", default=None, positive=True)
    rho_default = material.q("density", "density", default=0.0, nonnegative=True)
    material.done()
    return E_default, rho_default


def _truss(s, E_default, rho_default):
    """Joints, members, supports and deck joints of a truss, each checked against the others."""
    path = s.file
    joints = _truss_joints(s)
    ids = [j.id for j in joints]
    members = _truss_members(s, joints, E_default, rho_default)
    supports = []
    for ss in s.items("supports"):
        j = _id(ss.raw("joint"), path, ss.key("joint"))
        if j not in ids:
            raise InputError(path, ss.key("joint"), f"support at joint {show(j)}, which is not in joints")
        supports.append((j, ss.choice("type", ("pin", "roller"))))
        ss.done()
    raw_deck = s.raw("deck_joints")
    if not isinstance(raw_deck, list) or len(raw_deck) < 2:
        raise InputError(path, "deck_joints", "expected a list of at least two joint ids")
    deck_joints = [_id(v, path, f"deck_joints[{i}]") for i, v in enumerate(raw_deck)]
    for i, j in enumerate(deck_joints):
        if j not in ids:
            raise InputError(path, f"deck_joints[{i}]", f"joint {show(j)} is not in joints")
    if s.has("girder"):
        raise InputError(path, "girder", "not used for kind: truss (give joints and members)")
    return joints, members, supports, deck_joints


def _truss_joints(s):
    path = s.file
    items = s.items("joints")
    if len(items) > MAX_ELEMENTS:
        raise InputError(path, "joints", f"{len(items)} joints are above the limit of {MAX_ELEMENTS}")
    joints = []
    for js in items:
        joints.append(JointSpec(_id(js.raw("id"), path, js.key("id")), js.q("x", "length"), js.q("y", "length"),
                                js.q("mass", "mass", default=0.0, nonnegative=True)))
        js.done()
    ids = [j.id for j in joints]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise InputError(path, "joints", f"joint id {show(dup)} is used twice")
    if len(joints) < 2:
        raise InputError(path, "joints", "a truss needs at least two joints")
    return joints


def _truss_members(s, joints, E_default, rho_default):
    path = s.file
    at = {j.id: (j.x, j.y) for j in reversed(joints)}     # the first joint of an id, as a search would find
    members = []
    for ms in s.items("members"):
        mid = _id(ms.raw("id"), path, ms.key("id"))
        start, end = _id(ms.raw("start"), path, ms.key("start")), _id(ms.raw("end"), path, ms.key("end"))
        for k, j in (("start", start), ("end", end)):
            if j not in at:
                raise InputError(path, ms.key(k), f"member {show(mid)[1:-1]} names joint {show(j)}, which is not in joints")
        if start == end:
            raise InputError(path, ms.key("end"), f"member {show(mid)[1:-1]} starts and ends at joint {show(start)[1:-1]}")
        if at[start] == at[end]:
            raise InputError(path, ms.key("end"), f"member {show(mid)[1:-1]} has zero length (joints {start} and {end} coincide)")
        E = ms.q("E", "modulus", default=E_default, positive=True)
        if E is None:
            raise InputError(path, ms.key("E"), "missing key (and no material.E default)")
        members.append(MemberSpec(mid, start, end, ms.choice("kind", MEMBER_KINDS, default="other"), E,
                                  A=ms.q("area", "area", positive=True),
                                  density=ms.q("density", "density", default=rho_default, nonnegative=True)))
        ms.done()
    if not members:
        raise InputError(path, "members", "a truss needs at least one member")
    mids = [m.id for m in members]
    if len(set(mids)) != len(mids):
        raise InputError(path, "members", f"member id {show(next(i for i in mids if mids.count(i) > 1))} is used twice")
    return members


def _girder(s):
    """The joints and beam elements a girder section generates: equal elements, pinned at joint 1."""
    path = s.file
    g = s.sub("girder")
    length = g.q("length", "length", positive=True)
    n = g.number("elements", positive=True, integer=True, maximum=MAX_ELEMENTS)
    if n < 2:
        raise InputError(path, g.key("elements"), f"a girder needs at least 2 elements, got {n} (with 1, both joints are supports and nothing can move)")
    EI = g.q("EI", "bending_stiffness", positive=True)
    mpl = g.q("mass_per_length", "mass_per_length", positive=True)
    Sx = g.q("section_modulus", "section_modulus", default=0.0, nonnegative=True)
    g.done()
    joints = [JointSpec(str(i + 1), length * i / n, 0.0) for i in range(n + 1)]
    members = [MemberSpec(str(i + 1), str(i + 1), str(i + 2), "girder", E=1.0, EI=EI, mass_per_length=mpl, section_modulus=Sx)
               for i in range(n)]
    supports = [("1", "pin"), (str(n + 1), "roller")]
    for k in ("joints", "members", "supports", "deck_joints"):
        if s.has(k):
            raise InputError(path, k, "not used for kind: girder (the girder section generates them)")
    return joints, members, supports, [j.id for j in joints]


def _numbering(s):
    numbering = s.sub("numbering", default={})
    fjo = fmo = None
    if numbering.has("far_joint_offset"):
        fjo = numbering.number("far_joint_offset", None, positive=True, integer=True, maximum=1_000_000)
    if numbering.has("far_member_offset"):
        fmo = numbering.number("far_member_offset", None, positive=True, integer=True, maximum=1_000_000)
    numbering.done()
    return fjo, fmo


TEST_MAX_IMPACT = (0.0, 1000.0)   # %: the plausible range of a field-test maximum impact


def _report(s):
    report = s.sub("report", default={})
    rep_m = report.ids("members", [])
    rep_j = report.ids("joints", [])
    test_max = {}
    if report.has("test_max_impact"):
        tm = report.sub("test_max_impact")
        for kind_name in list(tm.data):
            if kind_name not in MEMBER_KINDS:
                raise InputError(s.file, tm.key(kind_name), f"unknown member kind (known: {', '.join(MEMBER_KINDS)})")
            value = float(tm.number(kind_name))
            if value < 0:
                raise InputError(s.file, tm.key(kind_name), f"must not be negative, got {show(value)} (an impact in %)")
            test_max[kind_name] = tm.plausible(value, "dimensionless", kind_name, TEST_MAX_IMPACT)
        tm.done()
    report.done()
    return rep_m, rep_j, test_max


def _far_plane(s, kind, members):
    fp = s.sub("far_plane", default={})
    far = {}
    if fp.has("areas"):
        areas = fp.sub("areas")
        far["areas"] = {}
        mids = {mm.id for mm in members}
        for mid in list(areas.data):
            m = _id(mid, s.file, areas.key(mid))
            if kind != "truss" or m not in mids:
                raise InputError(s.file, areas.key(mid), f"no truss member {show(m)} in members")
            far["areas"][m] = areas.q(mid, "area", positive=True)
        areas.done()
    fp.done()
    return far


# ---------------------------------------------------------------- trains
@dataclass
class VehicleSpec:
    name: str
    model: str                 # "moving_force" | "sprung_mass" | "rigid_body"
    axles: list                # distance of each axle behind the vehicle's first axle, m
    axle_loads: list = None    # moving_force: N per axle
    body_mass: float = 0.0     # Mb, kg
    pitch_inertia: float = 0.0  # Ib, kg m^2
    roll_inertia: float = 0.0   # Jb, kg m^2
    unsprung_mass: float = 0.0  # Mu per wheel (half a wheel-axle set), kg
    stiffness: float = 0.0      # ky per wheel, N/m (primary and secondary in series)
    damping: float = 0.0        # cy per wheel, N s/m
    half_gauge: float = None    # b, m (None: half the track's rail spacing)
    centroid: float = None      # distance of the body centroid behind the first axle, m


@dataclass
class TrainSpec:
    name: str
    file: str
    vehicles: list
    gaps: list                 # gap after vehicle i: last axle of i to first axle of i+1, m
    couplers: str = "none"     # "none" | "universal_joint" (R-447 §2.2: adjacent bodies pinned)
    coupler_stiffness: float = None  # k_c of every coupler, N/m (None: stiff, couplers.STIFF_FACTOR)

    def axle_offsets(self):
        """Distance of every axle behind the train's first axle, per vehicle."""
        out, front = [], 0.0
        for v, gap in zip(self.vehicles, self.gaps + [0.0]):
            out.append([front + a for a in v.axles])
            front += v.axles[-1] + gap
        return out

    @property
    def length(self):
        return self.axle_offsets()[-1][-1]


def _series_stiffness(sec, key):
    value = sec.raw(key)
    if isinstance(value, dict):
        sub = sec.child(value, key)
        kp = sub.q("primary", "stiffness", positive=True)
        ks = sub.q("secondary", "stiffness", positive=True)
        sub.done()
        return 1.0 / (1.0 / kp + 1.0 / ks)   # §2.2: springs in series
    return sec.quantity(value, "stiffness", sec.key(key), positive=True)


def _series_damping(sec, key):
    value = sec.raw(key, 0.0)
    if isinstance(value, dict):
        sub = sec.child(value, key)
        cp = sub.q("primary", "damping", nonnegative=True)
        cs = sub.q("secondary", "damping", nonnegative=True)
        sub.done()
        return 0.0 if cp == 0 or cs == 0 else 1.0 / (1.0 / cp + 1.0 / cs)
    return sec.quantity(value, "damping", sec.key(key), nonnegative=True)


HALF_GAUGE = (0.1, 3.0)   # m: half the distance between the wheels' contact points (standard gauge: 0.75 m)


def parse_vehicle(v, name):
    model = v.choice("model", ("moving_force", "sprung_mass", "rigid_body"))
    if model == "sprung_mass":
        spec = VehicleSpec(name, model, [0.0], body_mass=v.q("mass", "mass", positive=True),
                           stiffness=_series_stiffness(v, "stiffness"), damping=_series_damping(v, "damping"),
                           unsprung_mass=v.q("unsprung_mass", "mass", default=0.0, nonnegative=True))
        v.done()
        return spec
    axles = v.qlist("axles", "length", nonnegative=True)
    if any(b <= a for a, b in zip(axles, axles[1:])) or axles[0] != 0.0:
        raise InputError(v.file, v.key("axles"), "axle positions start at 0 (the first axle) and increase towards the rear")
    if model == "moving_force":
        loads = v.qlist("axle_loads", "force", positive=True)
        if len(loads) != len(axles):
            raise InputError(v.file, v.key("axle_loads"), f"{len(loads)} loads for {len(axles)} axles")
        v.done()
        return VehicleSpec(name, model, axles, axle_loads=loads)
    if len(axles) not in (4, 6):
        raise InputError(v.file, v.key("axles"), f"a rigid_body vehicle has 4 or 6 wheel-axle sets, got {len(axles)}")
    spec = VehicleSpec(name, model, axles, body_mass=v.q("body_mass", "mass", positive=True),
                       pitch_inertia=v.q("pitch_inertia", "inertia", positive=True),
                       roll_inertia=v.q("roll_inertia", "inertia", positive=True),
                       unsprung_mass=v.q("unsprung_mass", "mass", default=0.0, nonnegative=True),
                       stiffness=_series_stiffness(v, "stiffness"), damping=_series_damping(v, "damping"),
                       half_gauge=v.q("half_gauge", "length", default=None, positive=True, within=HALF_GAUGE),
                       centroid=v.q("centroid", "length", default=None, nonnegative=True))
    if spec.centroid is not None:
        v.plausible(spec.centroid, "length", "centroid", (0.0, axles[-1]))   # over the wheelbase, first to last axle
    v.done()
    return spec


def load_train(path, extreme=False):
    """Read a train file (docs/scenarios.md, "Train files"); ``extreme`` as for load_bridge."""
    path = Path(path)
    s = Section(read_yaml(path), path, extreme=extreme)
    name = s.text("name")
    types = s.sub("vehicle_types")
    templates = {}
    for tname in list(types.data):
        templates[str(tname)] = types.sub(tname)
        types.used.add(tname)
    vehicles, gaps = [], []
    consist = s.items("consist")
    if not consist:
        raise InputError(path, "consist", "a train needs at least one vehicle")
    parsed = {}
    for i, c in enumerate(consist):
        t = c.text("vehicle")
        if t not in templates:
            raise InputError(path, c.key("vehicle"), f"unknown vehicle type {show(t)} (defined: {show(', '.join(templates))[1:-1]})")
        if t not in parsed:
            parsed[t] = parse_vehicle(templates[t], t)
        count = c.number("count", default=1, positive=True, integer=True, maximum=MAX_VEHICLES)
        if len(vehicles) + count > MAX_VEHICLES:
            raise InputError(path, c.key("count"), f"the train would have {len(vehicles) + count} vehicles, above the limit of {MAX_VEHICLES}")
        gap = c.q("gap_after", "length", default=None, nonnegative=True)
        if gap is None and (i < len(consist) - 1 or count > 1):
            raise InputError(path, c.key("gap_after"), "missing key (distance from this vehicle's last axle to the next vehicle's first axle"
                             + ("; needed between the copies of a vehicle with count > 1)" if count > 1 else ")"))
        c.done()
        for k in range(count):
            base = parsed[t]
            vehicles.append(VehicleSpec(**{**base.__dict__, "name": f"{t}{'' if count == 1 else '_' + str(k + 1)}"}))
            gaps.append(gap if gap is not None else 0.0)
    couplers = s.choice("couplers", ("none", "universal_joint"), default="none")
    k_c = s.q("coupler_stiffness", "stiffness", default=None, positive=True)
    if k_c is not None and couplers == "none":
        raise InputError(path, "coupler_stiffness", "given, but couplers is none (set couplers: universal_joint)")
    if couplers != "none" and any(v.model == "moving_force" for v in vehicles):
        raise InputError(path, "couplers", "moving_force vehicles have no body to couple: use sprung_mass or rigid_body")
    s.raw("description", None)
    s.raw("notes", None)
    s.done()
    # Unique vehicle names, in train order.
    seen = {}
    for v in vehicles:
        seen[v.name] = seen.get(v.name, 0) + 1
    counter = {}
    for v in vehicles:
        if seen[v.name] > 1:
            counter[v.name] = counter.get(v.name, 0) + 1
            v.name = f"{v.name}_{counter[v.name]}"
    return TrainSpec(name, str(path), vehicles, gaps[:-1], couplers, k_c)


# ---------------------------------------------------------------- scenario
@dataclass
class TrackSpec:
    name: str
    offset: float              # lateral offset of the track centreline from the bridge centreline, m (+ towards far plane)
    rail_spacing: float        # lateral distance between the two rails' load lines, m
    irregularity: object = None  # irregularity.IrregularitySpec, or None: level rails


@dataclass
class TrafficSpec:
    train: TrainSpec
    track: str
    start: float               # x of the train's first axle at t = 0, m
    direction: int             # +1 travels towards +x, -1 towards -x
    start_given: object = None  # `start` as the file wrote it (None: the default)


@dataclass
class InitialCondition:
    """Body motion imposed on entry to the span, always in the engine's sense (up positive; pitch +
    raises the first-axle end; roll + raises the far-plane side), whatever convention the file used."""
    name: str
    bounce: float = 0.0        # m, applied to every rigid-body or sprung vehicle on entry to the span
    pitch: float = 0.0         # rad
    roll: float = 0.0          # rad
    convention: str = "bridge_sim"   # the convention the values were written in (kept for reports)


# How each convention's positive bounce, pitch and roll map to the engine's (up positive; pitch +
# raises the first-axle end; roll + raises the far-plane side). R-447 eq. (5) reads
# F = Mu(g - v'') + ky(yb +- li phib +- b thetab - vb) + Ms g: the contact force grows with yb - vb,
# and vb is the deflection, down positive in Tables 3-6, so the report's yb is down positive and its
# +0.5 in bounce compresses the springs. Its pitch is taken the same way (down positive: + lowers the
# first-axle end; the report gives no sign for li). Its roll: + lowers the near-plane side (loads the
# near truss first), decided from Tables 4 and 6 (docs/validation.md, "Initial conditions").
IC_CONVENTIONS = {"bridge_sim": (1.0, 1.0, 1.0), "r447": (-1.0, -1.0, 1.0)}


@dataclass
class DampingSpec:
    model: str = "none"        # none | proportional (C = a w1 M, eq. 1) | rayleigh
    ratio: float = 0.0
    frequencies: tuple = ()    # rayleigh: the two frequencies (Hz) where the ratio is met




COUPLER_RAMP = 1.5      # m: the default solver.coupler_ramp (docs/scenarios.md, "Couplers")


@dataclass
class SolverSpec:
    coupling: str = "partitioned"
    integrator: str = "newmark"
    dt: float = None
    condense: str = "none"
    modes_kept: int = None       # None: every mode up to max_frequency
    max_frequency: float = 50.0  # Hz
    extra_time: float = 0.0
    steps_per_mode: int = 20
    allow_extreme: bool = False  # implausible values are warned about instead of refused
    coupler_ramp: float = COUPLER_RAMP   # m of travel over which a coupler takes up an entry's jump (0: at once)


@dataclass
class OutputSpec:
    members: object = "all"
    joints: object = "all"
    history: bool = True
    history_format: str = "npz"
    vehicle_history: bool = True
    units: dict = field(default_factory=dict)


DEFAULT_UNITS = {"length": "m", "deflection": "mm", "force": "kN", "moment": "kN*m", "stress": "MPa", "speed": "km/h", "time": "s"}
UNIT_DIMENSIONS = {"length": "length", "deflection": "length", "force": "force", "moment": "moment", "stress": "stress",
                   "speed": "speed", "time": "time"}


@dataclass
class Scenario:
    name: str
    file: str
    bridge: BridgeSpec
    tracks: list
    traffic: list
    speeds: list
    speed_labels: list
    initial_conditions: list
    damping: DampingSpec
    solver: SolverSpec
    outputs: OutputSpec
    files: dict = field(default_factory=dict)   # scenario key ("bridge", "trains[0].train") -> the file it resolved to
    realisations: object = None    # montecarlo.RealisationSpec, or None: one deterministic run per case
    warnings: list = field(default_factory=list)   # "key: problem" lines the outputs repeat (starts_on_span)

    def track(self, name):
        return next(t for t in self.tracks if t.name == name)


def load_scenario(path, speeds=None):
    """Read a scenario file and the bridge and train files it names (docs/scenarios.md)."""
    path = Path(path)
    s = Section(read_yaml(path, "scenario"), path)
    name = s.text("name")
    ss = s.sub("solver", default={})
    s.extreme = ss.extreme = ss.flag("allow_extreme", False)
    files = {"bridge": resolve(s.raw("bridge"), "bridges", path, "bridge")}
    bridge = load_bridge(files["bridge"], extreme=s.extreme)
    tracks = _tracks(s, bridge)
    traffic = _traffic(s, bridge, tracks, files)
    speed_values, labels = _speeds(s, speeds)
    ics = _initial_conditions(s)
    damping = _damping(s)
    solver = _solver(ss)
    if ss.has("coupler_ramp") and not any(t.train.couplers != "none" for t in traffic):
        raise InputError(path, "solver.coupler_ramp", "given, but no train has couplers (couplers: universal_joint)")
    outputs = _outputs(s)
    cautions = starts_on_span(traffic, (min(bridge.deck_x), max(bridge.deck_x)), outputs.units["length"])
    for key, problem in cautions:
        warn_input(path, key, problem)
    realisations = None
    if s.has("realisations"):
        from . import montecarlo
        realisations = montecarlo.parse(s.sub("realisations"), tracks, traffic,
                                        (min(bridge.deck_x), max(bridge.deck_x)))
    s.raw("description", None)
    s.raw("notes", None)
    s.done()
    return Scenario(name, str(path), bridge, tracks, traffic, speed_values, labels, ics, damping, solver, outputs,
                    {k: str(v) for k, v in files.items()}, realisations, [f"{k}: {p}" for k, p in cautions])


def starts_on_span(traffic, span, unit):
    """[(key, problem)]: the trains with an axle already on the span at t = 0. The span is then
    loaded all at once, and the response to that sudden load is part of the run's impacts. Lengths
    in `unit` (outputs.units.length), the start also as written."""
    import numpy as np
    from .units import to_unit
    out = []
    x0, x1 = span
    eps = 1e-9 * max(1.0, x1 - x0)
    for i, t in enumerate(traffic):
        x = t.start - t.direction * np.concatenate([np.asarray(a, float) for a in t.train.axle_offsets()])
        on = (x > x0 + eps) & (x < x1 - eps)
        if not on.any():
            continue
        entry = x0 if t.direction > 0 else x1
        onto = t.direction * (t.start - entry)
        length = lambda v: f"{to_unit(v, 'length', unit):.4g} {unit}"   # noqa: E731
        past = f", past its far end ({length(x1 - x0)} long)" if onto >= x1 - x0 - eps else ""
        out.append((f"trains[{i}].start",
                    f"train {show(t.train.name)} starts with its first axle {length(onto)} onto the span{past} "
                    f"(start {show(t.start_given)}), {int(on.sum())} of its {on.size} axles on it: at t = 0 they load "
                    f"it all at once, and the response to that sudden load is part of every impact of the run; "
                    f"leave start out (the first axle then starts on the span's end) or start at or "
                    f"{'before' if t.direction > 0 else 'beyond'} x = {length(entry)}"))
    return out


def resolved_files(sc):
    """One line saying which file each name in the scenario resolved to (the CLI prints it at run start)."""
    return f"{sc.file}: " + "; ".join(f"{key} {show(Path(f).stem)[1:-1]} = {f}" for key, f in sc.files.items())


def _tracks(s, bridge):
    path = s.file
    tracks = []
    for ts in s.items("tracks"):
        tracks.append(TrackSpec(ts.text("name"), ts.q("offset", "length", default=0.0),
                                ts.q("rail_spacing", "length", default=bridge.stringer_spacing or None, positive=True),
                                parse_irregularity(ts.raw("irregularity", None), ts.where("irregularity"),
                                                   (min(bridge.deck_x), max(bridge.deck_x)))))
        if tracks[-1].rail_spacing is None:
            raise InputError(path, ts.key("rail_spacing"), "missing key (and the bridge gives no floor.stringer_spacing)")
        half_c = bridge.plane_spacing / 2
        for side in (-1, 1):
            y = tracks[-1].offset + side * tracks[-1].rail_spacing / 2
            if abs(y) > half_c + 1e-9:
                raise InputError(path, ts.key("offset"), f"a rail of track {show(tracks[-1].name)} lies at {y:.3f} m from the bridge centreline, outside the planes at ±{half_c:.3f} m: its wheels are on no track")
        ts.done()
        if [t.name for t in tracks].count(tracks[-1].name) > 1:
            raise InputError(path, ts.key("name"), f"track name {show(tracks[-1].name)} is used twice")
    if not tracks:
        raise InputError(path, "tracks", "at least one track is needed")
    return tracks


def _traffic(s, bridge, tracks, files):
    """Each train, its track, where its first axle starts and which way it runs; ``files`` gets the
    file each train name resolved to."""
    path = s.file
    names = [t.name for t in tracks]
    traffic = []
    x0 = min(bridge.deck_x)
    x1 = max(bridge.deck_x)
    for tr in s.items("trains"):
        files[tr.key("train")] = resolve(tr.raw("train"), "trains", path, tr.key("train"))
        train = load_train(files[tr.key("train")], extreme=s.extreme)
        track = tr.text("track", default=names[0])
        if track not in names:
            raise InputError(path, tr.key("track"), f"no track named {show(track)} (tracks: {show(', '.join(names))[1:-1]}): its wheels are on no track")
        direction = tr.choice("direction", ("forward", "reverse"), default="forward")
        d = 1 if direction == "forward" else -1
        irr = tracks[names.index(track)].irregularity
        start = tr.q("start", "length", default=default_start(irr, d, (x0, x1)))
        check_start(irr, start, d, (x0, x1), tr.where("start"))
        tr.done()
        traffic.append(TrafficSpec(train, track, start, d, tr.data.get("start")))
    if not traffic:
        raise InputError(path, "trains", "at least one train is needed")
    return traffic


def _speeds(s, speeds):
    """The speeds (m/s) and their labels: from the command line, a list, or a {from, to, step} range."""
    path = s.file
    if speeds is not None:
        speed_values = [quantity(v, "speed", ("--speed", "speed"), positive=True, extreme=s.extreme) for v in speeds]
        s.raw("speeds", None)
        return speed_values, [str(v) for v in speeds]
    raw = s.raw("speeds")
    if isinstance(raw, dict):
        rs = s.child(raw, "speeds")
        lo, hi, st = rs.q("from", "speed", positive=True), rs.q("to", "speed", positive=True), rs.q("step", "speed", positive=True)
        unit = check_unit(rs.text("unit", default="m/s"), "speed", rs.where("unit"))
        rs.done()
        if hi < lo:
            raise InputError(path, "speeds.to", "must not be below speeds.from")
        if (hi - lo) / st + 1 > MAX_SPEEDS:
            raise InputError(path, "speeds.step", f"the range would have {(hi - lo) / st + 1:.0f} speeds, above the limit of {MAX_SPEEDS}")
        import numpy as np
        speed_values = list(np.arange(lo, hi + st * 1e-6, st))
        from .units import to_unit
        return speed_values, [f"{to_unit(v, 'speed', unit):g} {unit}" for v in speed_values]
    if not isinstance(raw, list) or not raw:
        raise InputError(path, "speeds", "expected a non-empty list of speeds or {from, to, step}")
    return s.qlist("speeds", "speed", positive=True), [str(v) for v in raw]


INITIAL_BOUNCE = (0.0, 0.25)   # m: plausible |bounce| of a vehicle on entry (springs travel a few inches)


def _initial_conditions(s):
    ics = []
    for ic in s.items("initial_conditions", default=None):
        conv = ic.choice("convention", tuple(IC_CONVENTIONS), default="bridge_sim")
        sb, sp, sr = IC_CONVENTIONS[conv]
        ics.append(InitialCondition(ic.text("name"), sb * ic.q("bounce", "length", default=0.0, within=INITIAL_BOUNCE),
                                    sp * ic.q("pitch", "angle", default=0.0), sr * ic.q("roll", "angle", default=0.0),
                                    conv))
        ic.done()
        if [c.name for c in ics].count(ics[-1].name) > 1:
            raise InputError(s.file, ic.key("name"), f"initial condition name {show(ics[-1].name)} is used twice")
    return ics or [InitialCondition("none")]


def _damping(s):
    ds = s.sub("damping", default={})
    damping = DampingSpec(ds.choice("model", ("none", "proportional", "rayleigh"), default="none"))
    if damping.model != "none":
        damping.ratio = ds.number("ratio")
        if not 0 <= damping.ratio < 1:
            raise InputError(s.file, ds.key("ratio"), f"a damping ratio between 0 and 1 is expected, got {damping.ratio}")
    if damping.model == "rayleigh":
        damping.frequencies = tuple(ds.qlist("frequencies", "frequency", positive=True))
        if len(damping.frequencies) != 2 or damping.frequencies[0] == damping.frequencies[1]:
            raise InputError(s.file, ds.key("frequencies"), "Rayleigh damping needs two different frequencies")
    ds.done()
    return damping


def _solver(ss):
    solver = SolverSpec(coupling=ss.choice("coupling", ("partitioned", "monolithic"), default="partitioned"),
                        integrator=ss.choice("integrator", ("newmark", "central_difference"), default="newmark"),
                        condense=ss.choice("condense", ("none", "vertical", "vertical_irs", "vertical_modal"), default="none"),
                        modes_kept=ss.number("modes_kept", default=None, positive=True, integer=True, maximum=100_000),
                        max_frequency=ss.q("max_frequency", "frequency", default=50.0, positive=True),
                        extra_time=ss.q("extra_time", "time", default=0.0, nonnegative=True),
                        steps_per_mode=ss.number("steps_per_mode", default=20, positive=True, integer=True, maximum=10_000),
                        allow_extreme=ss.extreme)
    dt = ss.raw("dt", "auto")
    if dt != "auto":
        solver.dt = ss.q("dt", "time", positive=True)
    solver.coupler_ramp = ss.q("coupler_ramp", "length", default=COUPLER_RAMP, nonnegative=True)
    ss.done()
    return solver


def _outputs(s):
    os_ = s.sub("outputs", default={})
    outputs = OutputSpec()
    for k in ("members", "joints"):
        v = os_.raw(k, "all")
        if v not in ("all", "report") and not isinstance(v, list):
            raise InputError(s.file, os_.key(k), "expected 'all', 'report' or a list of ids")
        setattr(outputs, k, v if isinstance(v, str) else [str(x) for x in v])
    outputs.history = os_.flag("history", True)
    outputs.history_format = os_.choice("history_format", ("npz", "csv"), default="npz")
    outputs.vehicle_history = os_.flag("vehicle_history", True)
    us = os_.sub("units", default={})
    units = dict(DEFAULT_UNITS)
    for k in list(us.data):
        if k not in UNIT_DIMENSIONS:
            raise InputError(s.file, us.key(k), f"unknown key (known here: {', '.join(UNIT_DIMENSIONS)})")
        units[k] = check_unit(us.text(k), UNIT_DIMENSIONS[k], us.where(k))
    outputs.units = units
    os_.done()
    return outputs
