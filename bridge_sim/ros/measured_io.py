"""The monitor's measured input: MeasuredValue in, MeasuredEnvelope and diagnostics out.

A thin translation of ``bridge_sim.measured.MeasuredMonitor`` (the arithmetic lives there): each
MeasuredValue becomes one :meth:`MeasuredMonitor.add`, each twin step (the monitor's
BridgeResponse) one :meth:`MeasuredMonitor.twin`. After a twin step that resolved new readings,
a MeasuredEnvelope goes out on ``measured_envelope``; when a sensor's alarm level rises, the
monitor publishes its diagnostics, which then hold one status per sensor at WARN or ERROR
(``bridge_sim: measured: <sensor>``) and a summary (``bridge_sim: measured``).
"""
import array
import time

import numpy as np

from ..arema import ERROR, OK, WARN
from ..errors import InputError
from ..measured import MeasuredMonitor
from . import topics

DIAG_NAME = "bridge_sim: measured"


class MeasuredInput:
    def __init__(self, node, ref, warn_fraction):
        from bridge_sim_msgs.msg import MeasuredEnvelope, MeasuredValue
        from .bridge_node import declare
        self.node = node
        self.threshold = declare(node, "residual_threshold", 0.2, "Alarm when a sensor's |measured - twin| "
                                 "passes this fraction of its largest static value (WARN above warn_fraction of it).")
        self.linger = declare(node, "measured_linger", 2.0, "After the final step, go on taking measured readings "
                              "(late ones: sensors lag the twin) until none came for this many wall seconds; "
                              "only when readings came at all.")
        self.timeout = declare(node, "measured_timeout", 10.0, "After the final step, wait up to this many wall "
                               "seconds for readings still due by the twin's final time (a sensor's next reading, "
                               "at its last interval); then stop, and mark the sensors that stopped short (WARN).")
        self.last_wall = None
        if not self.threshold > 0:
            raise InputError("<parameter>", "residual_threshold", f"must be > 0, got {self.threshold}")
        for key, value in (("measured_linger", self.linger), ("measured_timeout", self.timeout)):
            if not 0 <= value < float("inf"):
                raise InputError("<parameter>", key, f"must be a finite number of seconds >= 0, got {value}")
        self.warn_fraction = warn_fraction
        self.reset(ref)
        self._Envelope = MeasuredEnvelope
        self.pub = node.create_publisher(MeasuredEnvelope, topics.MEASURED_ENVELOPE, topics.lockstep_qos())
        self.sub = node.create_subscription(MeasuredValue, topics.MEASURED, self._on_value, topics.lockstep_qos())
        self.last_reason = None
        self.published = 0

    def reset(self, ref):
        """Start again (a new run, or the reference reordered to the bridge model's order)."""
        self.core = MeasuredMonitor(ref.member_ids, ref.joint_ids, ref.member_max, ref.member_min, ref.joint_max,
                                    ref.joint_min, ref.member_divisor, ref.member_limit, self.warn_fraction,
                                    self.threshold)
        self.level = np.zeros((2, 0), int)
        self.fresh = False
        self.end_wall = self.end_ns = None
        self.short = []                  # sensors whose readings stopped short of the twin's end

    def lingers(self):
        """True while late readings may still come: some came, and the last less than ``linger`` s
        ago, or some are due by the twin's final time (less than ``timeout`` s after its end). A
        reliable reading lost on the way holds back those after it until its repair, which Fast
        DDS makes at the writer's next heartbeat (up to 3 s): a quiet spell is not an end."""
        if self.last_wall is None:
            return False
        now = time.monotonic()
        if now - self.last_wall < self.linger:
            return True
        return self.end_wall is not None and now - self.end_wall < self.timeout and bool(self.core.due(self.end_ns))

    def ended(self, end_ns):
        """The twin reached its final step, at time ``end_ns``: readings still queued (a busy loop
        takes the responses first) or on their way get ``linger`` s from now, and those due by
        end_ns up to ``timeout`` s."""
        if self.last_wall is not None:
            self.last_wall = self.end_wall = time.monotonic()
            self.end_ns = end_ns

    def stop_waiting(self):
        """The wait after the final step is over: the sensors whose due readings did not come are
        logged and marked (WARN in the summary status)."""
        self.short = self.core.due(self.end_ns) if self.end_ns is not None else []
        if self.short:
            self.node.get_logger().warn(
                f"measured readings still due at the twin's end did not come within {self.timeout:g} s: "
                f"{self.short_text()}; their envelopes hold only the readings that came")

    def short_text(self):
        return "; ".join(f"{name} (latest at {t / 1e9:.6g} s, every {dt / 1e9:.6g} s: {n} due by "
                         f"{self.end_ns / 1e9:.6g} s)" for name, t, dt, n in self.short)

    def _on_value(self, msg):
        self.last_wall = time.monotonic()
        t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        reason = self.core.add(msg.sensor, msg.quantity, msg.id, msg.value, t_ns)
        if reason is not None:
            if reason != self.last_reason:
                self.node.get_logger().warn(f"measured value rejected: {reason}")
            self.last_reason = reason
        else:
            self.fresh = True
            if self.node.ended:                 # after the twin's end: resolved against its history
                self.publish(self.node.step, self.node.stamp, self.node.model_hash)
                if self.refresh_levels():
                    self.node.publish_diagnostics()

    def summary(self):
        """'N measured readings from K sensors (R rejected)', or '' if none came."""
        n = sum(sensor.readings for sensor in self.core.sensors.values())
        if not n and not self.core.rejected:
            return ""
        return f"{n} measured readings from {len(self.core.sensors)} sensors ({self.core.rejected} rejected)"

    def twin(self, t_ns, deflection, force):
        """One twin step; True if a sensor's alarm level rose (the caller publishes diagnostics)."""
        self.core.twin(t_ns, deflection, force)
        return self.refresh_levels()

    def refresh_levels(self):
        """Update the sensors' alarm levels; True if one rose."""
        if not self.core.sensors:
            return False
        table = self.core.table()
        new = np.stack(self.core.levels(table))
        old = np.zeros_like(new)
        old[:, :self.level.shape[1]] = self.level
        rose = bool(np.any(new > old))
        self.level = np.maximum(new, old)
        return rose

    def publish(self, step, stamp, model_hash):
        """MeasuredEnvelope of the current state, if readings came in since the last one."""
        if not self.fresh or not self.core.sensors:
            return
        t = self.core.table()
        e = self._Envelope(step=int(step), model_hash=model_hash, sensors=t["sensors"], quantities=t["quantities"],
                           ids=t["ids"])
        if stamp is not None:
            e.header.stamp = stamp
        e.readings = array.array("I", t["readings"].astype(np.uint32).tobytes())
        for k in ("last_value", "last_twin", "residual", "residual_ratio", "static_max", "static_min", "measured_max",
                  "measured_min", "impact_positive", "impact_negative", "arema_limit"):
            setattr(e, k, array.array("d", np.asarray(t[k], float).tobytes()))
        self.pub.publish(e)
        self.fresh = False
        self.published += 1

    def statuses(self, hardware_id, step):
        """DiagnosticStatus list: a summary, then one per sensor at WARN or ERROR."""
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        if not self.core.sensors:
            return []
        t = self.core.table()
        lv = np.zeros((2, len(t["sensors"])), int)
        lv[:, :self.level.shape[1]] = self.level
        byte = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}
        worst = max(int(lv.max()) if lv.size else OK, WARN if self.short else OK)
        n_imp, n_res = int(np.sum(lv[0] > OK)), int(np.sum(lv[1] > OK))
        text = (f"{len(t['sensors'])} sensor(s): {n_imp} with a measured impact near or above the AREMA limit, "
                f"{n_res} with a residual near or above {self.threshold:g} of static")
        if self.short:
            text += f"; readings stopped short of the twin's end: {self.short_text()}"
        summary = DiagnosticStatus(level=byte[worst], name=DIAG_NAME, message=text, hardware_id=hardware_id)
        summary.values = [KeyValue(key="step", value=str(step)), KeyValue(key="sensors", value=str(len(t["sensors"]))),
                          KeyValue(key="rejected", value=str(self.core.rejected)),
                          KeyValue(key="stopped_short", value=",".join(name for name, *_ in self.short))]
        out = [summary]
        for i in np.nonzero(lv.max(axis=0) > OK)[0]:
            parts = []
            if lv[0, i] > OK:
                word = "above" if lv[0, i] == ERROR else f"above {self.core.warn_fraction:g} of"
                parts.append(f"measured impact {t['impact'][i]:.4f} {word} the AREMA limit {t['arema_limit'][i]:.4f}")
            if lv[1, i] > OK:
                word = "above" if lv[1, i] == ERROR else f"above {self.core.warn_fraction:g} of"
                parts.append(f"residual {t['residual_ratio'][i]:.4f} of static {word} the threshold {self.threshold:g}")
            st = DiagnosticStatus(level=byte[int(lv[:, i].max())], name=f"{DIAG_NAME}: {t['sensors'][i]}",
                                  message="; ".join(parts), hardware_id=hardware_id)
            st.values = [KeyValue(key="quantity", value=t["quantities"][i]), KeyValue(key="id", value=t["ids"][i])]
            st.values += [KeyValue(key=k, value=repr(float(t[k][i]))) for k in
                          ("impact", "arema_limit", "residual", "residual_ratio", "last_value", "last_twin")]
            st.values.append(KeyValue(key="step", value=str(step)))
            out.append(st)
        return out
