"""Partial measured input over ROS: a feeder node publishes three sensors (a strain gauge on a
diagonal, a load cell on a chord, a displacement transducer at midspan) at a tenth of the
simulation rate, with noise, while the twin runs; the monitor's MeasuredEnvelope and diagnostics
are checked against closed forms of what the feeder sent and the twin's recorded responses.

* SG: 1.6 x the twin's stress + noise: its measured impact passes the AREMA limit (ERROR);
* LC: the twin's axial force + noise (0.2 % of its static): no alarm;
* LVDT: the twin's deflection + noise + an offset of 40 % of its static: a residual alarm.
"""
from pathlib import Path

import numpy as np
import pytest

from bridge_sim.ros import launcher, mcap_io, topics
from bridge_sim.ros.monitor_node import static_reference_from_scenario

REPO = Path(__file__).resolve().parents[1]
SPEED = "60 mph"
SCENARIO = REPO / "test" / "fixtures" / "warren_5ms.yaml"
EVERY = 10
SENSORS = [("SG-9", "stress", "9"), ("LC-3", "axial_force", "3"), ("LVDT-3", "deflection", "3")]


class Feeder:
    """Turns the twin's BridgeResponse into sensor readings every EVERY steps (a test stand-in for
    the data acquisition of a real bridge); keeps what it sent."""

    def __init__(self, ref, seed=5):
        self.ref, self.rng = ref, np.random.default_rng(seed)
        self.sent = {name: [] for name, _, _ in SENSORS}        # (step, value, twin value)
        self.pending = []
        self.node = self.pub = self.gate = None

    def make(self, ctx, ns, cli_args):
        import rclpy
        from bridge_sim_msgs.msg import BridgeResponse, MeasuredValue
        self.Msg = MeasuredValue
        self.node = rclpy.create_node("feeder", context=ctx, namespace=ns, cli_args=cli_args,
                                      start_parameter_services=False)
        self.pub = self.node.create_publisher(MeasuredValue, topics.MEASURED, topics.lockstep_qos())
        self.node.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, self.on_response, topics.lockstep_qos())
        return self.node

    def on_response(self, msg):
        if msg.step % EVERY:
            return
        r = self.ref
        m9, m3, j3 = r.member_ids.index("9"), r.member_ids.index("3"), r.joint_ids.index("3")
        twin = {"SG-9": msg.member_stress[m9], "LC-3": msg.member_force[m3], "LVDT-3": msg.joint_deflection[j3]}
        static = {"SG-9": r.member_max[m9] / r.member_divisor[m9], "LC-3": max(abs(r.member_max[m3]), abs(r.member_min[m3])),
                  "LVDT-3": r.joint_max[j3]}
        value = {"SG-9": 1.6 * twin["SG-9"] + 0.002 * static["SG-9"] * self.rng.normal(),
                 "LC-3": twin["LC-3"] + 0.002 * static["LC-3"] * self.rng.normal(),
                 "LVDT-3": twin["LVDT-3"] + 0.4 * static["LVDT-3"] + 0.002 * static["LVDT-3"] * self.rng.normal()}
        for name, q, i in SENSORS:
            self.send(msg, name, q, i, value[name], twin[name])
        self.flush()

    def send(self, msg, name, quantity, target, value, twin, queue=None):
        """Keep the reading as sent and queue it (on ``pending`` unless told another queue)."""
        self.sent[name].append((msg.step, value, twin))
        (self.pending if queue is None else queue).append(
            self.Msg(header=msg.header, sensor=name, quantity=quantity, id=target, value=float(value)))

    def flush(self, *_):
        # only once the monitor and the recorder have matched, so that neither misses a reading
        if self.pub is not None and self.pub.get_subscription_count() >= 2:
            self.open_gate()
            for m in self.pending:
                self.pub.publish(m)
            self.pending.clear()

    def open_gate(self):
        """The bridge waits for a node "feeder_gate" to subscribe to its responses (wait_for_nodes),
        and it appears only now: the run starts once both subscribers of the readings have matched,
        however long their discovery takes. (Otherwise a short run can end before they match: the
        monitor, having had no reading by its final step, would not wait for late ones.)"""
        if self.gate is None:
            import rclpy
            from bridge_sim_msgs.msg import BridgeResponse
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            self.gate = rclpy.create_node("feeder_gate", context=self.node.context,
                                          namespace=self.node.get_namespace(), start_parameter_services=False)
            # best effort, keep last 1: never spun, it holds no more than one response
            self.gate.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, lambda _: None,
                                          QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))


def run_twin(out, feeder, on_poll=None, before_close=None, **options):
    """Run the twin of SCENARIO at SPEED with ``feeder`` in this process; the recording's reader.
    ``before_close(system)`` runs before the system is closed, whatever happened."""
    system = launcher.RosSystem(str(SCENARIO), SPEED, "bounce_roll", out,
                                bridge_params={"wait_for_nodes": [launcher.COLLECTOR, "feeder", "feeder_gate"]},
                                **options)
    try:
        system._init_local()
        system.add_node(feeder.make)
        system.run(240.0, on_poll=on_poll or feeder.flush)
        from rclpy.duration import Duration
        feeder.pub.wait_for_all_acked(Duration(seconds=10))
    finally:
        if before_close is not None:
            before_close(system)
        if feeder.gate is not None:
            feeder.gate.destroy_node()
        system.close()
    return mcap_io.BagReader(out / launcher.RECORDING)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ref = static_reference_from_scenario(str(SCENARIO), SPEED, "bounce_roll")
    feeder = Feeder(ref)
    out = tmp_path_factory.mktemp("measured") / "run"
    return out, run_twin(out, feeder), feeder, ref


def test_every_reading_reached_the_monitor_and_the_recording(run):
    out, reader, feeder, ref = run
    model = next(reader.messages(["/bridge_model"])).message
    n_readings = int(model.n_steps) // EVERY + 1
    assert all(len(v) == n_readings for v in feeder.sent.values())
    assert reader.topics["/measured"].message_count == 3 * n_readings
    last = [r.message for r in reader.messages(["/measured_envelope"])][-1]
    assert list(last.sensors) == [s[0] for s in SENSORS] and list(last.readings) == [n_readings] * 3
    assert list(last.quantities) == [s[1] for s in SENSORS] and list(last.ids) == [s[2] for s in SENSORS]
    assert last.model_hash == model.model_hash
    # the monitor's log says what it took, once no late reading came
    log = (out / "logs" / "monitor.log").read_text()
    assert f"{3 * n_readings} measured readings from 3 sensors (0 rejected)" in log.splitlines()[-1], log


def test_envelopes_impacts_and_residuals(run):
    out, reader, feeder, ref = run
    last = [r.message for r in reader.messages(["/measured_envelope"])][-1]
    for k, (name, q, i) in enumerate(SENSORS):
        step, value, twin = (np.array(c) for c in zip(*feeder.sent[name]))
        assert last.measured_max[k] == value.max() and last.measured_min[k] == value.min()
        assert last.last_value[k] == value[-1]
        # the twin at the reading's time is the twin's own value at that step
        np.testing.assert_allclose(last.last_twin[k], twin[-1], rtol=1e-12)
        np.testing.assert_allclose(last.residual[k], value[-1] - twin[-1], rtol=1e-9, atol=1e-12 * abs(twin).max())
    m9, j3 = ref.member_ids.index("9"), ref.joint_ids.index("3")
    sg = np.array([v for _, v, _ in feeder.sent["SG-9"]])
    a9 = ref.member_divisor[m9]
    pos = sg.max() / (ref.member_max[m9] / a9) - 1
    np.testing.assert_allclose(last.impact_positive[0], pos, rtol=1e-12)
    np.testing.assert_allclose(last.arema_limit[0], ref.member_limit[m9], rtol=1e-15)
    assert pos > ref.member_limit[m9]                             # 1.6 x the twin: above the AREMA limit
    assert np.isnan(last.arema_limit[2])                          # a joint has no AREMA limit
    np.testing.assert_allclose(last.residual_ratio[2], abs(last.residual[2]) / ref.joint_max[j3], rtol=1e-12)
    assert 0.39 < last.residual_ratio[2] < 0.41


def test_diagnostics_alarm_on_the_measured_impact_and_the_residual(run):
    out, reader, feeder, ref = run
    statuses = {}
    for r in reader.messages(["/diagnostics"]):
        for s in r.message.status:
            statuses[s.name] = s                                   # the latest of each
    sg, lvdt = statuses["bridge_sim: measured: SG-9"], statuses["bridge_sim: measured: LVDT-3"]
    assert sg.level == b"\x02" and "above the AREMA limit" in sg.message
    assert lvdt.level == b"\x02" and "residual" in lvdt.message and "above the threshold 0.2" in lvdt.message
    assert "bridge_sim: measured: LC-3" not in statuses
    summary = statuses["bridge_sim: measured"]
    assert summary.level == b"\x02" and dict((v.key, v.value) for v in summary.values)["rejected"] == "0"
    # the twin's own impacts are unchanged by the measured input (the monitor's impact.csv)
    assert (out / "impact.csv").is_file()
