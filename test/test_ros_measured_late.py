"""Measured readings that come late, and readings that stop: the monitor waits for readings due by
the twin's end however late they come (up to ``measured_timeout``), and marks the sensors whose
readings stopped short instead of reporting their envelopes as if they were whole.

The feeder of test_ros_measured, with two changes:
* SG-9 and LC-3: their readings after step HOLD_FROM are held back until HOLD s after the
  monitor's final envelope, longer than ``measured_linger`` (as a reading lost on the way and
  repaired at the writer's next heartbeat, Fast DDS: up to 3 s, holds back those after it);
* LVDT-3: its readings stop after step STOP_AFTER.

And the recorder is stopped (SIGSTOP) over the moment the monitor gives up on LVDT-3 (TIMEOUT s
after its end): the monitor must not exit before the recorder has acknowledged its last envelope
and diagnostics (a writer that has gone repairs nothing). The recorder is stopped only once all
else is quiet: a reader frozen under traffic can lose its shared-memory port for good (Fast DDS;
seen here when the stop began during the run).
"""
import os
import signal
import time

import numpy as np
import pytest

from bridge_sim.case import Case
from bridge_sim.ros import topics
from bridge_sim.ros.monitor_node import static_reference_from_scenario
from test_ros_measured import EVERY, SCENARIO, SENSORS, SPEED, Feeder, run_twin

HOLD_FROM, STOP_AFTER = 100, 200
HOLD = 3.0                          # s after the monitor's end; measured_linger is 2 s
TIMEOUT = 6.0                       # the monitor's measured_timeout here
QUIET = 1.5                         # s after the release before the recorder is stopped


class LateFeeder(Feeder):
    def __init__(self, ref, n_steps):
        super().__init__(ref)
        self.n_steps, self.held, self.monitor_end = n_steps, [], None
        self.released_at = self.recorder_stopped = self.recorder_resumed = self.monitor_exited = None

    def make(self, ctx, ns, cli_args):
        node = super().make(ctx, ns, cli_args)
        from bridge_sim_msgs.msg import ImpactEnvelope
        node.create_subscription(ImpactEnvelope, topics.IMPACT_ENVELOPE, self.on_envelope, topics.lockstep_qos())
        return node

    def on_envelope(self, msg):
        if msg.step == self.n_steps and self.monitor_end is None:
            self.monitor_end = time.monotonic()          # the monitor's final step: its wait begins

    def send(self, msg, name, quantity, target, value, twin, queue=None):
        if name == "LVDT-3" and msg.step > STOP_AFTER:
            return                                     # this sensor has stopped
        held = name != "LVDT-3" and msg.step > HOLD_FROM
        super().send(msg, name, quantity, target, value, twin, self.held if held else None)

    def poll(self, system, codes):
        since = None if self.monitor_end is None else time.monotonic() - self.monitor_end
        if since is not None and self.held and since > HOLD:
            self.pending += self.held
            self.held = []
            self.released_at = time.monotonic()
        recorder = system.procs["recorder"].pid
        if self.released_at is not None and self.recorder_stopped is None and since > HOLD + QUIET:
            os.killpg(recorder, signal.SIGSTOP)
            self.recorder_stopped = time.monotonic()
        if self.recorder_stopped is not None and self.recorder_resumed is None and since > TIMEOUT + QUIET:
            os.killpg(recorder, signal.SIGCONT)
            self.recorder_resumed = time.monotonic()
        if self.monitor_exited is None and codes.get("monitor") is not None:
            self.monitor_exited = time.monotonic()
        self.flush()


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("measured_late") / "run"
    ref = static_reference_from_scenario(str(SCENARIO), SPEED, "bounce_roll")
    feeder = LateFeeder(ref, Case(str(SCENARIO), SPEED, "bounce_roll").n_steps)

    def resume(system):                  # never leave the recorder stopped
        if feeder.recorder_stopped is not None and system.procs["recorder"].poll() is None:
            os.killpg(system.procs["recorder"].pid, signal.SIGCONT)
    reader = run_twin(out, feeder, feeder.poll, resume, monitor_params={"measured_timeout": TIMEOUT})
    return out, reader, feeder


def test_late_readings_due_by_the_end_are_taken(run):
    out, reader, feeder = run
    assert feeder.released_at is not None and feeder.released_at - feeder.monitor_end > HOLD
    n = feeder.n_steps // EVERY + 1
    last = [r.message for r in reader.messages(["/measured_envelope"])][-1]
    assert list(last.sensors) == [s[0] for s in SENSORS]
    assert list(last.readings) == [n, n, STOP_AFTER // EVERY + 1]
    # the envelopes are those of every reading sent, the held ones included
    for k, (name, _, _) in enumerate(SENSORS):
        value = np.array([v for _, v, _ in feeder.sent[name]])
        assert last.measured_max[k] == value.max() and last.measured_min[k] == value.min()
    # SG-9's largest reading is among those held back: without them its impact would be lower
    sg = feeder.sent["SG-9"]
    assert max(sg, key=lambda r: r[1])[0] > HOLD_FROM


def test_a_sensor_that_stopped_short_is_marked(run):
    out, reader, feeder = run
    log = (out / "logs" / "monitor.log").read_text()
    end_s = feeder.n_steps * (float(next(reader.messages(["/bridge_model"])).message.dt))
    due = (feeder.n_steps - STOP_AFTER) // EVERY             # 210, 220, ... up to the final step
    assert f"did not come within {TIMEOUT:g} s: LVDT-3 (latest at " in log, log
    assert f"every {EVERY * end_s / feeder.n_steps:.6g} s: {due} due by {end_s:.6g} s)" in log, log
    assert f"stopped waiting for due readings after {TIMEOUT:g} s: {2 * (feeder.n_steps // EVERY + 1) + STOP_AFTER // EVERY + 1}" \
           " measured readings from 3 sensors (0 rejected)" in log, log
    summary = [s for r in reader.messages(["/diagnostics"]) for s in r.message.status
               if s.name == "bridge_sim: measured"][-1]
    values = {v.key: v.value for v in summary.values}
    assert values["stopped_short"] == "LVDT-3"
    assert "readings stopped short of the twin's end: LVDT-3" in summary.message
    assert summary.level == b"\x02"          # SG-9 above the AREMA limit: ERROR (being short is WARN)


def test_the_monitor_exits_once_its_last_messages_are_acknowledged(run):
    """The monitor gave up on LVDT-3 while the recorder was stopped: it waited for the recorder,
    and the recording holds its last word (the diagnostics naming the sensor that stopped short,
    the envelope with every reading taken)."""
    out, reader, feeder = run
    assert feeder.recorder_stopped - feeder.monitor_end < TIMEOUT < feeder.recorder_resumed - feeder.monitor_end
    assert feeder.monitor_exited > feeder.recorder_resumed
    log = (out / "logs" / "monitor.log").read_text()
    assert "not every subscriber acknowledged" not in log, log
    env = [r.message for r in reader.messages(["/measured_envelope"])]
    assert reader.topics["/measured_envelope"].message_count == len(env)
    n = feeder.n_steps // EVERY + 1
    assert list(env[-1].readings) == [n, n, STOP_AFTER // EVERY + 1]
    monitor_diag = [s for r in reader.messages(["/diagnostics"]) for s in r.message.status if s.name == "bridge_sim: measured"]
    assert {v.key: v.value for v in monitor_diag[-1].values}["stopped_short"] == "LVDT-3"
