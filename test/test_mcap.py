"""MCAP recordings (bridge_sim/ros/mcap_io.py, recorder_node.py) read back by independent readers.

Independent references: the pure-Python ``rosbags`` reader (it parses the schemas' ros2msg text and
the CDR itself, and reads bag directories through metadata.yaml), the ``mcap`` reader with the
``mcap_ros2`` decoder (its own msg parser), a DDS subscriber (the bytes on the wire), and the
rosbag2 Jazzy source for the formats (definition concatenation, QoS YAML, metadata version 9).

Crash guarantee checked here: every step whose ``end_step()`` (recorder: whose BridgeResponse)
was processed before a SIGKILL is in complete chunks on disk; BagReader reads them from the
unfinished file and ``recover()`` turns it into a finished file that rosbags reads.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim.ros.launcher import DomainLease
from bridge_sim.ros import mcap_io, topics

REPO = Path(__file__).resolve().parents[1]
LEASE = DomainLease()                              # a DDS domain no concurrent run uses (flock)
DOMAIN = LEASE.domain_id
DT = 0.37                                          # s per step: stamps cross whole seconds
N_STEPS = 6
SEP = "=" * 80 + "\n"


def ros_env():
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def stamp(header_or_time, k):
    ns = int(round(k * DT * 1e9))
    t = getattr(header_or_time, "stamp", header_or_time)
    t.sec, t.nanosec = divmod(ns, 1_000_000_000)
    return ns


# ---------------------------------------------------------------- sample messages of every type
def sample_messages():
    """[(topic, message, log time ns)] of every bridge_sim type + /clock + diagnostics, N_STEPS steps."""
    from bridge_sim_msgs.msg import (BridgeModel, BridgeResponse, ImpactEnvelope, VehicleState,
                                     WheelContactForces, WheelKinematics)
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rosgraph_msgs.msg import Clock
    rng = np.random.default_rng(7)
    f = lambda n: rng.normal(size=n) * 10.0 ** rng.integers(-6, 6)  # noqa: E731
    out = []
    m = BridgeModel(name="Test Warren (4 panels)", step=0, dt=DT, n_steps=N_STEPS - 1)
    stamp(m.header, 0)
    m.header.frame_id = "bridge"
    m.joint_ids, m.joint_planes = ["1", "2", "F1", "F2"], ["near", "near", "far", "far"]
    m.joint_x, m.joint_y = f(4).tolist(), f(4).tolist()
    m.member_ids, m.member_kinds = ["1", "16"], ["bottom_chord", "bottom_chord"]
    m.member_planes, m.member_start, m.member_end = ["near", "far"], ["1", "F1"], ["2", "F2"]
    m.member_area = [0.0129, 0.0129]
    m.vehicle_ids, m.wheel_counts = ["car_1", "car_2"], [4, 4]
    out.append(("/bridge_model", m, 0))
    for k in range(N_STEPS):
        c = Clock()
        t = stamp(c.clock, k)
        out.append(("/clock", c, t))
        r = BridgeResponse(step=k)
        stamp(r.header, k)
        r.joint_deflection, r.joint_displacement_x = f(4).tolist(), f(4).tolist()
        r.member_force, r.member_stress = f(2).tolist(), f(2).tolist()
        out.append(("/bridge_response", r, t))
        w = WheelKinematics(step=k, vehicle_ids=["car_1", "car_2"], wheel_counts=[4, 4])
        stamp(w.header, k)
        w.position, w.displacement, w.velocity, w.acceleration = (f(8).tolist() for _ in range(4))
        out.append(("/wheel_kinematics", w, t))
        for v in range(2):
            cf = WheelContactForces(step=k, vehicle_id=f"car_{v + 1}", vehicle_index=v, tensile_count=k * v)
            stamp(cf.header, k)
            cf.force = f(4).tolist()
            out.append(("/contact_forces", cf, t))
            vs = VehicleState(step=k, vehicle_id=f"car_{v + 1}")
            stamp(vs.header, k)
            vs.displacement, vs.velocity, vs.acceleration = f(3).tolist(), f(3).tolist(), f(3).tolist()
            vs.contact_force, vs.wheel_position = f(4).tolist(), f(4).tolist()
            out.append(("/vehicle_state", vs, t))
        e = ImpactEnvelope(step=k)
        stamp(e.header, k)
        for name in ImpactEnvelope.get_fields_and_field_types():
            if name.startswith(("member_", "joint_")):
                vals = f(2 if name.startswith("member_") else 4)
                if "impact" in name:
                    vals[0] = math.nan                       # undefined impacts travel as NaN
                setattr(e, name, vals.tolist())
        out.append(("/impact_envelope", e, t))
        d = DiagnosticArray()
        stamp(d.header, k)
        d.status = [DiagnosticStatus(level=DiagnosticStatus.WARN if k % 2 else DiagnosticStatus.OK,
                                     name=f"bridge_sim: impact: member {k}", message="impact 0.31 ≥ 0.9·limit",
                                     hardware_id="/monitor",
                                     values=[KeyValue(key="impact", value=repr(0.31 + k)),
                                             KeyValue(key="step", value=str(k))]) for _ in range(k % 3)]
        out.append(("/diagnostics", d, t))
    return out


def qos_of(topic):
    return {"/bridge_model": topics.latched_qos(), "/clock": topics.clock_qos(),
            "/diagnostics": topics.diagnostics_qos()}.get(topic, topics.lockstep_qos())


def write_samples(output, **kw):
    msgs = sample_messages()
    with mcap_io.McapWriter(output, **kw) as w:
        for topic, msg, _ in msgs:
            if topic not in w.topics:
                w.add_topic(topic, type(msg), [qos_of(topic)])
            w.write(topic, msg)
            if topic == "/diagnostics":
                w.end_step()
    return w, msgs


def same(a, b, path="msg"):
    """Field-by-field equality of a ROS message with any object that has the same field names
    (rosbags, mcap_ros2 or rclpy messages). NaN equals NaN."""
    if hasattr(a, "get_fields_and_field_types"):
        for name in a.get_fields_and_field_types():
            same(getattr(a, name), getattr(b, name), f"{path}.{name}")
        return
    if isinstance(a, str):
        assert a == b, f"{path}: {a!r} != {b!r}"
        return
    a, b = (x[0] if isinstance(x, bytes) and len(x) == 1 else x for x in (a, b))    # ROS byte
    if isinstance(a, (list, tuple)) and a and hasattr(a[0], "get_fields_and_field_types"):
        assert len(a) == len(b), f"{path}: {len(a)} != {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
        return
    if isinstance(a, (list, tuple)) and (not a or isinstance(a[0], str)):
        assert list(a) == list(b), f"{path}: {a!r} != {b!r}"
        return
    x, y = np.asarray(a), np.asarray(b)
    assert x.shape == y.shape, f"{path}: shape {x.shape} != {y.shape}"
    assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f"{path}: {a!r} != {b!r}"


# ---------------------------------------------------------------- formats
def test_definition_text_is_rosbag2s_concatenation():
    """Depth-first, dependencies sorted, each after '\\n' + 80 '=' + '\\nMSG: pkg/Type\\n' (rosbag2
    LocalMessageDefinitionSource::get_full_text); each type once."""
    share = Path(sys.prefix) / "share"
    msg = lambda pkg, t: (share / pkg / "msg" / f"{t}.msg").read_text()  # noqa: E731
    expected = (msg("bridge_sim_msgs", "BridgeResponse")
                + "\n" + SEP + "MSG: std_msgs/Header\n" + msg("std_msgs", "Header")
                + "\n" + SEP + "MSG: builtin_interfaces/Time\n" + msg("builtin_interfaces", "Time"))
    assert mcap_io.message_definition("bridge_sim_msgs/msg/BridgeResponse") == expected
    # two nested levels and a relative type name (DiagnosticStatus[] -> diagnostic_msgs/DiagnosticStatus)
    expected = (msg("diagnostic_msgs", "DiagnosticArray")
                + "\n" + SEP + "MSG: diagnostic_msgs/DiagnosticStatus\n" + msg("diagnostic_msgs", "DiagnosticStatus")
                + "\n" + SEP + "MSG: diagnostic_msgs/KeyValue\n" + msg("diagnostic_msgs", "KeyValue")
                + "\n" + SEP + "MSG: std_msgs/Header\n" + msg("std_msgs", "Header")
                + "\n" + SEP + "MSG: builtin_interfaces/Time\n" + msg("builtin_interfaces", "Time"))
    assert mcap_io.message_definition("diagnostic_msgs/msg/DiagnosticArray") == expected


def test_qos_yaml_is_yaml_cpp_dump_of_version_9():
    text = mcap_io.qos_yaml([topics.latched_qos(), topics.lockstep_qos()])
    lines = text.split("\n")
    assert lines[:4] == ["- history: keep_last", "  depth: 1", "  reliability: reliable", "  durability: transient_local"]
    assert lines[4:7] == ["  deadline:", "    sec: 0", "    nsec: 0"]
    assert "- history: keep_all" in lines and not text.endswith("\n")
    parsed = yaml.safe_load(text)
    assert [p["durability"] for p in parsed] == ["transient_local", "volatile"]
    # version 8 (integers, as rosbag2 before Jazzy wrote) reads as the same profiles
    v8 = [{**p, "history": 1 if p["history"] == "keep_last" else 2, "reliability": 1,
           "durability": 1 if p["durability"] == "transient_local" else 2, "liveliness": 0} for p in parsed]
    assert mcap_io.parse_qos(yaml.safe_dump(v8)) == mcap_io.parse_qos(text)
    # an infinite duration is written as rmw prints RMW_DURATION_INFINITE
    from rclpy.duration import Infinite
    q = topics.lockstep_qos()
    q.deadline = Infinite
    assert mcap_io.qos_dict(q)["deadline"] == {"sec": 9223372036, "nsec": 854775807}


def test_cdr_is_the_wire_length():
    """rclpy's serialize_message returns rmw_fastrtps' size estimate (trailing junk bytes); the writer
    keeps what a DDS subscriber receives, which rosbags' length check then accepts."""
    import rclpy
    from rclpy.context import Context
    from rclpy.serialization import deserialize_message, serialize_message
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    node = rclpy.create_node("cdr_probe", context=ctx, start_parameter_services=False)
    try:
        from bridge_sim_msgs.msg import BridgeModel, BridgeResponse
        cases = {}
        for topic, msg, _ in sample_messages():
            cases.setdefault(type(msg).__name__, msg)
        cases["empty BridgeResponse"], cases["empty BridgeModel"] = BridgeResponse(), BridgeModel()
        got = {}
        pubs, subs = [], []
        for i, (key, msg) in enumerate(cases.items()):
            cls = type(msg)
            subs.append(node.create_subscription(cls, f"cdr_{i}", lambda d, k=key: got.setdefault(k, d), 10, raw=True))
            pubs.append((node.create_publisher(cls, f"cdr_{i}", 10), msg))
        assert mcap_io.wait_until(lambda: all(p.get_subscription_count() for p, _ in pubs), 10)
        for p, msg in pubs:
            p.publish(msg)
        end = time.monotonic() + 10
        while len(got) < len(cases) and time.monotonic() < end:
            _spin(node, ctx)
        assert set(got) == set(cases)
        for key, msg in cases.items():
            data = mcap_io.serialize(msg)
            assert len(data) == len(got[key]), key
            same(msg, deserialize_message(data, type(msg)))
        # the estimate is longer where empty float64[] fields sit (why serialize() cuts)
        for key in ("empty BridgeResponse", "empty BridgeModel"):
            assert len(serialize_message(cases[key])) > len(got[key]), key
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def _spin(node, ctx):
    from rclpy.executors import SingleThreadedExecutor
    ex = getattr(node, "_probe_executor", None)
    if ex is None:
        ex = node._probe_executor = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
    ex.spin_once(timeout_sec=0.1)


@pytest.mark.parametrize("layout", ["bag_dir", "file"])
def test_roundtrip_rosbags(tmp_path, layout):
    from rosbags.highlevel import AnyReader
    out = tmp_path / ("bag" if layout == "bag_dir" else "run.mcap")
    w, msgs = write_samples(out)
    expected = {}
    for topic, msg, t in msgs:
        expected.setdefault(topic, []).append((t, msg))
    with AnyReader([out]) as r:
        conns = {c.topic: c for c in r.connections}
        assert set(conns) == set(expected)
        for topic, c in conns.items():
            assert c.msgtype == mcap_io.type_name(type(expected[topic][0][1]))
            assert c.msgcount == len(expected[topic])
            if layout == "bag_dir":        # rosbags takes the hash from metadata.yaml (a lone file: not read)
                assert c.digest == mcap_io.type_hash(c.msgtype) and c.digest.startswith("RIHS01_")
            q = qos_of(topic)
            (offered,) = c.ext.offered_qos_profiles
            assert offered.reliability.name == "RELIABLE"
            assert offered.durability.name == ("TRANSIENT_LOCAL" if topic == "/bridge_model" else "VOLATILE")
            assert offered.history.name == q.history.name and offered.depth == q.depth
        seen = {t: [] for t in expected}
        for c, t, raw in r.messages():
            seen[c.topic].append((t, r.deserialize(raw, c.msgtype)))
    for topic, items in expected.items():
        assert [t for t, _ in seen[topic]] == [t for t, _ in items], topic     # log time = simulated time
        for (_, a), (_, b) in zip(items, seen[topic]):
            same(a, b, topic)


def test_roundtrip_mcap_ros2_and_summary(tmp_path):
    """The mcap reader: profile, encodings, channel metadata, statistics; mcap_ros2 decodes values."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    w, msgs = write_samples(tmp_path / "run.mcap")
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == len(msgs)
        # one chunk per end_step(): each holds exactly one step (the model rides with step 0)
        times = sorted((c.message_start_time, c.message_end_time) for c in summary.chunk_indexes)
        assert times == [(int(round(k * DT * 1e9)),) * 2 for k in range(N_STEPS)]
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert len(summary.schemas) == 8
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert set(ch.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            profiles = yaml.safe_load(ch.metadata["offered_qos_profiles"])
            assert set(profiles[0]) == {"history", "depth", "reliability", "durability", "deadline", "lifespan",
                                        "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"}
            assert ch.metadata["topic_type_hash"] == mcap_io.type_hash(summary.schemas[ch.schema_id].name)
        decoded = [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages(log_time_order=False)]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert [(t, lt) for t, lt, _ in decoded] == [(t, lt) for t, _, lt in msgs]
    for (_, _, d), (topic, msg, _) in zip(decoded, msgs):
        same(msg, d, topic)
    inner = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert inner["version"] == 9 and inner["message_count"] == len(msgs) and inner["ros_distro"] == "jazzy"


def test_bag_directory_metadata(tmp_path):
    from rosbags.rosbag2 import Reader
    w, msgs = write_samples(tmp_path / "bag")
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag_0.mcap"] and (tmp_path / "bag" / "bag_0.mcap").is_file()
    t_end = int(round((N_STEPS - 1) * DT * 1e9))
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 0 and meta["duration"]["nanoseconds"] == t_end
    counts = {x["topic_metadata"]["name"]: x["message_count"] for x in meta["topics_with_message_count"]}
    assert counts["/contact_forces"] == 2 * N_STEPS and counts["/bridge_model"] == 1
    for x in meta["topics_with_message_count"]:
        assert isinstance(x["topic_metadata"]["offered_qos_profiles"], list)     # v9: a YAML list, not text
    with Reader(tmp_path / "bag") as r:
        assert r.message_count == len(msgs)
        assert r.duration == t_end + 1 and r.start_time == 0          # rosbags counts end inclusive
        assert {c.topic: c.msgcount for c in r.connections} == counts
        assert r.ros_distro == "jazzy"


def test_bag_reader_and_existing_output(tmp_path):
    w, msgs = write_samples(tmp_path / "bag")
    recs = mcap_io.read_messages(tmp_path / "bag")
    # log-time order, ties in the order written
    assert [(r.log_time, r.topic) for r in recs] == sorted([(lt, t) for t, _, lt in msgs], key=lambda x: x[0])
    by_topic = {}
    for r in recs:
        by_topic.setdefault(r.topic, []).append(r.message)
    assert set(by_topic) == {t for t, _, _ in msgs}
    for topic in by_topic:
        want = [m for t, m, _ in msgs if t == topic]
        for a, b in zip(want, by_topic[topic]):
            same(a, b, topic)
    with pytest.raises(FileExistsError):
        mcap_io.McapWriter(tmp_path / "bag")


# ---------------------------------------------------------------- crashes
WRITER_SCRIPT = r"""
import sys, time
sys.path.insert(0, {test_dir!r})
import test_mcap as T
from bridge_sim.ros import mcap_io
msgs = T.sample_messages()
w = mcap_io.McapWriter({out!r})
for topic, msg, _ in msgs:
    w.add_topic(topic, type(msg), [T.qos_of(topic)]) if topic not in w.topics else None
w.write(*msgs[0][:2])                                  # the model, once
steps = [[m for m in msgs[1:] if m[2] == t] for t in sorted({{m[2] for m in msgs[1:]}})]
k = 0
while True:                                            # the sample steps over and over, step numbers growing
    for topic, msg, _ in steps[k % len(steps)]:
        if hasattr(msg, "step"):
            msg.step = k
        w.write(topic, msg, log_time=k * 1000)
    w.end_step()
    print("flushed", k, flush=True)
    k += 1
    time.sleep(0.002)
"""
PER_STEP = 9          # messages of one sample step: clock, response, kinematics, 2 x (forces, state), envelope, diagnostics


def test_sigkill_writer_keeps_every_flushed_step(tmp_path):
    """The writer process prints after each end_step(); SIGKILL after step N leaves steps 0..N
    (and possibly a few more) complete, the rest cut off cleanly."""
    out = tmp_path / "bag"
    N = 40
    proc = subprocess.Popen([sys.executable, "-c", WRITER_SCRIPT.format(test_dir=str(Path(__file__).parent), out=str(out))],
                            stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        for line in proc.stdout:
            if line.split() == ["flushed", str(N)]:
                break
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    mcap_file = out / "bag_0.mcap"
    assert not mcap_io.is_finished(mcap_file) and not (out / "metadata.yaml").exists()
    from rosbags.highlevel import AnyReader
    with pytest.raises(Exception):                 # rosbags needs the summary: the file is unfinished
        with AnyReader([mcap_file]):
            pass
    assert (len(sample_messages()) - 1) == PER_STEP * N_STEPS
    reader = mcap_io.BagReader(out)
    assert not reader.finished
    recs = list(reader.messages())
    steps = sorted({r.message.step for r in recs if r.topic == "/bridge_response"})
    M = len(steps)
    assert M >= N + 1 and steps == list(range(M))
    # complete steps only: the model once, then every step's messages
    assert len(recs) == 1 + M * PER_STEP
    assert [r.log_time for r in recs[1:]] == [k * 1000 for k in range(M) for _ in range(PER_STEP)]
    kept = mcap_io.recover(out)
    assert kept == len(recs) and mcap_io.is_finished(mcap_file)
    with AnyReader([out]) as r:
        resp = [r.deserialize(raw, c.msgtype).step for c, t, raw in r.messages() if c.topic == "/bridge_response"]
        qos = {c.topic: c.ext.offered_qos_profiles for c in r.connections}
    assert resp == list(range(M))
    assert qos["/bridge_model"][0].durability.name == "TRANSIENT_LOCAL"    # channel metadata survives


# ---------------------------------------------------------------- the recorder node
def _recorder(tmp_path, output, extra=()):
    log = open(tmp_path / "recorder.log", "w")
    args = [sys.executable, "-c", "from bridge_sim.ros.recorder_node import main; main()",
            "--ros-args", "-p", f"output:={output}", *extra]
    return subprocess.Popen(args, env=ros_env(), stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


class Feeder:
    """A test node publishing the sample messages with the system's QoS."""

    def __init__(self):
        import rclpy
        from rclpy.context import Context
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=DOMAIN)
        self.node = rclpy.create_node("feeder", context=self.ctx, start_parameter_services=False)
        self.msgs = sample_messages()
        self.pubs = {}
        for topic, msg, _ in self.msgs:
            if topic not in self.pubs:
                self.pubs[topic] = self.node.create_publisher(type(msg), topic, qos_of(topic))

    def wait_matched(self, timeout=30):
        assert mcap_io.wait_until(lambda: all(p.get_subscription_count() > 0 for p in self.pubs.values()), timeout), \
            {t: p.get_subscription_count() for t, p in self.pubs.items()}

    def publish(self, upto=None):
        for topic, msg, _ in self.msgs[:upto]:
            self.pubs[topic].publish(msg)
        from rclpy.duration import Duration
        for p in self.pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))

    def close(self):
        import rclpy
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _stop(proc, sig, timeout=20):
    if proc.poll() is None:
        os.killpg(proc.pid, sig) if sig == signal.SIGKILL else proc.send_signal(sig)
    try:
        return proc.wait(timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_recorder_signal_leaves_finished_mcap(tmp_path, sig):
    """SIGTERM variant: all_topics also records a topic found in the graph (QoS adapted to its offer)."""
    from mcap.reader import make_reader
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosbags.highlevel import AnyReader
    from std_msgs.msg import String
    out = tmp_path / "bag"
    discover = sig == signal.SIGTERM
    proc = _recorder(tmp_path, out, ["-p", "n_steps:=-1"] + (["-p", "all_topics:=true"] if discover else []))
    feeder = Feeder()
    if discover:
        be = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        feeder.pubs["/chatter"] = feeder.node.create_publisher(String, "/chatter", be)
    try:
        feeder.wait_matched()
        feeder.publish()
        if discover:                      # best effort, just matched: send a few, some get through
            for _ in range(20):
                feeder.pubs["/chatter"].publish(String(data="found in the graph"))
                time.sleep(0.05)
        code = _stop(proc, sig)
    finally:
        feeder.close()
        _stop(proc, signal.SIGKILL, 5)
    assert code == 0, (tmp_path / "recorder.log").read_text()
    f = out / "bag_0.mcap"
    assert mcap_io.is_finished(f)
    with open(f, "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None
    with AnyReader([out]) as r:
        conns = {c.topic: c for c in r.connections}
        got = {}
        for c, t, raw in r.messages():
            got.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    # discovered offers, as rosbag2 records them: unknown history, depth 0, the publisher's policies
    (offer,) = conns["/bridge_model"].ext.offered_qos_profiles
    assert (offer.history.name, offer.depth, offer.reliability.name, offer.durability.name) == \
        ("UNKNOWN", 0, "RELIABLE", "TRANSIENT_LOCAL")
    assert offer.deadline.sec == 9223372036 and offer.deadline.nsec == 854775807
    assert conns["/bridge_response"].digest == mcap_io.type_hash("bridge_sim_msgs/msg/BridgeResponse")
    if discover:
        (offer,) = conns["/chatter"].ext.offered_qos_profiles
        assert conns["/chatter"].msgtype == "std_msgs/msg/String" and offer.reliability.name == "BEST_EFFORT"
        chatter = [m.data for _, m in got.pop("/chatter")]
        assert chatter and set(chatter) == {"found in the graph"}
    assert summary.statistics.message_count == len(feeder.msgs) + (len(chatter) if discover else 0)
    for topic, msg, t in feeder.msgs:
        got_t, got_msg = got[topic].pop(0)
        assert got_t == t, topic                       # header stamps / clock: simulated time
        same(msg, got_msg, topic)


def test_recorder_waits_for_the_runs_writers_to_leave(tmp_path):
    """After the final step the recorder stays while a writer of its topics is still there (DDS may
    be repairing a lost sample, which holds back everything after it) and closes once they leave."""
    out = tmp_path / "run.mcap"
    proc = _recorder(tmp_path, out, ["-p", "end_linger:=0.2", "-p", "end_timeout:=60.0"])
    feeder = Feeder()
    try:
        feeder.wait_matched()
        feeder.publish()
        time.sleep(1.5)
        assert proc.poll() is None, (tmp_path / "recorder.log").read_text()     # the feeder is still there
        feeder.close()
        feeder = None
        assert proc.wait(30) == 0, (tmp_path / "recorder.log").read_text()
    finally:
        if feeder is not None:
            feeder.close()
        _stop(proc, signal.SIGKILL, 5)
    assert mcap_io.is_finished(out)
    recs = mcap_io.read_messages(out)
    assert len(recs) == len(sample_messages())


def test_recorder_ends_with_the_run_and_survives_sigkill(tmp_path):
    """It closes by itself after BridgeResponse step == BridgeModel.n_steps; a second recorder killed
    with SIGKILL mid-run leaves every step it had taken readable (and recoverable)."""
    from rosbags.highlevel import AnyReader
    out = tmp_path / "run.mcap"
    # the feeder stays matched to the end, so the recorder closes on end_timeout
    proc = _recorder(tmp_path, out, ["-p", "end_linger:=0.3", "-p", "end_timeout:=1.0"])
    out2 = tmp_path / "killed"
    proc2 = _recorder(tmp_path, out2, ["-r", "__node:=recorder2", "-p", "n_steps:=-1"])
    feeder = Feeder()
    try:
        feeder.wait_matched()
        assert mcap_io.wait_until(lambda: feeder.pubs["/bridge_response"].get_subscription_count() == 2, 30)
        last = next(i for i, (t, m, _) in enumerate(feeder.msgs) if t == "/bridge_response" and m.step == 3)
        feeder.publish(last + 1)
        # the killed one: wait until step 3's response is in a finished chunk, then SIGKILL
        def flushed():
            try:
                _, ch, msgs, _ = mcap_io.scan(out2 / "killed_0.mcap")
            except (FileNotFoundError, ValueError):
                return False
            ids = [c for c, x in ch.items() if x.topic == "/bridge_response"]
            return sum(m.channel_id in ids for m in msgs) >= 4
        assert mcap_io.wait_until(flushed, 20)
        _stop(proc2, signal.SIGKILL)
        for topic, msg, _ in feeder.msgs[last + 1:]:
            feeder.pubs[topic].publish(msg)
        assert proc.wait(30) == 0, (tmp_path / "recorder.log").read_text()
    finally:
        feeder.close()
        _stop(proc, signal.SIGKILL, 5)
        _stop(proc2, signal.SIGKILL, 5)
    with AnyReader([out]) as r:
        steps = [r.deserialize(raw, c.msgtype).step for c, t, raw in r.messages() if c.topic == "/bridge_response"]
    assert steps == list(range(N_STEPS))
    recs = mcap_io.read_messages(out2)
    steps2 = [r.message.step for r in recs if r.topic == "/bridge_response"]
    assert steps2[:4] == [0, 1, 2, 3]
    mcap_io.recover(out2)
    with AnyReader([out2]) as r:
        assert sum(c.msgcount for c in r.connections if c.topic == "/bridge_response") == len(steps2)
