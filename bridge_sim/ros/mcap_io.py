"""MCAP recordings of ROS 2 messages, in the layout rosbag2 (Jazzy) writes and reads.

Writing (:class:`McapWriter`):
* profile ``ros2``; one schema per message type, encoding ``ros2msg``, whose data is the full
  text of the .msg and of every type it depends on, joined exactly as rosbag2's
  LocalMessageDefinitionSource does (``\\n`` + 80 ``=`` + ``\\nMSG: pkg/Type\\n`` + text);
* message encoding ``cdr`` (rclpy.serialization.serialize_message, cut to the length a DDS
  subscriber receives, see :func:`serialize`);
* channel metadata ``offered_qos_profiles`` (YAML, metadata version 9: policy names as strings,
  the text yaml-cpp's Dump gives) and ``topic_type_hash`` (REP-2011 ``RIHS01_...``);
* log time = simulated time (the message's header stamp, or the /clock value), in ns;
* chunked (uncompressed, as rosbag2's default) with chunk and message indexes, plus a
  ``rosbag2`` metadata record (``serialized_metadata``) as rosbag2 writes at open and close;
* for a bag directory, ``<dir>/<dir name>_0.mcap`` and ``metadata.yaml`` (version 9).

Crash behaviour: a chunk is written to the file (one ``write`` to the OS) when it is finished;
:meth:`McapWriter.end_step` finishes it every ``flush_every`` steps, so a process killed at any
point leaves every step before the last finished chunk as complete records on disk. Only
:meth:`McapWriter.close` writes the summary, the footer and metadata.yaml; :func:`recover` turns a
file left without them into a finished one (like ``mcap recover`` / ``ros2 bag reindex``), and
:class:`BagReader` reads either.
"""
from __future__ import annotations

import functools
import importlib
import json
import os
import re
import struct
import threading
import time
import zlib
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

SEPARATOR = "=" * 80 + "\n"
ROS_DISTRO = "jazzy"
METADATA_VERSION = 9            # rosbag2_storage BagMetadata::version in Jazzy
MCAP_MAGIC = b"\x89MCAP0\r\n"
INFINITE_NS = 2 ** 63 - 1       # RMW_DURATION_INFINITE

# ---------------------------------------------------------------- message types and definitions
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string"}
# rosbag2 local_message_definition_source.cpp: MSG_FIELD_TYPE_REGEX and PACKAGE_TYPENAME_REGEX
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_TYPE_NAME = re.compile(r"^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$")


def type_name(msg_type):
    """'pkg/msg/Type' of a message class, instance or name ('pkg/Type' is accepted)."""
    if isinstance(msg_type, str):
        m = _TYPE_NAME.match(msg_type)
        if not m:
            raise ValueError(f"not a message type name: {msg_type!r}")
        return f"{m.group(1)}/msg/{m.group(2)}"
    cls = msg_type if isinstance(msg_type, type) else type(msg_type)
    pkg = cls.__module__.split(".")[0]
    return f"{pkg}/msg/{cls.__name__}"


@functools.lru_cache(maxsize=None)
def message_class(name):
    """The Python class of 'pkg/msg/Type'."""
    pkg, _, typ = type_name(name).split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), typ)
    except (ImportError, AttributeError):
        raise LookupError(f"message type {name!r} is not installed (no Python module {pkg}.msg.{typ})") from None


def share_directory(package):
    """share/<package> of an installed ROS package: under the prefix its Python module is installed
    in (<prefix>/lib/pythonX.Y/site-packages/<package>), else AMENT_PREFIX_PATH, else sys.prefix."""
    from ..config import install_prefixes
    try:
        module_dir = Path(importlib.import_module(package).__file__).resolve().parent
    except (ImportError, TypeError):
        module_dir = Path("/")                 # no module: only the environment's prefixes
    prefixes = install_prefixes(module_dir)
    for prefix in prefixes:
        d = Path(prefix) / "share" / package
        if d.is_dir():
            return d
    raise LookupError(f"no share directory for ROS package {package!r} (searched {prefixes})")


def _msg_file(name, ext):
    pkg, _, typ = type_name(name).split("/")
    path = share_directory(pkg) / "msg" / f"{typ}{ext}"
    if not path.is_file():
        raise LookupError(f"no {ext} file for {name!r} at {path}")
    return path


def _dependencies(text, package):
    deps = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)                      # std::set order


def message_definition(name):
    """Full ros2msg text of a type with its dependencies, as rosbag2 stores it in the schema."""
    seen = set()

    def append(dep_name, depth):
        if depth <= 0:
            raise RecursionError(f"message definition of {name!r} nests too deeply")
        m = _TYPE_NAME.match(dep_name)
        if not m:
            raise ValueError(f"type {dep_name!r} in the definition of {name!r} not understood")
        text = _msg_file(dep_name, ".msg").read_text()
        out = text
        for dep in _dependencies(text, m.group(1)):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + SEPARATOR + f"MSG: {dep}\n" + append(dep, depth - 1)
        return out

    return append(type_name(name), 50)


def type_hash(name):
    """REP-2011 type description hash ('RIHS01_...') from the .json rosidl installs; '' if none."""
    full = type_name(name)
    try:
        data = json.loads(_msg_file(full, ".json").read_text())
    except (LookupError, ValueError):
        return ""
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == full:
            return entry.get("hash_string", "")
    return ""


@functools.lru_cache(maxsize=None)
def _first_field_is_stamp(cls):
    fields = list(cls.get_fields_and_field_types().values())
    return bool(fields) and fields[0] in ("std_msgs/Header", "builtin_interfaces/Time")


def stamp_ns(msg):
    """Simulated time of a message in ns: header.stamp, or the value of a Clock; None if it has none."""
    if hasattr(msg, "header") and hasattr(msg.header, "stamp"):
        s = msg.header.stamp
    elif hasattr(msg, "clock") and hasattr(msg.clock, "nanosec"):
        s = msg.clock
    else:
        return None
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def stamp_ns_cdr(data, cls):
    """The same from serialized CDR, for types whose first field is a Header or a Time (the stamp is
    the first 8 bytes after the 4-byte encapsulation header); None otherwise."""
    if len(data) < 12 or not _first_field_is_stamp(cls):
        return None
    sec, nsec = struct.unpack("<iI" if data[1] & 1 else ">iI", bytes(data[4:12]))
    return sec * 1_000_000_000 + nsec


# ---------------------------------------------------------------- CDR of exactly the wire length
_BASIC_SIZE = {"boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "uint16": 2, "int16": 2,
               "wchar": 2, "uint32": 4, "int32": 4, "float": 4, "uint64": 8, "int64": 8, "double": 8,
               "long double": 16}
_FIXED, _STRING, _PRIM_SEQ, _STRUCT_SEQ = range(4)
_U32 = {True: struct.Struct("<I").unpack_from, False: struct.Struct(">I").unpack_from}


def _ops(slot, out):
    """Append the layout operations of one IDL type (XCDR1 as Fast DDS writes it: each primitive
    aligned to its size, at most 8, relative to the end of the encapsulation header)."""
    from rosidl_parser import definition as d
    if isinstance(slot, d.BasicType):
        n = _BASIC_SIZE[slot.typename]
        out.append((_FIXED, min(n, 8), n))
    elif isinstance(slot, d.AbstractString) and not isinstance(slot, d.AbstractWString):
        out.append((_STRING,))
    elif isinstance(slot, d.Array):
        et = slot.value_type
        if isinstance(et, d.BasicType):
            n = _BASIC_SIZE[et.typename]
            out.append((_FIXED, min(n, 8), n * slot.size))
        else:
            for _ in range(slot.size):
                _ops(et, out)
    elif isinstance(slot, d.AbstractSequence):
        et = slot.value_type
        if isinstance(et, d.BasicType):
            n = _BASIC_SIZE[et.typename]
            out.append((_PRIM_SEQ, min(n, 8), n))
        else:
            sub = []
            _ops(et, sub)
            out.append((_STRUCT_SEQ, tuple(sub)))
    elif isinstance(slot, d.NamespacedType):
        out.extend(_plan(message_class("/".join(list(slot.namespaces) + [slot.name]))))
    else:
        raise NotImplementedError(f"CDR layout of {type(slot).__name__}")


@functools.lru_cache(maxsize=None)
def _plan(cls):
    out = []
    for slot in cls.SLOT_TYPES:
        _ops(slot, out)
    return tuple(out)


def _walk(ops, data, pos, u32):
    for op in ops:
        kind = op[0]
        if kind == _FIXED:
            pos += (-pos) % op[1] + op[2]
        elif kind == _STRING:                      # uint32 length (with the NUL), then the bytes
            pos += (-pos) % 4
            pos += 4 + u32(data, pos)[0]
        elif kind == _PRIM_SEQ:                    # uint32 count, then the elements, aligned if any
            pos += (-pos) % 4
            count = u32(data, pos)[0]
            pos += 4
            if count:
                pos += (-pos) % op[1] + op[2] * count
        else:
            pos += (-pos) % 4
            count = u32(data, pos)[0]
            pos += 4
            for _ in range(count):
                pos = _walk(op[1], data, pos, u32)
    return pos


def cdr_length(data, cls):
    """Length of the CDR message of type ``cls`` at the start of ``data`` (encapsulation header
    included), read from its own string and sequence lengths; None if it cannot be read."""
    try:
        n = 4 + _walk(_plan(cls), memoryview(data)[4:], 0, _U32[bool(data[1] & 1)])
    except (struct.error, IndexError, NotImplementedError, LookupError):
        return None
    return n if n <= len(data) else None


def trim(data, cls):
    """CDR bytes cut to the message's own length (see :func:`serialize`); unchanged if unknown."""
    n = cdr_length(data, cls)
    return bytes(data[:n]) if n is not None and n < len(data) else bytes(data)


def serialize(msg):
    """CDR bytes of a message: rclpy.serialization.serialize_message, cut to the serialized length.

    rmw_fastrtps' rmw_serialize reports its size *estimate* as the buffer length, so rclpy returns
    the message followed by up to a few dozen uninitialised bytes; a DDS subscriber receives (and
    rosbag2 records) only the message. Readers that check the length (rosbags) reject the rest."""
    from rclpy.serialization import serialize_message
    return trim(serialize_message(msg), type(msg))


# ---------------------------------------------------------------- QoS profiles as rosbag2 writes them
_QOS_KEYS = ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
             "liveliness_lease_duration", "avoid_ros_namespace_conventions")
_POLICIES = {  # rmw enum values (metadata version <= 8 stores these integers)
    "history": ["system_default", "keep_last", "keep_all", "unknown"],
    "reliability": ["system_default", "reliable", "best_effort", "unknown", "best_available"],
    "durability": ["system_default", "transient_local", "volatile", "unknown", "best_available"],
    "liveliness": ["system_default", "automatic", None, "manual_by_topic", "unknown", "best_available"],
}


def _duration(ns):
    return {"sec": int(ns) // 1_000_000_000, "nsec": int(ns) % 1_000_000_000}


def qos_dict(profile):
    """A QoS profile (rclpy QoSProfile or a dict in rosbag2 form) as rosbag2's v9 mapping."""
    if isinstance(profile, dict):
        return normalize_qos(profile)
    out = {}
    for key in ("history", "reliability", "durability", "liveliness"):
        v = getattr(profile, key)
        out[key] = _POLICIES[key][int(v)]
    out["depth"] = int(profile.depth)
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        out[key] = _duration(getattr(profile, key).nanoseconds)
    out["avoid_ros_namespace_conventions"] = bool(profile.avoid_ros_namespace_conventions)
    return {k: out[k] for k in _QOS_KEYS}


def normalize_qos(d):
    """A profile mapping of metadata version 8 (integers) or 9 (names) as a version-9 mapping."""
    out = {}
    for key in _QOS_KEYS:
        v = d[key]
        if key in _POLICIES:
            if isinstance(v, int) and not isinstance(v, bool):
                v = _POLICIES[key][v] if 0 <= v < len(_POLICIES[key]) and _POLICIES[key][v] else "unknown"
            v = str(v).lower()
        elif key == "depth":
            v = int(v)
        elif key == "avoid_ros_namespace_conventions":
            v = bool(v)
        else:
            v = {"sec": int(v["sec"]), "nsec": int(v["nsec"])}
        out[key] = v
    return out


def _emit_profile(d, indent):
    pad = " " * indent
    lines = []
    for key in _QOS_KEYS:
        v = d[key]
        if isinstance(v, dict):
            lines.append(f"{pad}{key}:")
            lines += [f"{pad}  sec: {v['sec']}", f"{pad}  nsec: {v['nsec']}"]
        else:
            lines.append(f"{pad}{key}: {_scalar(v)}")
    return lines


def qos_yaml(profiles):
    """offered_qos_profiles text: what rosbag2_storage::serialize_rclcpp_qos_vector (YAML::Dump,
    version 9) gives, with no trailing newline."""
    lines = []
    for p in profiles:
        body = _emit_profile(qos_dict(p), 2)
        body[0] = "- " + body[0][2:]
        lines += body
    return "\n".join(lines) if lines else "[]"


def parse_qos(text):
    """offered_qos_profiles (YAML text or list, metadata version 8 or 9) -> list of v9 mappings."""
    import yaml
    if not text:
        return []
    items = yaml.safe_load(text) if isinstance(text, str) else text
    return [normalize_qos(x) for x in (items or [])]


def qos_profile(d, depth=None):
    """rclpy QoSProfile from a v9 mapping. Unknown history (what discovery reports) becomes keep-all."""
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    d = normalize_qos(d)

    def pol(enum, name, default):
        return enum[name.upper()] if name.upper() in enum.__members__ and name != "unknown" else default

    hist = pol(HistoryPolicy, d["history"], HistoryPolicy.KEEP_ALL)
    dep = depth if depth is not None else max(d["depth"], 1)
    kw = dict(history=hist, depth=dep,
              reliability=pol(ReliabilityPolicy, d["reliability"], ReliabilityPolicy.RELIABLE),
              durability=pol(DurabilityPolicy, d["durability"], DurabilityPolicy.VOLATILE),
              liveliness=pol(LivelinessPolicy, d["liveliness"], LivelinessPolicy.SYSTEM_DEFAULT),
              avoid_ros_namespace_conventions=d["avoid_ros_namespace_conventions"])
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        ns = d[key]["sec"] * 1_000_000_000 + d[key]["nsec"]
        if 0 < ns < INFINITE_NS:     # infinite and unspecified both mean "no constraint"
            kw[key] = Duration(nanoseconds=ns)
    return QoSProfile(**kw)


# ---------------------------------------------------------------- YAML as yaml-cpp emits it
_PLAIN = re.compile(r"^[A-Za-z0-9_/.][A-Za-z0-9_/.\-]*$")


def _scalar(v):
    import yaml
    if v is None:
        return "~"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    s = str(v)
    if s and _PLAIN.match(s) and yaml.safe_load(s) == s:
        return s
    return json.dumps(s)


def _emit(value, indent=0):
    """Block YAML: maps 'key: value', sequences indented two under their key ('- item')."""
    pad = " " * indent
    lines = []
    for key, v in value.items():
        if isinstance(v, dict) and v:
            lines.append(f"{pad}{key}:")
            lines += _emit(v, indent + 2)
        elif isinstance(v, list):
            if not v:
                lines.append(f"{pad}{key}:\n{pad}  []")
                continue
            lines.append(f"{pad}{key}:")
            for item in v:
                if isinstance(item, dict):
                    sub = _emit(item, indent + 4)
                    sub[0] = f"{pad}  - " + sub[0][indent + 4:]
                    lines += sub
                else:
                    lines.append(f"{pad}  - {_scalar(item)}")
        elif isinstance(v, dict):
            lines.append(f"{pad}{key}: ~" if key == "custom_data" else f"{pad}{key}: {{}}")
        else:
            lines.append(f"{pad}{key}: {_scalar(v)}")
    return lines


@dataclass
class TopicInfo:
    name: str
    type: str
    qos_profiles: list            # v9 mappings
    type_hash: str = ""
    message_count: int = 0
    definition: str = ""
    channel_id: int = 0
    qos_text: str = ""            # the offered_qos_profiles text as stored


def bag_metadata(topics, files, ros_distro=ROS_DISTRO, custom_data=None):
    """BagMetadata mapping (version 9) for topics {name: TopicInfo} and files [(path, start, end, count)]."""
    counts = sum(f[3] for f in files)
    starts = [f[1] for f in files if f[3]]
    ends = [f[2] for f in files if f[3]]
    start = min(starts) if starts else INFINITE_NS
    duration = (max(ends) - start) if starts else 0
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": counts,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                "offered_qos_profiles": [qos_dict(q) for q in t.qos_profiles],
                                "type_description_hash": t.type_hash},
             "message_count": t.message_count}
            for t in topics.values()],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f[0] for f in files],
        "files": [{"path": f[0], "starting_time": {"nanoseconds_since_epoch": f[1] if f[3] else INFINITE_NS},
                   "duration": {"nanoseconds": (f[2] - f[1]) if f[3] else 0}, "message_count": f[3]}
                  for f in files],
        "custom_data": dict(custom_data or {}),
        "ros_distro": ros_distro,
    }


def dump_metadata(meta, top_key=True):
    """metadata.yaml text (top_key) or the MCAP 'serialized_metadata' text of a BagMetadata mapping."""
    body = _emit(meta, 2 if top_key else 0)
    text = "\n".join((["rosbag2_bagfile_information:"] if top_key else []) + body)
    return text + ("\n" if top_key else "")


def _bag_paths(output):
    """(mcap file, bag directory or None) for an output path: '*.mcap' is a single file."""
    p = Path(output)
    if p.suffix == ".mcap":
        return p, None
    return p / f"{p.name}_0.mcap", p


# ---------------------------------------------------------------- writer
class McapWriter:
    """Writes ROS 2 messages to an MCAP file or a rosbag2 bag directory (see the module docstring).

    ``flush_every``: steps per chunk (:meth:`end_step` finishes the chunk and hands it to the OS);
    ``chunk_size``: bytes after which a chunk is finished anyway; ``fsync``: also fsync each chunk
    (survives power loss, not only a process crash); ``trim``: cut serialized input to the CDR
    message's own length (publishers that send rclpy.serialize_message output carry junk bytes).
    """

    def __init__(self, output, chunk_size=1 << 20, flush_every=1, fsync=False, overwrite=False,
                 ros_distro=ROS_DISTRO, custom_data=None, library=None, trim=True):
        from mcap.writer import CompressionType, Writer
        self.path, self.bag_dir = _bag_paths(output)
        if self.bag_dir is not None:
            if self.bag_dir.exists() and any(self.bag_dir.iterdir()) and not overwrite:
                raise FileExistsError(f"bag directory {self.bag_dir} exists and is not empty")
            self.bag_dir.mkdir(parents=True, exist_ok=True)
            stale = self.bag_dir / "metadata.yaml"
            if stale.exists():
                stale.unlink()
        else:
            if self.path.exists() and not overwrite:
                raise FileExistsError(f"{self.path} exists")
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self.flush_every = max(int(flush_every), 1)
        self.trim = trim
        self.fsync = fsync
        self.ros_distro, self.custom_data = ros_distro, dict(custom_data or {})
        self._file = open(self.path, "wb")
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.NONE)
        self._mcap.start(profile="ros2", library=library or _library())
        self._lock = threading.RLock()
        self.topics = {}                          # name -> TopicInfo
        self._schemas = {}                        # type -> schema id
        self._classes = {}
        self._steps = 0
        self._pending = 0
        self._start = None
        self._end = None
        self.count = 0
        self.closed = False
        # rosbag2 writes its metadata record at open, and again (complete) at close
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": dump_metadata(self._metadata(), top_key=False)})

    # -- topics
    def add_topic(self, name, msg_type, qos_profiles=None, type_hash_=None, definition=None, qos_text=None):
        """Register a topic (a channel) once; returns its TopicInfo. ``qos_profiles``: the offered
        profiles (rclpy QoSProfile or mappings); ``qos_text`` stores a given offered_qos_profiles text
        verbatim (used by :func:`recover`)."""
        with self._lock:
            if name in self.topics:
                return self.topics[name]
            tname = type_name(msg_type)
            if tname not in self._schemas:
                text = definition if definition is not None else message_definition(tname)
                self._schemas[tname] = self._mcap.register_schema(tname, "ros2msg", text.encode())
            else:
                text = None
            profiles = [qos_dict(q) for q in (qos_profiles or [])]
            if qos_text is None:
                qos_text = qos_yaml(profiles) if profiles else ""
            elif not profiles:
                profiles = parse_qos(qos_text)
            thash = type_hash(tname) if type_hash_ is None else type_hash_
            cid = self._mcap.register_channel(name, "cdr", self._schemas[tname],
                                              {"offered_qos_profiles": qos_text, "topic_type_hash": thash})
            info = TopicInfo(name, tname, profiles, thash, 0, text or "", cid, qos_text)
            self.topics[name] = info
            if not isinstance(msg_type, str):
                self._classes[name] = msg_type if isinstance(msg_type, type) else type(msg_type)
            return info

    # -- messages
    def write(self, topic, msg, log_time=None, publish_time=None):
        """Write one message (a ROS message, or its CDR bytes). ``log_time`` (ns) defaults to the
        message's stamp (simulated time); ``publish_time`` to the log time."""
        with self._lock:
            if self.closed:
                raise ValueError(f"{self.path} is closed")
            if topic not in self.topics:
                if isinstance(msg, (bytes, bytearray, memoryview)):
                    raise KeyError(f"topic {topic!r} not registered (add_topic first for serialized data)")
                self.add_topic(topic, type(msg))
            if isinstance(msg, (bytes, bytearray, memoryview)):
                cls = self._classes.get(topic)
                if cls is None and (self.trim or log_time is None):
                    cls = self._classes[topic] = message_class(self.topics[topic].type)
                data = trim(msg, cls) if self.trim else bytes(msg)
                if log_time is None:
                    log_time = stamp_ns_cdr(data, cls)
            else:
                data = serialize(msg)
                if log_time is None:
                    log_time = stamp_ns(msg)
            if log_time is None:
                raise ValueError(f"message on {topic!r} has no stamp; give log_time")
            log_time = int(log_time)
            publish_time = log_time if publish_time is None else int(publish_time)
            info = self.topics[topic]
            self._mcap.add_message(info.channel_id, log_time, data, publish_time, info.message_count)
            info.message_count += 1
            self.count += 1
            self._pending += 1
            self._start = log_time if self._start is None else min(self._start, log_time)
            self._end = log_time if self._end is None else max(self._end, log_time)

    def end_step(self):
        """Mark the end of a step; every ``flush_every`` steps the chunk is finished and written."""
        with self._lock:
            self._steps += 1
            if self._steps % self.flush_every == 0:
                self.flush()

    def flush(self):
        """Finish the chunk in progress and hand it to the OS (and fsync if asked)."""
        with self._lock:
            if self.closed or not self._pending:
                return
            self._mcap.flush()
            self._pending = 0
            if self.fsync:
                os.fsync(self._file.fileno())

    @property
    def pending(self):
        return self._pending

    # -- close
    def _metadata(self):
        rel = self.path.name
        files = [(rel, self._start or 0, self._end or 0, self.count)]
        return bag_metadata(self.topics, files, self.ros_distro, self.custom_data)

    def close(self):
        """Write the last chunk, the summary and footer, and metadata.yaml for a bag directory."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
            meta = self._metadata()
            self._mcap.add_metadata("rosbag2", {"serialized_metadata": dump_metadata(meta, top_key=False)})
            self._mcap.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            if self.bag_dir is not None:
                tmp = self.bag_dir / ".metadata.yaml.tmp"
                tmp.write_text(dump_metadata(meta))
                os.replace(tmp, self.bag_dir / "metadata.yaml")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _library():
    try:
        from importlib.metadata import version
        return f"bridge_sim mcap_io (mcap-python {version('mcap')})"
    except Exception:
        return "bridge_sim mcap_io"


# ---------------------------------------------------------------- reading
@dataclass
class Record:
    topic: str
    log_time: int            # ns
    publish_time: int        # ns
    data: bytes              # CDR
    message: object = None   # deserialized (unless raw)


def _mcap_files(path):
    p = Path(path)
    if p.is_dir():
        meta = p / "metadata.yaml"
        if meta.is_file():
            import yaml
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            return [p / Path(f).name for f in info["relative_file_paths"]]
        files = sorted(p.glob("*.mcap"))
        if not files:
            raise FileNotFoundError(f"no .mcap file in {p}")
        return files
    return [p]


def is_finished(path):
    """True if an MCAP file ends with its footer and magic (it was closed)."""
    with open(path, "rb") as f:
        f.seek(0, 2)
        if f.tell() < 8 + 37:
            return False
        f.seek(-45, 2)
        tail = f.read()
    return tail[-8:] == MCAP_MAGIC and tail[8] == 0x02


def scan(path):
    """Read the complete records of an MCAP file that may be unfinished (a writer killed mid-run):
    returns (schemas {id: Schema}, channels {id: Channel}, messages [Message], metadata [Metadata]).

    Records are read in file order until the first one that is cut short or whose chunk CRC fails,
    so what is returned is exactly the chunks that were completely written."""
    from mcap.records import Channel, Chunk, Message, Metadata, Schema
    from mcap.data_stream import ReadDataStream
    from mcap.stream_reader import breakup_chunk
    schemas, channels, messages, metadata = {}, {}, [], []
    data = Path(path).read_bytes()
    if not data.startswith(MCAP_MAGIC):
        raise ValueError(f"{path}: not an MCAP file")
    pos = len(MCAP_MAGIC)

    def take(rec):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            messages.append(rec)
        elif isinstance(rec, Metadata):
            metadata.append(rec)

    readers = {0x03: Schema, 0x04: Channel, 0x05: Message, 0x06: Chunk, 0x0C: Metadata}
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        body_start = pos + 9
        if body_start + length > len(data) or op == 0x0F or op == 0x02:   # cut short / data end / footer
            break
        body = data[body_start:body_start + length]
        pos = body_start + length
        cls = readers.get(op)
        if cls is None:
            continue
        stream = ReadDataStream(BytesIO(body))
        rec = cls.read(stream, length) if cls is Message else cls.read(stream)
        if isinstance(rec, Chunk):
            if rec.uncompressed_crc and zlib.crc32(rec.data) != rec.uncompressed_crc:
                break
            try:
                for r in breakup_chunk(rec, validate_crc=True):
                    take(r)
            except Exception:
                break
        else:
            take(rec)
    return schemas, channels, messages, metadata


class BagReader:
    """Reads an MCAP file or a bag directory written by rosbag2 or by :class:`McapWriter`, finished
    or not (an unfinished file yields its complete chunks). ``topics`` maps names to TopicInfo."""

    def __init__(self, path):
        self.path = Path(path)
        self.files = _mcap_files(path)
        self.topics = {}
        self.finished = all(is_finished(f) for f in self.files)
        self._recs = []            # per file: (channels, messages or None)
        for f in self.files:
            schemas, channels, msgs = self._open(f)
            for ch in channels.values():
                sc = schemas.get(ch.schema_id)
                if ch.topic not in self.topics:
                    qtext = ch.metadata.get("offered_qos_profiles", "")
                    self.topics[ch.topic] = TopicInfo(
                        ch.topic, sc.name if sc else "", parse_qos(qtext),
                        ch.metadata.get("topic_type_hash", ""), 0, sc.data.decode() if sc else "", ch.id, qtext)
            self._recs.append((f, channels, msgs))
        for f, channels, msgs in self._recs:
            counts = self._counts(f, msgs)
            for cid, n in counts.items():
                if cid in channels:
                    self.topics[channels[cid].topic].message_count += n

    def _open(self, f):
        if is_finished(f):
            from mcap.reader import make_reader
            with open(f, "rb") as fh:
                summary = make_reader(fh).get_summary()
            if summary is not None:
                return summary.schemas, summary.channels, None
        schemas, channels, msgs, _ = scan(f)
        return schemas, channels, msgs

    def _counts(self, f, msgs):
        if msgs is None:
            from mcap.reader import make_reader
            with open(f, "rb") as fh:
                return dict(make_reader(fh).get_summary().statistics.channel_message_counts)
        out = {}
        for m in msgs:
            out[m.channel_id] = out.get(m.channel_id, 0) + 1
        return out

    def messages(self, topics=None, raw=False):
        """Records in log-time order (ties in file order); deserialized with rclpy unless raw."""
        want = None if topics is None else set(topics)
        classes = {}
        for f, channels, msgs in self._recs:
            if msgs is None:
                from mcap.reader import make_reader
                with open(f, "rb") as fh:
                    items = [(ch.topic, m) for _, ch, m in make_reader(fh).iter_messages(
                        topics=None if want is None else list(want), log_time_order=True)]
            else:
                items = sorted(((channels[m.channel_id].topic, m) for m in msgs if m.channel_id in channels),
                               key=lambda x: x[1].log_time)
            for topic, m in items:
                if want is not None and topic not in want:
                    continue
                rec = Record(topic, m.log_time, m.publish_time, bytes(m.data))
                if not raw:
                    from rclpy.serialization import deserialize_message
                    cls = classes.get(topic)
                    if cls is None:
                        cls = classes[topic] = message_class(self.topics[topic].type)
                    rec.message = deserialize_message(rec.data, cls)
                yield rec


def read_messages(path, topics=None, raw=False):
    """All records of a recording as a list (see :meth:`BagReader.messages`)."""
    return list(BagReader(path).messages(topics, raw))


def recover(path, output=None):
    """Rewrite an unfinished MCAP (a file, or the one of a bag directory) as a finished one, with its
    summary, indexes and, for a bag directory, metadata.yaml (like ``ros2 bag reindex``). Keeps every
    complete chunk; returns the number of messages kept. ``output`` defaults to the input itself."""
    src = _mcap_files(path)[0] if Path(path).is_dir() else Path(path)
    schemas, channels, messages, _ = scan(src)
    target = src.with_name("." + src.stem + ".recovering.mcap") if output is None else output
    w = McapWriter(target, overwrite=True, trim=False)     # the recorded bytes, as they are
    for cid, ch in sorted(channels.items()):
        sc = schemas.get(ch.schema_id)
        w.add_topic(ch.topic, sc.name, definition=sc.data.decode(),
                    qos_text=ch.metadata.get("offered_qos_profiles", ""),
                    type_hash_=ch.metadata.get("topic_type_hash", ""))
    for m in messages:
        ch = channels.get(m.channel_id)
        if ch is not None:
            w.write(ch.topic, m.data, m.log_time, m.publish_time)
    w.close()
    if output is None:
        os.replace(target, src)
        if Path(path).is_dir():
            meta = w._metadata()
            meta["relative_file_paths"] = [src.name]
            meta["files"][0]["path"] = src.name
            (Path(path) / "metadata.yaml").write_text(dump_metadata(meta))
    return len(messages)


def wait_until(predicate, timeout, period=0.01):
    """Poll ``predicate`` until true or ``timeout`` (wall s) has passed; returns its last value."""
    end = time.monotonic() + timeout
    while True:
        v = predicate()
        if v or time.monotonic() >= end:
            return v
        time.sleep(period)
