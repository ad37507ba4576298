"""The bridge node: drives the case's ``exchange.Exchange`` (one speed) over topics, in lockstep.

Step n (docs/ros.md):
1. publish WheelKinematics for step n (one broadcast message, every wheel);
2. wait until the WheelContactForces of step n from every expected vehicle are in (bad ones are
   rejected, counted in /diagnostics and never integrated);
3. integrate n -> n+1, publish /clock and BridgeResponse for n+1 (just after the next step's
   WheelKinematics, which is on the critical path).
After the last step N it publishes WheelKinematics(N) (the vehicles publish their last state and
exit), BridgeResponse(N) (== BridgeModel.n_steps: the end marker for the monitor and recorder),
a final DiagnosticArray, and exits. It starts only when every expected vehicle node, the monitor
and the recorder have matched; a vehicle that stops answering stops it within ``step_timeout``
with an error naming the vehicle and the step (exit code 1).

No physics here: the node translates messages to calls of the exchange (docs/architecture.md,
"The one step"), which owns the step; vehicles not run as nodes are driven here through the same
``exchange.VehicleEnd`` a vehicle node uses.
"""
import struct
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from ..case import Case, find_ic, parse_speed  # noqa: F401  (the nodes' case; parse_speed, find_ic re-exported)
from ..errors import InputError, SimulationError
from ..exchange import OUT_OF_RANGE, Refused
from . import lockstep, messages, topics
from .managed import ManagedNode, declare  # noqa: F401  (declare: re-exported for the other nodes)
from bridge_sim_msgs.msg import (BridgeModel, BridgeResponse, CouplerState, VehicleState, WheelContactForces,
                                 WheelKinematics)

DIAG_NAME = "bridge_sim: lockstep"


class LockstepError(RuntimeError):
    """The lockstep cannot go on (a vehicle stopped answering, a peer is missing...)."""


# ---------------------------------------------------------------- shared by the nodes
def vehicle_node_name(index):
    return f"vehicle_{index}"


# ---------------------------------------------------------------- the node
class BridgeNode(ManagedNode):
    """The bridge node, a managed node (managed.py): configure loads the case and warms the kernels,
    activate starts the lockstep (once every peer has matched), deactivate holds it."""

    DIAG_NAME = DIAG_NAME
    PUBLISHES_DIAGNOSTICS = False          # its own publisher, made in configure (absolute_diagnostics)

    def __init__(self, node_name="bridge", **kwargs):
        super().__init__(node_name, **kwargs)
        self.exchange = None
        self.error = None
        self.held = False
        # Refusals and failures of the vehicle nodes (their ERROR diagnostics) stop the run at once.
        self.sub_diag = self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag,
                                                 topics.diagnostics_qos())
        self.autostart_now()

    def configure(self):
        p = {}
        p["scenario"] = declare(self, "scenario", "", "Scenario YAML file (bridge, trains, speeds, solver).")
        p["speed"] = declare(self, "speed", "", "Train speed: a string with units ('40 mph') or a number in m/s; "
                             "empty: the scenario's first speed.", dynamic=True)
        p["initial_condition"] = declare(self, "initial_condition", "",
                                         "Name of the scenario's initial condition; empty: its first.")
        p["expected_vehicles"] = declare(self, "expected_vehicles", Parameter.Type.STRING_ARRAY,
                                         "Vehicles (ids or indices) that run as vehicle nodes; 'all' (default) or "
                                         "'none'. The others are integrated inside this node (same component code).")
        p["wait_for_monitor"] = declare(self, "wait_for_monitor", True, "Do not start before the monitor node matched.")
        p["wait_for_recorder"] = declare(self, "wait_for_recorder", True, "Do not start before the recorder node matched.")
        p["monitor_node"] = declare(self, "monitor_node", "monitor", "Name of the monitor node (in this namespace).")
        p["recorder_node"] = declare(self, "recorder_node", "recorder", "Name of the recorder node (in this namespace).")
        p["wait_for_nodes"] = declare(self, "wait_for_nodes", Parameter.Type.STRING_ARRAY,
                                      "Further nodes (names in this namespace) that must subscribe to "
                                      "bridge_response before the run starts.")
        p["match_timeout"] = declare(self, "match_timeout", 30.0, "Seconds (wall clock) to wait for every peer to match.")
        p["step_timeout"] = declare(self, "step_timeout", 5.0,
                                    "Seconds (wall clock) to wait for every vehicle's forces of one step.")
        p["clock_topic"] = declare(self, "clock_topic", topics.CLOCK,
                                   "Topic of the simulated clock (rosgraph_msgs/Clock); remappable too.")
        p["publish_clock"] = declare(self, "publish_clock", True, "Publish the simulated time on clock_topic.")
        p["state_subscribers"] = declare(self, "state_subscribers", 1,
                                         "Subscribers of vehicle_state to wait for before step 0, when some "
                                         "vehicles are integrated inside this node (see expected_vehicles).")
        p["diagnostics_period"] = declare(self, "diagnostics_period", 1000,
                                          "Publish lockstep diagnostics every this many steps (and on every rejection).")
        p["frame_id"] = declare(self, "frame_id", "bridge", "TF frame of the bridge (header.frame_id of every "
                                "message): x along the track, y lateral towards the far plane, z up.")
        p["world_frame"] = declare(self, "world_frame", "world", "Parent frame of the static transform published "
                                   "on /tf_static (world_frame -> frame_id); empty: none.")
        p["frame_pose"] = declare(self, "frame_pose", [0.0, 0.0, 0.0, 0.0], "[x, y, z (m), yaw (rad)] of the "
                                  "bridge frame in world_frame.")
        p["absolute_diagnostics"] = declare(self, "absolute_diagnostics", False, "Publish diagnostics on "
                                            "/diagnostics (where diagnostic_aggregator and dashboards look) instead "
                                            "of diagnostics in this node's namespace.")
        self.params = p
        self.case = case = Case(p["scenario"], p["speed"], p["initial_condition"])
        s = case.setup
        V = len(case.vehicle_ids)
        exp = p["expected_vehicles"] or ["all"]
        if [e.strip().lower() for e in exp] == ["all"]:
            remote = list(range(V))
        elif [e.strip().lower() for e in exp] in (["none"], [""]):
            remote = []
        else:
            remote = sorted({case.vehicle_index(e) for e in exp})
        self.remote = remote
        self.local = [v for v in range(V) if v not in remote]
        self.exchange = case.exchange()
        self.local_end = case.vehicle_end(self.local) if self.local else None
        split = [] if self.local_end is None else [v for v in self.local_end.coupled if v not in self.local]
        if split:
            raise InputError(case.scenario.file, "expected_vehicles",
                             f"vehicles {', '.join(case.vehicle_ids[v] for v in split)} of a coupled train run as "
                             f"vehicle nodes and others of it inside the bridge node; run every vehicle of a coupled "
                             f"train as a node, or every one inside the bridge node")
        self.dt, self.N = s.dt, case.n_steps

        qos = topics.lockstep_qos()
        self.pub_kin = self.create_publisher(WheelKinematics, topics.WHEEL_KINEMATICS, qos)
        self.pub_resp = self.create_publisher(BridgeResponse, topics.BRIDGE_RESPONSE, qos)
        self.pub_model = self.create_publisher(BridgeModel, topics.BRIDGE_MODEL, topics.latched_qos())
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.diagnostics_topic(p["absolute_diagnostics"]),
                                              topics.diagnostics_qos())
        self.pub_clock = (self.create_publisher(Clock, p["clock_topic"], topics.clock_qos())
                          if p["publish_clock"] else None)
        self.pub_state = (self.create_publisher(VehicleState, topics.VEHICLE_STATE, qos) if self.local else None)
        self.sub_forces = self.create_subscription(WheelContactForces, topics.CONTACT_FORCES, self._on_forces, qos,
                                                   raw=True)
        raw = lockstep.raw_publisher_fn
        self._publish_kin, self._publish_resp = raw(self.pub_kin), raw(self.pub_resp)
        self._resp_count = self.pub_resp.handle.get_subscription_count
        self._publish_clock = raw(self.pub_clock) if self.pub_clock else None
        self._publish_state = raw(self.pub_state) if self.pub_state else None

        frame = self.frame = p["frame_id"]
        self.kin_out = messages.KinematicsOut(case.vehicle_ids, case.wheel_counts, s.dt, frame)
        self.forces_in = messages.ForcesIn(case.vehicle_ids, case.wheel_counts, s.dt, frame)
        self.resp_out = messages.ResponseOut(s.model, s.dt, frame)
        self.clock_out = messages.ClockOut(s.dt)
        self.inbox = [np.zeros((1, c)) for c in case.wheel_counts]     # each vehicle's forces, as read
        self.is_remote = np.zeros(V, bool)
        self.is_remote[remote] = True
        self.rejected = {k: 0 for k in messages.REJECT_KINDS}
        self.out_of_range = 0
        self.last_rejection = ""
        self.deadline = None
        self.done = False
        self.error = None
        self.tensile = np.zeros(V, np.int64)
        if self.local:
            fl = s.fleet
            self.local_wheels = np.concatenate([np.arange(case.wheels[v].start, case.wheels[v].stop) for v in self.local])
            self.local_offsets = [int(k) for k in np.cumsum([0] + [case.wheel_counts[v] for v in self.local])[:-1]]
            self.local_state = [messages.StateOut(case.vehicle_ids[v], messages.vehicle_dofs(fl, v),
                                                  case.wheel_counts[v], s.dt, frame) for v in self.local]
        self.model_msg = messages.bridge_model_msg(s.model, s.fleet, s.dt, self.N, frame, s.layout)
        messages.set_stamp(self.model_msg.header, 0, s.dt)
        self.pub_model.publish(self.model_msg)
        self.pub_tf = None
        if p["world_frame"]:
            tf = messages.static_transform(p["world_frame"], frame, p["frame_pose"])
            if tf is not None:
                self.pub_tf = self.create_publisher(type(tf), topics.TF_STATIC, topics.latched_qos())
                self.pub_tf.publish(tf)
        ns = self.get_namespace()
        self._vehicle_nodes = {lockstep.fq_name(ns, vehicle_node_name(v)): v for v in self.remote}
        # A coupled train's nodes wait for each other's CouplerState before their forces: the last
        # step each sent one (read only to name a silent one when the step deadline passes).
        slots = {v: c for v, c in case.coupled().items() if v in remote}
        self.coupler_seen = dict.fromkeys(slots, -1)
        if slots:
            self.couplers_in = messages.CouplerStatesIn(case.vehicle_ids, slots, s.dt, frame)
            self._coupler_row = {v: np.zeros((1, len(c))) for v, c in slots.items()}
            self.sub_couplers = self.create_subscription(CouplerState, topics.COUPLER_STATES, self._on_coupler_state,
                                                         qos, raw=True)

    def warm(self):
        """One step of this node's hot path, on copies of the exchange and the local vehicles, so that
        numba compiles (or loads) every kernel with the very argument types of the run now, not
        inside step 0 -> 1 where the step deadline runs: the wheel kinematics, the forces reader of
        every vehicle node, the force bound, the bridge step, the finiteness check, the response map."""
        import copy
        keep = {id(self.exchange.model): self.exchange.model}        # the model is only read: not copied
        ex = copy.deepcopy(self.exchange, keep)
        local = copy.deepcopy(self.local_end, keep) if self.local else None
        static = self.case.setup.fleet.static_force
        for n in (0, 1):
            w, wd, wdd = ex.kinematics()
            pos = ex.positions()[0]
            self.kin_out.fill(n, pos, w[0], wd[0], wdd[0])
            if local is not None:
                local.take(n, ex.kinematics_at(self.local_wheels))
                local.component.body_state()
                forces = local.give()
                for veh, k in zip(self.local, self.local_offsets):
                    sl = self.case.wheels[veh]
                    ex.put(veh, n, forces[:, k:k + sl.stop - sl.start])
            for v in self.remote:
                nw = self.case.wheel_counts[v]
                buf = bytes(messages.ForcesOut(self.case.vehicle_ids[v], v, nw, self.dt, self.frame).fill(
                    n, static[self.case.wheels[v]], 0))
                inbox = np.zeros((1, nw))
                self.forces_in.read_into(buf, v, n, inbox)
                ex.put(v, n, inbox)
            if n + 1 < self.N:
                ex.advance()
            self.resp_out.fill(n + 1, ex.displacement, ex.response_rates)
            self.clock_out.fill(n + 1)
        from ..exchange import within
        one = np.ones(1)                   # the force bound's check on a decoded message (1-D)
        within(np.zeros(1), one)

    def activated(self):
        if (self.exchange is not None and self.deadline is not None) or self.held:
            self._diagnostics(DiagnosticStatus.OK, f"active again at step {self.step}")
        if self.held:                  # deactivated mid-run: go on with the step that was held
            self.held = False
            self._request(self.params["step_timeout"])

    def deactivated(self):
        if self.exchange is not None:      # (vehicles see the transition_event and stop their step timeouts)
            self._diagnostics(DiagnosticStatus.OK, f"inactive: no further step is requested (at step {self.step})")

    def _on_diag(self, msg):
        """A vehicle node's ERROR (its refusal of the scenario, or its lockstep failure) ends the run."""
        if self.done or self.exchange is None:
            return
        for st in msg.status:
            v = self._vehicle_nodes.get(st.hardware_id)
            if v is not None and st.level == DiagnosticStatus.ERROR:
                self.fail(f"vehicle {self.case.vehicle_ids[v]} (index {v}, node {vehicle_node_name(v)}) "
                          f"failed: {st.message}")
                return

    @property
    def component(self):
        """The bridge component the exchange steps."""
        return self.exchange.bridge

    @component.setter
    def component(self, bridge):
        self.exchange.bridge = bridge

    @property
    def step(self):
        """The step the lockstep is at: its kinematics are out, its forces awaited."""
        return self.exchange.step

    # ------------------------------------------------------------ graph
    def needs(self):
        """Graph conditions for the start: vehicle nodes, monitor, recorder, further listeners."""
        ns = self.get_namespace()
        vehicles = {lockstep.fq_name(ns, vehicle_node_name(v)): f"vehicle {self.case.vehicle_ids[v]} (index {v})"
                    for v in self.remote}
        listeners = {}
        p = self.params
        if p["wait_for_monitor"]:
            listeners[lockstep.fq_name(ns, p["monitor_node"])] = "the monitor"
        if p["wait_for_recorder"]:
            listeners[lockstep.fq_name(ns, p["recorder_node"])] = "the recorder"
        for extra in p["wait_for_nodes"] or []:
            if extra.strip():
                listeners[lockstep.fq_name(ns, extra.strip())] = f"node {extra.strip()}"
        # The recorder takes every topic: each of this node's lockstep writers must have matched it
        # before step 0, or its first messages go to nobody (matching is per writer and reader).
        recorder = ({lockstep.fq_name(ns, p["recorder_node"]): "the recorder"} if p["wait_for_recorder"] else {})
        needs = [lockstep.Need(self, self.pub_kin, "subscribers", {**vehicles, **recorder}, what="kinematics subscriptions"),
                 lockstep.Need(self, self.sub_forces, "publishers", vehicles, what="vehicle publishers"),
                 lockstep.Need(self, self.pub_resp, "subscribers", listeners, what="response subscriptions")]
        if self.pub_clock is not None and recorder:
            needs.append(lockstep.Need(self, self.pub_clock, "subscribers", recorder, what="clock subscriptions"))
        if self.local:
            needs.append(lockstep.Need(self, self.pub_state, "subscribers", count=p["state_subscribers"],
                                       what="vehicle_state subscribers"))
        return needs

    # ------------------------------------------------------------ lockstep
    def begin(self):
        """Publish step 0 and ask the vehicles for its forces."""
        self._publish_response(0)
        self._diagnostics(DiagnosticStatus.OK, "started")
        # The vehicles may still be waiting for their state listeners before step 0.
        self._request(self.params["step_timeout"] + self.params["match_timeout"])
        if self.exchange.complete:      # nothing to wait for (every vehicle is inside this node)
            self._advance()

    def _request(self, timeout):
        """Publish the kinematics of the exchange's step; the local vehicles answer at once."""
        ex = self.exchange
        n = ex.step
        w, wd, wdd = ex.kinematics()
        pos = ex.positions()               # (1, n_w), as the kinematics: the fill takes the rows as they are
        self._publish_kin(self.kin_out.fill(n, pos, w, wd, wdd))
        if self.local:
            self._step_local(n, pos[0])
        self.deadline = time.monotonic() + timeout

    def _step_local(self, n, pos):
        end, ex = self.local_end, self.exchange
        cf = end.take(n, ex.kinematics_at(self.local_wheels))[0]
        d, v, a = end.component.body_state()
        for j, (veh, out) in enumerate(zip(self.local, self.local_state)):
            sl = self.case.wheels[veh]
            k = self.local_offsets[j]
            self._publish_state(out.fill(n, d[0, j], v[0, j], a[0, j], cf[k:k + sl.stop - sl.start], pos[sl]))
        if not end.finished:
            forces = end.give()
            for veh, k in zip(self.local, self.local_offsets):
                sl = self.case.wheels[veh]
                try:
                    ex.put(veh, n, forces[:, k:k + sl.stop - sl.start])
                except Refused as e:
                    self.fail(f"vehicle {self.case.vehicle_ids[veh]} inside the bridge node: {e}")
                    return

    def _on_forces(self, buf):
        if self.done:
            return
        ex = self.exchange
        # The hot path: a vehicle node's message, in the run, not yet answered, read and checked in one call.
        v = self.forces_in.vehicle_of(buf)
        if v is not None and self.deadline is not None and self.is_remote[v] and not ex.got[v]:
            code, tensile = self.forces_in.read_into(buf, v, ex.step, self.inbox[v])
            if code == messages.OK:
                self.tensile[v] = tensile
                try:
                    waiting = ex.put(v, ex.step, self.inbox[v])
                except Refused as e:           # e.g. forces beyond the bound of the static load
                    self._reject(str(e))
                    return
                if waiting == 0:
                    self._advance()
                return
        # Anything else is decoded in full, and a reason found for rejecting it.
        try:
            msg = self.forces_in.read(buf)
        except (ValueError, struct.error) as e:
            self._reject(f"{messages.WRONG_SIZE}: malformed WheelContactForces ({e})")
            return
        if self.deadline is None:
            self._reject(f"{messages.WRONG_STEP}: forces for step {msg.step} before the run started")
            return
        reason = messages.check_forces(msg, ex.step, self.case.vehicle_ids, self.case.wheel_counts)
        i = msg.vehicle_index
        if reason is None and not self.is_remote[i]:
            reason = f"{messages.UNKNOWN_VEHICLE}: vehicle {msg.vehicle_id} is integrated inside the bridge node"
        if reason is not None:
            self._reject(reason)
            return
        try:
            waiting = ex.put(i, msg.step, messages.f64(msg.force))
        except Refused as e:
            self._reject(str(e))
            return
        self.tensile[i] = msg.tensile_count
        if waiting == 0:
            self._advance()

    def _on_coupler_state(self, buf):
        v = self.couplers_in.vehicle_of(buf)
        if v is not None:
            code, got = self.couplers_in.read_into(buf, v, self.exchange.step, self._coupler_row[v])
            if code != messages.LAYOUT:
                self.coupler_seen[v] = max(self.coupler_seen[v], got)

    def _reject(self, reason):
        kind = messages.kind_of(reason)
        if kind == OUT_OF_RANGE:       # the exchange's force bound: its own counter (rejected_* keys are fixed)
            self.out_of_range += 1
        else:
            self.rejected[kind] += 1
        self.last_rejection = reason
        self.get_logger().warn(f"rejected: {reason}")
        self._diagnostics(DiagnosticStatus.WARN, "rejected a message")

    def _advance(self):
        """Integrate with the forces in; request the next step (a loop, not a recursion, for the
        case where every vehicle is inside this node and nothing is awaited)."""
        ex = self.exchange
        while True:
            try:
                ex.advance()
            except SimulationError as e:
                self.fail(str(e))
                return
            n = ex.step
            if n >= self.N:
                # Final kinematics: the vehicles publish their last state and finish; nothing is awaited.
                self._request(0.0)
                self.deadline = None
                self.done = True
                self._publish_response(n)
                return
            # The next request first (the vehicles work on it meanwhile), then /clock and the response.
            if self.active:
                self._request(self.params["step_timeout"])
            else:                      # deactivated: the step is held until activated again
                self.held, self.deadline = True, None
            self._publish_response(n)
            if n % self.params["diagnostics_period"] == 0:
                self._diagnostics(DiagnosticStatus.OK, "running")
            if self.held or not ex.complete:
                return

    def _publish_response(self, n):
        if self._publish_clock is not None:
            self._publish_clock(self.clock_out.fill(n))
        if self._resp_count() or n == 0 or n >= self.N:    # nobody listening: skip the response's linear map
            self._publish_resp(self.resp_out.fill(n, self.exchange.displacement, self.exchange.response_rates))

    def tick(self):
        """Deadline check, after every wake-up of the loop."""
        if self.deadline is not None and not self.done and time.monotonic() > self.deadline:
            missing = [f"{self.case.vehicle_ids[v]} (index {v}, node {vehicle_node_name(v)})"
                       for v in self.remote if not self.exchange.got[v]]
            timeout = self.params["step_timeout"] + (self.params["match_timeout"] if self.step == 0 else 0.0)
            silent = [f"{self.case.vehicle_ids[v]} (index {v}, node {vehicle_node_name(v)})"
                      for v, seen in self.coupler_seen.items() if seen < self.step]
            note = (f" (coupled train: no coupler state for step {self.step} from vehicle {', '.join(silent)})"
                    if silent else "")
            self.fail(f"vehicle {', '.join(missing)} sent no contact forces for step {self.step} within {timeout:g} s"
                      + note)

    def fail(self, text):
        self.error = text
        self.done = True
        self.deadline = None
        self.get_logger().error(text)
        self._diagnostics(DiagnosticStatus.ERROR, text)

    def finish(self, timeout=15.0):
        """Flush every reliable publisher (so the last messages reach everyone, a lost sample's
        repair included: Fast DDS repairs at its next heartbeat, up to 3 s) and report. After a
        failure only the diagnostics (1 s), the responses and the model (4 s, one repair) are
        flushed: a dead peer never acknowledges."""
        # the model and tf_static too: latched, sent once, and a recorder that lost the model on
        # the way (repaired at a heartbeat) cannot tell the final step without it
        pubs = (self.pub_resp, self.pub_kin, self.pub_clock, self.pub_diag, self.pub_state, self.pub_model, self.pub_tf)
        waits = (timeout,) * len(pubs)
        if self.error is None:
            self._diagnostics(DiagnosticStatus.OK, f"finished at step {self.step}")
        else:
            # the diagnostics briefly; the responses and the model long enough for one repair of a
            # lost sample (their listeners, the monitor and the recorder, are alive: they end on the ERROR)
            pubs = (self.pub_diag, self.pub_resp, self.pub_model)
            waits = (min(timeout, 1.0), min(timeout, 4.0), min(timeout, 4.0))
            self._tell_listeners()
        self.flush(pubs, waits)

    def _tell_listeners(self, wait=5.0):
        """After a failure: wait (up to `wait` s) until the monitor and the recorder listen on
        diagnostics (a fast failure may come before they matched), then say it again, so that they
        end too instead of waiting for a run that will not come."""
        p, ns = self.params, self.get_namespace()
        want = {lockstep.fq_name(ns, p[k + "_node"]) for k in ("monitor", "recorder") if p["wait_for_" + k]}
        end = time.monotonic() + wait
        while want and time.monotonic() < end and self.context.ok():
            have = {lockstep.fq_name(i.node_namespace, i.node_name)
                    for i in self.get_subscriptions_info_by_topic(self.pub_diag.topic_name)}
            if want <= have:
                break
            time.sleep(0.05)
        self._diagnostics(DiagnosticStatus.ERROR, self.error)

    def _diagnostics(self, level, message):
        st = DiagnosticStatus(level=level, name=DIAG_NAME, message=message,
                              hardware_id=lockstep.fq_name(self.get_namespace(), self.get_name()))
        tensile = int(self.tensile.sum() + (self.local_end.component.tensile_steps.sum() if self.local else 0))
        case = getattr(self, "case", None)                  # None before configure (a refused scenario)
        rails = None if case is None else case.setup.rails
        vals = {"step": self.step, "n_steps": self.N, "tensile_contact_steps": tensile,
                "rejected_total": sum(self.rejected.values()) + self.out_of_range,
                **{f"rejected_{k}": c for k, c in self.rejected.items()},
                "forces_out_of_range": self.out_of_range,
                "last_rejection": self.last_rejection, "error": self.error or "",
                # the track's realisation (seed, PSD, band): recorded with every diagnostics message
                "track_irregularity": "" if rails is None else rails.descriptions[0]}
        st.values = [KeyValue(key=k, value=str(v)) for k, v in vals.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.frame_id = self.params["frame_id"]
        messages.set_stamp(arr.header, self.step, self.dt)         # simulated time, as every other stamp
        self.pub_diag.publish(arr)

    # ------------------------------------------------------------ standalone
    def run(self, loop=None):
        """Match, run every step, flush. Raises LockstepError / MatchTimeout on failure."""
        loop = loop or lockstep.Loop(self.context, [self])
        if not self.wait_active(loop):
            if not self.context.ok():
                raise LockstepError("shut down before the run was activated")
            return
        t0 = time.monotonic()
        try:
            lockstep.wait_for_graph(self.context, self.needs(), self.params["match_timeout"], spin=loop.spin_once,
                                    abort=lambda: self.error)
        except lockstep.MatchTimeout as e:
            if self.error is None:     # tell the monitor and the recorder, which then end too
                self.fail(str(e))
            self.finish()
            raise
        t1, c1 = time.monotonic(), time.process_time()
        self.begin()
        loop.spin_until(lambda: self.done, tick=self.tick)
        t2, c2 = time.monotonic(), time.process_time()
        self.cpu_per_step = 1e6 * (c2 - c1) / max(self.step, 1)        # µs, the lockstep loop only
        self.get_logger().info(f"matched in {t1 - t0:.2f} s; {self.step} steps in {t2 - t1:.2f} s "
                               f"({self.step / max(t2 - t1, 1e-9):.0f} steps/s, cpu {self.cpu_per_step:.0f} us/step)")
        self.wall_times = (t1 - t0, t2 - t1)
        if not self.context.ok():
            raise LockstepError(f"shut down at step {self.step}")
        self.finish()
        if self.error:
            raise LockstepError(self.error)


def run_node(cls, name, args=None, interrupt_code=130, **node_kwargs):
    """main() of a bridge_sim node: init, run, clean exit; 0 ok, 1 lockstep/graph error (or run()
    reporting failure), 2 bad input or a bad parameter, `interrupt_code` on Ctrl-C."""
    import rclpy
    from rclpy.exceptions import NameValidationException, ParameterException
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = cls(**node_kwargs)
        code = 1 if node.run() else 0
    except InputError as e:
        print(f"{name}: error: {e}", file=sys.stderr)
        code = 2
    except (ParameterException, NameValidationException) as e:     # e.g. rate:=2 for a float parameter
        print(f"{name}: error: <parameter>: {' '.join(str(e).split())}", file=sys.stderr)
        code = 2
    except (LockstepError, lockstep.MatchTimeout, lockstep.PublishError, SimulationError) as e:
        print(f"{name}: error: {e}", file=sys.stderr)
        code = 1
    except lockstep.RCLError as e:     # a publish outside the loop (begin, finish, diagnostics)
        if "publish" not in str(e).lower():
            raise
        print(f"{name}: error: {lockstep.publish_error(e, node)}", file=sys.stderr)
        code = 1
    except KeyboardInterrupt:
        # a node that had to stop short of its run's end (the monitor's partial impact.csv) says so
        code = 1 if getattr(node, "partial", None) else interrupt_code
    finally:
        if node is not None:
            if hasattr(node, "close"):
                node.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


def main(args=None):
    if _wants_help(args):
        return 0
    sys.exit(run_node(BridgeNode, "bridge_node", args))


def _wants_help(args, doc=__doc__, exe="bridge_node",
                usage="-p scenario:=FILE [-p speed:='40 mph'] [-p initial_condition:=NAME]"):
    """-h / --help before --ros-args: print the node's usage and docstring (main() then returns 0)."""
    argv = sys.argv[1:] if args is None else list(args)
    ros = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    if any(a in ("-h", "--help") for a in argv[:ros]):
        print(f"usage: {exe} --ros-args {usage} "
              f"[--params-file config/ros/{exe}.yaml] [-r __ns:=/NS]\n\n{doc.strip()}\n\nParameters: see docs/ros.md.")
        return True
    return False
