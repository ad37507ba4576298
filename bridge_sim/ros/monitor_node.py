"""The monitor node: running impact envelopes of every member and joint, both signs (R-447 §5).

Input: BridgeResponse per step (a live run, a replayed recording, or measured responses another
system publishes in the same message type) and, optionally, the latched BridgeModel (checks the
member / joint order and gives n_steps). The static reference Γsm comes from the scenario
(``scenario``, ``speed``, ``initial_condition``: ``impact.static_reference_from_scenario``, the
same quasi-static pass ``bridge-sim run`` uses) or from a file (``static_reference``: npz or CSV,
see ``impact.load_static_reference``); the WARN / ERROR levels are ``arema.levels``. The envelopes are ``impact.ImpactMonitor``s; no physics here.

Output: ImpactEnvelope every ``publish_every`` steps (or at ``rate`` Hz of simulated time) and at
the last step; a DiagnosticArray whenever a member's running impact first passes
``warn_fraction`` × its AREMA limit (WARN) or the limit itself (ERROR), and at the end; at the
end (final step, or SIGINT/SIGTERM) ``impact.csv`` in ``output_dir`` (results.write_impact_csv).
"""
import sys
import time
from pathlib import Path

import numpy as np

from ..arema import ERROR, OK, WARN, levels  # noqa: F401  (re-exported: the levels of the diagnostics)
from ..errors import InputError
from ..impact import (ImpactMonitor, StaticReference, load_static_reference,  # noqa: F401  (re-exported)
                      static_reference_from_scenario, write_static_reference)
from . import topics
from .managed import ManagedNode

BRIDGE_DIAG = "bridge_sim: lockstep"      # bridge_node.DIAG_NAME (not imported: the monitor runs without a bridge)

DIAG_NAME = "bridge_sim: impact"
SI_UNITS = {"length": "m", "deflection": "m", "force": "N", "moment": "N*m", "stress": "Pa", "speed": "m/s", "time": "s"}


class MonitorNode(ManagedNode):
    """The monitor, a managed node (managed.py): configure reads the static reference.

    When the bridge of a live run fails (its ERROR diagnostics) or leaves the graph before the
    final step, the monitor writes what it has (impact.csv marked partial), and exits 1. Stopped
    by SIGINT/SIGTERM before the final step, it marks impact.csv partial too and exits 1.
    """

    DIAG_NAME = DIAG_NAME
    PUBLISHES_DIAGNOSTICS = False          # its own publisher, made in configure (absolute_diagnostics)

    def __init__(self, node_name="monitor", **kwargs):
        super().__init__(node_name, **kwargs)
        self.done = False
        self.partial = None
        self.autostart_now()

    def configure(self):
        from .bridge_node import declare
        d = lambda name, default, text, dyn=False: declare(self, name, default, text, dyn)  # noqa: E731
        scenario = d("scenario", "", "Scenario YAML: the static reference and AREMA limits come from its quasi-static pass.")
        speed = d("speed", "", "Train speed ('40 mph', or a number in m/s): only selects the case's set-up; "
                  "empty: the scenario's first.", True)
        ic = d("initial_condition", "", "Initial condition name (recorded in impact.csv); empty: the scenario's first.")
        ref_file = d("static_reference", "", "Static reference file (npz or CSV, see load_static_reference) for "
                     "measured responses; used instead of the scenario's static pass.")
        self.publish_every = d("publish_every", 1, "Publish ImpactEnvelope every this many steps (and always at the last).")
        self.rate = d("rate", 0.0, "If > 0: publish ImpactEnvelope at this rate in Hz of simulated time "
                      "(header stamps) instead of every publish_every steps.")
        self.warn_fraction = d("warn_fraction", 0.9, "WARN when a member's running impact exceeds this fraction "
                               "of its AREMA limit (ERROR above the limit).")
        self.output_dir = d("output_dir", "", "Directory for impact.csv at the end; empty: none.")
        self.n_steps = d("n_steps", 0, "Final step of the run; 0: BridgeModel.n_steps; -1: none (until SIGINT/SIGTERM).")
        self.exit_at_end = d("exit_at_end", True, "Stop (run() returns, main() exits) after the final step.")
        steam = d("arema_steam", False, "AREMA limits for steam locomotives (hammer blow) instead of diesel/electric.")
        self.wait_for_subscribers = d("wait_for_subscribers", 0, "Before taking responses, wait until impact_envelope "
                                      "and diagnostics have this many subscribers (e.g. 1 for the recorder), so "
                                      "none of their messages is lost; responses queue meanwhile.")
        self.match_timeout = d("match_timeout", 30.0, "Wall seconds to wait for those subscribers (then go on, warning).")
        absolute = d("absolute_diagnostics", False, "Publish diagnostics on /diagnostics (where diagnostic_aggregator "
                     "and dashboards look) instead of diagnostics in this node's namespace.")
        bridge = d("bridge_node", "bridge", "Name of the bridge node of a live run (in this namespace): its failure "
                   "or its leaving the graph before the final step ends this node (exit 1, impact.csv partial).")
        self.bridge_fq = self.get_namespace().rstrip("/") + "/" + bridge
        self.seen_bridge = False
        self._graph_at = 0.0
        if not 0 < self.warn_fraction <= 1:
            raise InputError("<parameter>", "warn_fraction", f"must be in (0, 1], got {self.warn_fraction}")
        if self.publish_every < 1:
            raise InputError("<parameter>", "publish_every", f"must be at least 1, got {self.publish_every}")
        if scenario:
            ref = static_reference_from_scenario(scenario, speed, ic, steam)
            if ref_file:
                measured = load_static_reference(ref_file).reorder(ref.member_ids, ref.joint_ids, ref_file)
                ref.member_max, ref.member_min = measured.member_max, measured.member_min
                ref.joint_max, ref.joint_min = measured.joint_max, measured.joint_min
        elif ref_file:
            ref = load_static_reference(ref_file)
        else:
            raise InputError("<parameter>", "scenario", "give a scenario (or a static_reference file) for the static reference")
        self.ref = ref
        self.model_hash, self.frame_id = ref.model_hash, ""
        from .measured_io import MeasuredInput
        self.measured = MeasuredInput(self, ref, self.warn_fraction)
        self.final_step = None if self.n_steps < 0 else (self.n_steps or None)
        self.blocked = False
        self._reset()
        qos = topics.lockstep_qos()
        from bridge_sim_msgs.msg import BridgeModel, BridgeResponse, ImpactEnvelope
        from diagnostic_msgs.msg import DiagnosticArray
        self._Envelope, self._DiagArray = ImpactEnvelope, DiagnosticArray
        self.pub_env = self.create_publisher(ImpactEnvelope, topics.IMPACT_ENVELOPE, qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.diagnostics_topic(absolute), topics.diagnostics_qos())
        # the model first: in one wake-up it is taken before the responses
        self.sub_model = self.create_subscription(BridgeModel, topics.BRIDGE_MODEL, self._on_model, topics.latched_qos())
        self.sub_resp = self.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, self._on_response, qos)
        self.sub_diag = self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag,
                                                 topics.diagnostics_qos())
        self.done = False
        self.error = None
        self.csv_path = None

    def _reset(self):
        r = self.ref
        self.members = ImpactMonitor(r.member_max, r.member_min, r.member_kinds)
        self.joints = ImpactMonitor(r.joint_max, r.joint_min)
        self.level = np.zeros(len(r.member_ids), int)
        self.step = None
        self.stamp = None
        self.t_ns = 0
        self._last_pub_ns = None
        self.published = 0
        self.ended = False
        if hasattr(self, "measured"):
            self.measured.reset(self.ref)

    # ------------------------------------------------------------ input
    def _on_model(self, msg):
        where = f"bridge_model ({msg.name})"
        try:
            if list(msg.member_ids) != self.ref.member_ids or list(msg.joint_ids) != self.ref.joint_ids:
                self.ref = self.ref.reorder(list(msg.member_ids), list(msg.joint_ids), where)
                self.get_logger().info("static reference reordered to the bridge model's member / joint order")
                if self.step is not None:
                    self.get_logger().warn("bridge model arrived after responses: envelopes restarted")
                self._reset()
        except InputError as e:
            self.blocked = True          # its responses cannot be mapped onto the reference
            self.fail(str(e))
            return
        self.model_hash = msg.model_hash or self.model_hash
        self.frame_id = msg.header.frame_id
        if self.ref.member_kinds is None:
            self.ref.member_kinds = list(msg.member_kinds)
            self.ref.member_planes = list(msg.member_planes)
            self.ref.joint_planes = list(msg.joint_planes)
            self.ref.member_divisor = np.asarray(msg.member_area, float)
            self.members.kinds = self.ref.member_kinds      # the static floor is per kind (impact.py)
        if self.n_steps == 0:
            self.final_step = int(msg.n_steps)
        if self.final_step is not None and self.step is not None and self.step >= self.final_step:
            self.publish_envelope()          # the model came after the last response
            self.end()

    def _on_response(self, msg):
        if self.done or self.blocked:
            return
        defl, force = np.asarray(msg.joint_deflection, float), np.asarray(msg.member_force, float)
        nm, nj = len(self.ref.member_ids), len(self.ref.joint_ids)
        if force.size != nm or defl.size != nj:
            self.fail(f"BridgeResponse step {msg.step} has {force.size} member forces and {defl.size} joint "
                      f"deflections; the static reference has {nm} members and {nj} joints")
            return
        if msg.model_hash and self.model_hash and msg.model_hash != self.model_hash:
            self.fail(f"BridgeResponse step {msg.step} belongs to model {msg.model_hash}, the monitor's is "
                      f"{self.model_hash}: its arrays cannot be mapped onto the static reference")
            return
        if self.step is not None and msg.step < self.step:
            self.get_logger().info(f"step {msg.step} after step {self.step}: a new run, envelopes restarted")
            self._reset()
        self.members.update(force)
        self.joints.update(defl)
        self.step, self.stamp = int(msg.step), msg.header.stamp
        self.t_ns = self.stamp.sec * 1_000_000_000 + self.stamp.nanosec
        final = self.final_step is not None and self.step >= self.final_step
        new = levels(self.members.impacts()[2], self.ref.member_limit, self.warn_fraction)
        rose = self.measured.twin(self.t_ns, defl, force)
        if np.any(new > self.level) or rose:
            self.level = np.maximum(self.level, new)
            self.publish_diagnostics()
        self.measured.publish(self.step, self.stamp, self.model_hash)
        if final or self._due():
            self.publish_envelope()
        if final:
            self.end()

    def _on_diag(self, msg):
        if self.ended or self.done:
            return
        from diagnostic_msgs.msg import DiagnosticStatus
        for st in msg.status:
            if st.hardware_id == self.bridge_fq and st.name == BRIDGE_DIAG and st.level == DiagnosticStatus.ERROR:
                self.abandon(f"the bridge failed: {st.message}")
                return

    def _watch_bridge(self):
        """The bridge leaving the graph before the final step ends the run here too."""
        if self.ended or self.done or self.n_steps < 0:      # n_steps -1: until SIGINT, whoever publishes
            return
        now = time.monotonic()
        if now - self._graph_at < 0.25:      # a graph query is not free: a few times a second
            return
        self._graph_at = now
        names = {i.node_namespace.rstrip("/") + "/" + i.node_name
                 for i in self.get_publishers_info_by_topic(self.sub_resp.topic_name)}
        if self.bridge_fq in names:
            self.seen_bridge = True
        elif self.seen_bridge:
            self.drain()                   # its last responses may be delivered but not yet taken
            if not self.ended and not self.done:
                self.abandon("the bridge left the graph")

    def abandon(self, why):
        """The run ended before its final step: write what there is (marked partial), stop, exit 1."""
        at = "before any step" if self.step is None else f"at step {self.step} of {self.final_step}"
        self.partial = f"{why} ({at})"
        self.fail(f"{self.partial}: the run is incomplete")
        self.ended = True
        self.write_csv()
        self.done = True

    def _due(self):
        if self.rate > 0:
            if self._last_pub_ns is None or self.t_ns - self._last_pub_ns >= 1e9 / self.rate - 1:
                return True
            return False
        return self.step % self.publish_every == 0

    # ------------------------------------------------------------ output
    def envelope(self):
        """ImpactEnvelope of the current state."""
        import array
        m, j = self.members, self.joints
        mp, mn, _ = m.impacts()
        jp, jn, _ = j.impacts()
        e = self._Envelope()
        if self.stamp is not None:
            e.header.stamp = self.stamp
        e.step = self.step or 0
        e.model_hash = self.model_hash
        e.header.frame_id = self.frame_id
        vals = {"member_static_max": m.static_max, "member_static_min": m.static_min,
                "member_dynamic_max": m.dyn_max, "member_dynamic_min": m.dyn_min,
                "member_impact_positive": mp, "member_impact_negative": mn,
                "joint_static_max": j.static_max, "joint_static_min": j.static_min,
                "joint_dynamic_max": j.dyn_max, "joint_dynamic_min": j.dyn_min,
                "joint_impact_positive": jp, "joint_impact_negative": jn,
                "member_arema_limit": self.ref.member_limit}
        for k, v in vals.items():
            setattr(e, k, array.array("d", np.asarray(v, float).tobytes()))
        return e

    def publish_envelope(self):
        self.pub_env.publish(self.envelope())
        self._last_pub_ns = self.t_ns
        self.published += 1

    def diagnostics(self):
        """DiagnosticArray: a summary status, then one status per member at WARN or ERROR."""
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        lvl_byte = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}
        pos, neg, gov = self.members.impacts()
        hw = (self.get_namespace().rstrip("/") + "/" + self.get_name())
        n_err, n_warn = int(np.sum(self.level == ERROR)), int(np.sum(self.level == WARN))
        worst = int(self.level.max()) if self.level.size else OK
        if self.error:
            worst, text = ERROR, self.error
        elif n_err or n_warn:
            text = (f"{n_err} member(s) above the AREMA impact limit, {n_warn} above "
                    f"{self.warn_fraction:g} of it")
        else:
            text = "all impacts below the AREMA limits"
        summary = DiagnosticStatus(level=lvl_byte[worst], name=DIAG_NAME, message=text, hardware_id=hw)
        summary.values = [KeyValue(key="step", value=str(self.step)), KeyValue(key="errors", value=str(n_err)),
                          KeyValue(key="warnings", value=str(n_warn))]
        out = [summary]
        for i in np.nonzero(self.level > OK)[0]:
            lim = self.ref.member_limit[i]
            word = "above" if self.level[i] == ERROR else f"above {self.warn_fraction:g} of"
            st = DiagnosticStatus(level=lvl_byte[int(self.level[i])], name=f"{DIAG_NAME}: member {self.ref.member_ids[i]}",
                                  message=f"impact {gov[i]:.4f} {word} the AREMA limit {lim:.4f}", hardware_id=hw)
            st.values = [KeyValue(key=k, value=repr(float(v))) for k, v in
                         (("impact", gov[i]), ("impact_positive", pos[i]), ("impact_negative", neg[i]),
                          ("arema_limit", lim), ("ratio", gov[i] / lim))]
            st.values.append(KeyValue(key="step", value=str(self.step)))
            out.append(st)
        out += self.measured.statuses(hw, self.step)
        arr = self._DiagArray(status=out)
        arr.header.frame_id = self.frame_id
        if self.stamp is not None:
            arr.header.stamp = self.stamp
        return arr

    def publish_diagnostics(self):
        self.pub_diag.publish(self.diagnostics())

    def result(self):
        """The current state as an analysis.CaseResult (for results.write_impact_csv)."""
        from ..analysis import CaseResult
        r, m, j = self.ref, self.members, self.joints
        mp, mn, mg = m.impacts()
        jp, jn, jg = j.impacts()
        nm, nj = len(r.member_ids), len(r.joint_ids)
        return CaseResult(
            r.speed, r.speed_label or "measured", r.initial_condition or "-", float("nan"), int(self.step or 0),
            r.member_ids, r.member_kinds or ["member"] * nm, r.member_planes or [""] * nm, r.joint_ids,
            r.joint_planes or [""] * nj, r.member_divisor if r.member_divisor is not None else np.full(nm, np.nan),
            {"member_max": m.static_max, "member_min": m.static_min, "joint_max": j.static_max, "joint_min": j.static_min},
            {"member_max": m.dyn_max.copy(), "member_min": m.dyn_min.copy(), "joint_max": j.dyn_max.copy(),
             "joint_min": j.dyn_min.copy()},
            {"member_pos": mp, "member_neg": mn, "member_gov": mg, "joint_pos": jp, "joint_neg": jn, "joint_gov": jg},
            0, 0, bridge_kind="girder" if r.girder else "truss")

    def write_csv(self):
        """impact.csv in output_dir (the columns of bridge-sim run, units in the names)."""
        if not self.output_dir or self.step is None:
            return None
        from ..config import DEFAULT_UNITS
        from ..results import write_impact_csv
        out = Path(self.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        units = dict(DEFAULT_UNITS)
        units.update(self.ref.units or SI_UNITS)
        self.csv_path = out / "impact.csv"
        write_impact_csv(self.csv_path, [self.result()], units, self.ref.girder, self.ref.member_limit)
        if self.partial:               # a first line no reader takes for data: this file is not a whole run
            text = self.csv_path.read_text()
            self.csv_path.write_text(f"# partial: {' '.join(self.partial.split())}\n" + text)
        return self.csv_path

    # ------------------------------------------------------------ end
    def end(self):
        if self.ended:
            return
        self.ended = True
        self.publish_diagnostics()
        path = self.write_csv()
        measured = self.measured.summary()
        self.get_logger().info(f"final step {self.step}: {self.published} envelopes published"
                               + (f", {path} written" if path else "") + (f"; so far {measured}" if measured else ""))
        self.measured.ended(self.t_ns)
        if self.exit_at_end:
            self.done = not self.measured.lingers()

    def tick(self):
        """The bridge failing or leaving before the final step ends the run here too; after the
        final step: stop once late measured readings have stopped coming."""
        self._watch_bridge()
        if self.ended and self.exit_at_end and not self.done and not self.measured.lingers():
            m = self.measured
            m.stop_waiting()
            m.publish(self.step, self.stamp, self.model_hash)
            self.publish_diagnostics()
            self.get_logger().info((f"stopped waiting for due readings after {m.timeout:g} s" if m.short else
                                    f"no late readings for {m.linger:g} s") + f": {m.summary()}")
            self.done = True

    def fail(self, text):
        """Report a problem once (log and an ERROR diagnostic); the offending input is ignored."""
        if text == self.error:
            return
        self.error = text
        self.get_logger().error(text)
        self.publish_diagnostics()

    def close(self):
        """On shutdown: the CSV of what was seen, if the final step was not reached (marked partial
        when a final step was expected; the node then exits 1)."""
        if not self.ended and self.step is not None:
            if self.final_step is not None and self.error is None:
                self.partial = f"interrupted at step {self.step} of {self.final_step}"
                self.error = f"{self.partial}: impact.csv is partial"
                print(f"[{self.get_name()}] {self.error}", file=sys.stderr)
            self.write_csv()
        self.done = True

    def wait_for_listeners(self, timeout=None):
        """Block until the publishers have ``wait_for_subscribers`` subscribers; False on timeout."""
        from .mcap_io import wait_until
        n = self.wait_for_subscribers
        if n <= 0:
            return True
        ok = wait_until(lambda: (self.pub_env.get_subscription_count() >= n and self.pub_diag.get_subscription_count() >= n)
                        or not self.context.ok(), self.match_timeout if timeout is None else timeout)
        if not ok:
            self.get_logger().warn(f"fewer than {n} subscribers on impact_envelope / diagnostics after "
                                   f"{self.match_timeout:g} s; going on")
        return bool(ok)

    def run(self, loop=None):
        from . import lockstep
        loop = loop or lockstep.Loop(self.context, [self])
        self.wait_for_listeners()
        try:
            if self.wait_active(loop):
                loop.spin_until(lambda: self.done, tick=self.tick)
                self.finish()
        finally:
            if self.configured:
                self.close()
        return self.error

    def finish(self, timeout=15.0):
        """Before exiting: wait until the recorder and every other subscriber have acknowledged the
        last envelopes and diagnostics (see ManagedNode.flush). After an abandoned run, 4 s: time
        for one repair, as the bridge gives its responses."""
        if not self.context.ok():
            return
        pubs = [self.pub_env, self.pub_diag, self.measured.pub]          # configured: it ran
        self.flush(pubs, timeout if self.partial is None else min(timeout, 4.0))


def main(args=None):
    from .bridge_node import _wants_help, run_node
    if _wants_help(args, __doc__, "monitor_node"):
        return 0
    sys.exit(run_node(MonitorNode, "monitor_node", args, interrupt_code=0))


if __name__ == "__main__":
    main()
