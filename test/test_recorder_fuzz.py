"""The recorder survives anything: random bytes and hostile-but-valid messages (extreme and negative
stamps, huge arrays, NaN and inf, out-of-range steps, a second BridgeModel) on every topic it
records, between the steps of a run.

Checked: the recorder closes by itself at the run's final step (exit code 0); every message in the
bag is read by rosbags, mcap_ros2 and rclpy; every message sent is either in the bag or counted as
not recorded in the bag's metadata (custom_data) and in its log, the deliberately broken ones
all counted; log times stay within the run's simulated time; and the run's own messages are in the
bag exactly as a run without the noise records them (values and log times).
"""
from __future__ import annotations

import math
import signal
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).parent))
import test_mcap as T  # noqa: E402  (sample run, feeder, recorder process, the shared DDS domain)

HUGE = 30_000                     # float64 values in a hostile array (240 kB)
RNG_SEED = 11


def _hostile(cls, rng, huge):
    """A message of type cls whose every field is as hostile as its type allows."""
    msg = cls()
    for name, typ in cls.get_fields_and_field_types().items():
        if name == "header":
            msg.header.stamp.sec, msg.header.stamp.nanosec = [(-2 ** 31, 0), (2 ** 31 - 1, 999_999_999),
                                                              (-1, 2 ** 32 - 1)][rng.integers(3)]
            msg.header.frame_id = "ü" * 300
        elif name == "clock":
            msg.clock.sec, msg.clock.nanosec = -2 ** 31, 2 ** 32 - 1
        elif typ == "sequence<double>":
            n = huge if huge else int(rng.integers(0, 50))
            vals = np.full(n, math.nan)
            vals[1::3], vals[2::3] = math.inf, -1e308
            setattr(msg, name, vals.tolist())
        elif typ == "double":
            setattr(msg, name, math.nan)
        elif typ in ("uint64", "uint32", "int32", "uint8"):
            setattr(msg, name, {"uint64": 2 ** 64 - 1, "uint32": 2 ** 32 - 1, "int32": -2 ** 31, "uint8": 255}[typ])
        elif typ == "string":
            setattr(msg, name, "x" * 5000)
        elif typ == "sequence<string>":
            setattr(msg, name, ["", "∞" * 100] * 50)
        elif typ == "sequence<uint32>":
            setattr(msg, name, [2 ** 32 - 1] * 100)
    if hasattr(msg, "n_steps"):
        msg.n_steps = 1                # would end the recording at once if it were believed
    if hasattr(msg, "status"):
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        msg.status = [DiagnosticStatus(level=bytes([255]), name="n" * 200, message="\u202e" * 50,
                                       values=[KeyValue(key="k", value="v" * 1000)] * 5)] * 20
    return msg


def _garbage(data, rng, limit=None):
    """Broken copies of a real message (each certainly not one CDR message of its type), and bytes
    that are random after the encapsulation header (may or may not parse). ``limit``: the type's
    largest message, for a bounded type (Fast DDS refuses to send more, and a refused write costs
    the reader a heartbeat period to get past)."""
    n = len(data)
    broken = [bytes([0x55]) + bytes(rng.integers(0, 256, int(rng.integers(1, 300)), dtype=np.uint8)),   # not CDR
              data[:n - 4 - int(rng.integers(0, n - 7))],       # cut short (by 4 or more: DDS pads to 4 bytes)
              data + b"\x01" * 9,                                                                          # junk after
              data[:12] + b"\xff\xff\xff\xff" + data[16:]]                                                 # a huge count
    random = [b"\x00\x01\x00\x00" + bytes(rng.integers(0, 256, int(rng.integers(0, 400)), dtype=np.uint8))
              for _ in range(2)]
    if limit is not None:
        broken = [b for b in broken if len(b) <= limit]
        random = [r[:limit] for r in random]
    return broken, random


def test_recorder_records_through_garbage_and_hostile_messages(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.duration import Duration
    from rclpy.serialization import deserialize_message
    from rosbags.highlevel import AnyReader

    from bridge_sim.ros import bag_reader, cdr
    rng = np.random.default_rng(RNG_SEED)
    out = tmp_path / "bag"
    proc = T._recorder(tmp_path, out, ["-p", "end_linger:=0.3", "-p", "end_timeout:=2.0"])
    feeder = T.Feeder()
    node = feeder.node
    noise = {t: node.create_publisher(type(m), t, T.qos_of(t)) for t, m, _ in feeder.msgs}
    sent = {t: 0 for t in noise}
    broken_sent = {t: 0 for t in noise}
    hostile = []                                       # (topic, message) published as messages
    # A latched writer keeps only its last message (keep-last 1): the next one would replace it
    # before it is delivered, so each is acknowledged before the next goes (else it is lost on the way).
    one_deep = {t for t in noise if T.qos_of(t).depth == 1}

    def send(topic, msg):
        noise[topic].publish(msg)
        if topic in one_deep:
            assert noise[topic].wait_for_all_acked(Duration(seconds=20))
    try:
        feeder.wait_matched()
        assert T.mcap_io.wait_until(lambda: all(p.get_subscription_count() > 0 for p in noise.values()), 30)
        model = feeder.msgs[0]
        feeder.pubs[model[0]].publish(model[1])        # the run's model first: it fixes the final step
        assert feeder.pubs[model[0]].wait_for_all_acked(Duration(seconds=10))
        by_step = {}
        for topic, msg, t in feeder.msgs[1:]:
            by_step.setdefault(t, []).append((topic, msg))
        for k, (t, items) in enumerate(sorted(by_step.items())):
            # the noise of a step before its own messages: after the final step the recorder
            # closes once the run is quiet, and what comes later is not the run's
            for topic, msg in dict(items, **{model[0]: model[1]}).items():    # one of each type per step
                broken, random = _garbage(cdr.serialize(msg), rng, 12 if topic == "/clock" else None)
                for i, data in enumerate(broken + random):
                    send(topic, data)
                    sent[topic] += 1
                    broken_sent[topic] += i < len(broken)
                h = _hostile(type(msg), rng, HUGE if k == 1 else 0)
                send(topic, h)
                hostile.append((topic, h))
                sent[topic] += 1
            for topic, msg in items:
                feeder.pubs[topic].publish(msg)
            for p in list(noise.values()) + list(feeder.pubs.values()):
                assert p.wait_for_all_acked(Duration(seconds=20))
        code = proc.wait(60)                            # ends by itself: the final step came
    finally:
        feeder.close()
        T._stop(proc, signal.SIGKILL, 5)
    log = (tmp_path / "recorder.log").read_text()
    assert code == 0, log
    f = out / "bag_0.mcap"
    assert bag_reader.is_finished(f)
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    custom = meta["custom_data"]
    refused = {}
    for key, n in custom.items():
        if key.startswith("bridge_sim.not_recorded."):
            topic, _, kind = key[len("bridge_sim.not_recorded."):].rpartition(".")
            assert kind == "malformed", key
            refused[topic] = refused.get(topic, 0) + int(n)
    assert int(custom["bridge_sim.not_recorded"]) == sum(refused.values()) > 0
    assert f"not recorded: {custom['bridge_sim.not_recorded']} (" in log
    # extreme stamps were not used as log times (each hostile header/clock message, at least)
    assert int(custom["bridge_sim.stamps_not_used"]) >= len(hostile) - sum(
        1 for _, h in hostile if not hasattr(h, "header") and not hasattr(h, "clock"))

    # every message in the bag, read by three readers
    t_last = max(t for _, _, t in feeder.msgs)
    with AnyReader([out]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        got = {}
        for c, t, raw in r.messages():
            r.deserialize(raw, c.msgtype)
            got.setdefault(c.topic, []).append((t, raw))
    with open(f, "rb") as fh:
        decoded = sum(1 for _ in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert decoded == sum(counts.values())
    for topic, items in got.items():                           # rclpy's values from here on
        cls = type(next(m for tp, m, _ in feeder.msgs if tp == topic))
        got[topic] = [(t, deserialize_message(raw, cls)) for t, raw in items]
        for t, _ in items:
            assert 0 <= t <= t_last, (topic, t)                 # log time: the run's simulated time
    # every message sent is recorded or counted; all the broken ones are counted
    legit = {t: sum(1 for tp, _, _ in feeder.msgs if tp == t) for t in noise}
    for topic in noise:
        assert counts[topic] + refused.get(topic, 0) == legit[topic] + sent[topic], topic
        assert refused.get(topic, 0) >= broken_sent[topic], topic
    # all four kinds on every topic but /clock (at least the one cut short: the others are longer than a
    # Clock, but for a not-CDR copy that the seeded draws happen to make as short), each step
    assert all(n == 4 * 6 for t, n in broken_sent.items() if t != "/clock") and len(broken_sent) == 8
    assert 6 <= broken_sent["/clock"] <= 2 * 6
    # the hostile-but-valid messages are recorded, in full
    for topic, h in hostile:
        assert any(_equal(h, m) for _, m in got[topic]), (topic, type(h).__name__)
    # the run's own messages: exactly as the clean recording (test_mcap) has them, at their stamps
    for topic, msg, t in feeder.msgs:
        matches = [(lt, m) for lt, m in got[topic] if _equal(msg, m)]
        assert [lt for lt, _ in matches] == [t], topic


def _equal(a, b):
    try:
        T.same(a, b)
        return True
    except AssertionError:
        return False


def _send_and_wait(proc, feeder, msgs):
    """Publish ``msgs`` (topic, message, _) in order, wait for every acknowledgement, then for the
    recorder to end by itself; its exit code."""
    from rclpy.duration import Duration
    for topic, msg, _ in msgs:
        feeder.pubs[topic].publish(msg)
    for p in feeder.pubs.values():
        assert p.wait_for_all_acked(Duration(seconds=20))
    return proc.wait(60)


def _counts_are_the_run_and(out, feeder, extra_topic):
    """The bag at ``out`` holds the run's messages and one more on ``extra_topic``, no other."""
    from rosbags.highlevel import AnyReader
    with AnyReader([out]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
    expected = {}
    for t, _, _ in feeder.msgs:
        expected[t] = expected.get(t, 0) + 1
    expected[extra_topic] += 1
    assert counts == expected


def test_a_malformed_message_held_before_the_run_time_is_counted_alone(tmp_path):
    """A diagnostics message (a type whose stamps the recorder does not own) that comes before the
    run's simulated time is known is held until a bridge_sim message gives that time. When one held
    message then proves malformed, it alone is counted as not recorded, on its own topic: the
    message that gave the time and the other held messages are recorded, each once."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.duration import Duration

    from bridge_sim.ros import cdr
    out = tmp_path / "bag"
    proc = T._recorder(tmp_path, out, ["-p", "end_linger:=0.3", "-p", "end_timeout:=2.0"])
    feeder = T.Feeder()
    early = feeder.node.create_publisher(DiagnosticArray, "/diagnostics", T.qos_of("/diagnostics"))
    diag = next(m for t, m, _ in feeder.msgs if t == "/diagnostics")
    try:
        feeder.wait_matched()
        assert T.mcap_io.wait_until(lambda: early.get_subscription_count() > 0, 30)
        early.publish(bytes([0x55]) + bytes(40))          # not CDR: held, then refused
        early.publish(cdr.serialize(diag))                # held, then recorded
        assert early.wait_for_all_acked(Duration(seconds=10))
        code = _send_and_wait(proc, feeder, feeder.msgs)  # the run: its model first gives the time
    finally:
        feeder.close()
        T._stop(proc, signal.SIGKILL, 5)
    log = (tmp_path / "recorder.log").read_text()
    assert code == 0, log
    custom = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    refused = {k: int(v) for k, v in custom.items() if k.startswith("bridge_sim.not_recorded.")}
    assert refused == {"bridge_sim.not_recorded./diagnostics.malformed": 1}, log
    assert custom["bridge_sim.not_recorded"] == "1"
    _counts_are_the_run_and(out, feeder, "/diagnostics")


def test_a_response_beyond_the_final_step_before_the_model_does_not_end_the_recording(tmp_path):
    """A BridgeResponse with step 2^64 - 1 that is taken before the run's model (which gives the
    final step) is not believed once the model comes: the recorder neither ends at once nor closes
    in a pause of the run longer than end_timeout, and records the whole run."""
    import time

    from rclpy.duration import Duration
    proc = T._recorder(tmp_path, tmp_path / "bag", ["-p", "end_linger:=0.3", "-p", "end_timeout:=2.0"])
    feeder = T.Feeder()
    resp = next(m for t, m, _ in feeder.msgs if t == "/bridge_response")
    bad = type(resp)(step=2 ** 64 - 1)
    bad.header.stamp = resp.header.stamp
    try:
        feeder.wait_matched()
        time.sleep(1.0)                                   # the recorder is spinning by now
        feeder.pubs["/bridge_response"].publish(bad)
        assert feeder.pubs["/bridge_response"].wait_for_all_acked(Duration(seconds=10))
        model = feeder.msgs[0]
        feeder.pubs[model[0]].publish(model[1])
        assert feeder.pubs[model[0]].wait_for_all_acked(Duration(seconds=10))
        time.sleep(3.0)                                   # a pause of the run, longer than end_timeout
        assert proc.poll() is None, (tmp_path / "recorder.log").read_text()
        code = _send_and_wait(proc, feeder, feeder.msgs[1:])
    finally:
        feeder.close()
        T._stop(proc, signal.SIGKILL, 5)
    log = (tmp_path / "recorder.log").read_text()
    assert code == 0, log
    assert f"final step {T.N_STEPS - 1} recorded" in log and str(2 ** 64 - 1) not in log, log
    _counts_are_the_run_and(tmp_path / "bag", feeder, "/bridge_response")


def test_a_bridge_leaving_without_its_model_is_named_as_the_cause(tmp_path):
    """A run whose BridgeModel never reached the recorder (it gives the final step): when the
    bridge leaves the graph, the recorder fails saying that the model did not come, not only
    that the bridge left early; what came is in the bag."""
    proc = T._recorder(tmp_path, tmp_path / "bag", ["-p", "bridge_node:=feeder", "-p", "end_timeout:=2.0"])
    feeder = T.Feeder()
    from rclpy.duration import Duration
    try:
        feeder.wait_matched()
        for topic, msg, _ in feeder.msgs:
            if topic != "/bridge_model":
                feeder.pubs[topic].publish(msg)
        for p in feeder.pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
        code_before = proc.poll()                         # the run's last step alone does not end it
    finally:
        feeder.close()                                    # the "bridge" leaves the graph
    try:
        code = proc.wait(30)
    finally:
        T._stop(proc, signal.SIGKILL, 5)
    log = (tmp_path / "recorder.log").read_text()
    assert code_before is None and code == 1, log
    assert (f"the bridge left the graph before the final step (recorded up to step {T.N_STEPS - 1}); "
            "no /bridge_model came, so the final step was not known (set n_steps to give it)") in log, log
    from rosbags.highlevel import AnyReader
    with AnyReader([tmp_path / "bag"]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
    assert counts["/bridge_response"] == sum(1 for t, _, _ in feeder.msgs if t == "/bridge_response")
    assert "/bridge_model" not in counts
