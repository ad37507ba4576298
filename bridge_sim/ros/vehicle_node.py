"""A vehicle node: drives an ``exchange.VehicleEnd`` (its vehicle's component) over topics.

On each WheelKinematics (step n, every wheel) it takes its own wheels' slice, publishes its
VehicleState at step n (eq. 5 contact force completed with the bridge acceleration of step n,
body bounce/pitch/roll), then calls ``step()`` and publishes its WheelContactForces for the
bridge's step n -> n+1. At the last step (n == n_steps, known from the same scenario) it sends
its state only and exits. It waits for ``state_subscribers`` listeners on vehicle_state before
answering step 0, so no state is lost; it exits with an error if the bridge goes away or sends
nothing for ``step_timeout`` s. No physics here.

A vehicle of a coupled train (couplers.py) takes one more round per step: after its free step it
publishes its CouplerState(n) on coupler_states, takes every other coupled vehicle's
CouplerState(n) from there (they may come before its own kinematics), and only then has its
forces of step n (``exchange.VehicleEnd``: free, put_points, give). A coupled vehicle that goes
away or stays silent for ``step_timeout`` s stops it with an error naming that vehicle.

Its node name is ``vehicle_<index>`` (the bridge looks for it by that name).
"""
import struct
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

from ..case import Case
from ..errors import InputError
from ..exchange import Refused
from . import lockstep, messages, topics
from .bridge_node import LockstepError, declare, run_node, vehicle_node_name, _wants_help
from .managed import ManagedNode, PeerLifecycle, index_from_params_files
from bridge_sim_msgs.msg import CouplerState, VehicleState, WheelContactForces, WheelKinematics

PARAMS = {
    "scenario": ("", "Scenario YAML file (the same as the bridge's)."),
    "speed": ("", "Train speed: a string with units ('40 mph') or a number in m/s; empty: the scenario's first."),
    "initial_condition": ("", "Name of the scenario's initial condition; empty: its first."),
    "vehicle_index": (-1, "Index of this node's vehicle in the scenario (train order, from 0)."),
    "vehicle_id": ("", "Id of this node's vehicle (instead of vehicle_index)."),
    "step_timeout": (5.0, "Seconds (wall clock) without kinematics from the bridge before giving up."),
    "match_timeout": (30.0, "Seconds (wall clock) to wait for the bridge's first kinematics and for the state listeners."),
    "state_subscribers": (1, "Subscribers of vehicle_state (e.g. the recorder) to wait for before step 0."),
    "wait_for_recorder": (True, "Before step 0, wait until the recorder (and the bridge) subscribe to contact_forces."),
    "recorder_node": ("recorder", "Name of the recorder node (in this namespace)."),
    "frame_id": ("bridge", "The bridge's TF frame (its frame_id parameter): header.frame_id of this node's messages."),
}


def _read_vehicle(context=None, parameter_overrides=None, **kwargs):
    """The vehicle index from the parameters, read before the node exists (its name carries the index)."""
    probe = Node("vehicle_param_probe", context=context, cli_args=kwargs.get("cli_args"),
                 parameter_overrides=parameter_overrides, start_parameter_services=False, enable_rosout=False,
                 namespace=kwargs.get("namespace"))
    try:
        index = declare(probe, "vehicle_index", -1, PARAMS["vehicle_index"][1])
        vid = declare(probe, "vehicle_id", "", PARAMS["vehicle_id"][1])
        scenario = declare(probe, "scenario", "", PARAMS["scenario"][1])
    finally:
        probe.destroy_node()
    return index, vid, scenario


class VehicleNode(ManagedNode):
    """A vehicle node, a managed node (managed.py): configure loads the case, builds the vehicle's
    component and warms the kernels; it answers kinematics only while active. A refusal (bad
    scenario, vehicle not in it) and a lockstep failure are published on diagnostics (ERROR), where
    the bridge sees them and stops at once, naming this vehicle."""

    DIAG_NAME = "bridge_sim: vehicle"

    def __init__(self, vehicle_index=None, **kwargs):
        if vehicle_index is None:
            index, vid, scenario = _read_vehicle(**kwargs)
            if index < 0 and vid:
                from ..config import load_scenario
                from ..vehicles import build_fleet
                ids = build_fleet(load_scenario(scenario))[0].ids
                if vid not in ids:
                    raise InputError(scenario, "vehicle_id", f"no vehicle {vid!r} in this scenario (vehicles: {', '.join(ids)})")
                index = ids.index(vid)
            if index < 0 and not vid:          # a params file of one node vehicle_<k> (ros2 param dump /vehicle_<k>)
                index = index_from_params_files("vehicle_", "vehicle_index", kwargs.get("cli_args"))
                index = -1 if index is None else index
            if index < 0:
                raise InputError("<parameter>", "vehicle_index", "give vehicle_index (or vehicle_id) of this node's vehicle")
            vehicle_index = index
        super().__init__(vehicle_node_name(vehicle_index), **kwargs)
        self.vehicle_index = vehicle_index
        self.pending = []                  # kinematics taken while inactive (deactivated), answered on activate
        self.pending_couplers = []         # and the other vehicles' coupler states
        self.refusal_listener = lockstep.fq_name(self.get_namespace(), "bridge")
        self.refusal_wait = 15.0           # the bridge may still be starting
        self.autostart_now()

    def configure(self):
        vehicle_index = self.vehicle_index
        p = {k: declare(self, k, d, desc, dynamic=(k == "speed")) for k, (d, desc) in PARAMS.items()}
        self.params = p
        self.case = case = Case(p["scenario"], p["speed"], p["initial_condition"])
        if not 0 <= vehicle_index < len(case.vehicle_ids):
            raise InputError(case.scenario.file, "vehicle_index",
                             f"{vehicle_index} is not a vehicle of this scenario (0..{len(case.vehicle_ids) - 1})")
        if p["vehicle_id"] and p["vehicle_id"] != case.vehicle_ids[vehicle_index]:
            raise InputError(case.scenario.file, "vehicle_id",
                             f"vehicle {vehicle_index} is {case.vehicle_ids[vehicle_index]!r}, not {p['vehicle_id']!r}")
        self.index = v = vehicle_index
        self.vehicle_id = case.vehicle_ids[v]
        self.wheels = case.wheels[v]
        self.end = case.vehicle_end([v])
        s = case.setup
        self.dt, self.N = s.dt, case.n_steps
        qos = topics.lockstep_qos()
        self.pub_forces = self.create_publisher(WheelContactForces, topics.CONTACT_FORCES, qos)
        self.pub_state = self.create_publisher(VehicleState, topics.VEHICLE_STATE, qos)
        self.sub_kin = self.create_subscription(WheelKinematics, topics.WHEEL_KINEMATICS, self._on_kinematics, qos,
                                                raw=True)
        self._publish_forces = lockstep.raw_publisher_fn(self.pub_forces)
        self._publish_state = lockstep.raw_publisher_fn(self.pub_state)
        self._state_count = self.pub_state.handle.get_subscription_count
        self.bridge_state = PeerLifecycle(self, "bridge")       # deactivated: no step timeout runs
        frame = self.frame = p["frame_id"]
        self.kin_in = messages.KinematicsIn(case.vehicle_ids, case.wheel_counts, self.wheels, s.dt, frame)
        nw = case.wheel_counts[v]
        self.forces_out = messages.ForcesOut(self.vehicle_id, v, nw, s.dt, frame)
        self.state_out = messages.StateOut(self.vehicle_id, messages.vehicle_dofs(s.fleet, v), nw, s.dt, frame)
        self.peers = [u for u in self.end.coupled if u != v]     # the other vehicles of its coupled train(s)
        self.waiting_since = None          # when its coupler state of this step went out (waiting for the peers')
        if self.end.coupled:
            slots = {u: self.end.slots(u)[1] for u in self.end.coupled}
            self.pub_couplers = self.create_publisher(CouplerState, topics.COUPLER_STATES, qos)
            self.sub_couplers = self.create_subscription(CouplerState, topics.COUPLER_STATES, self._on_couplers, qos,
                                                         raw=True)
            self._publish_couplers = lockstep.raw_publisher_fn(self.pub_couplers)
            self.couplers_out = messages.CouplerStateOut(self.vehicle_id, v, slots[v], s.dt, frame)
            self.couplers_in = messages.CouplerStatesIn(case.vehicle_ids, slots, s.dt, frame)
            self.points_in = {u: np.zeros((1, len(slots[u]))) for u in self.peers}
        self.step = 0                      # the step whose kinematics are expected next
        self.done = False
        self.error = None
        self.last = time.monotonic()
        self.started = False
        self.seen_bridge = False

    def warm(self):
        """Steps 0, 1 (kinematics decoded in full) and 2 (the fast reader) of this node's hot path on
        a copy of its vehicle, so that numba compiles (or loads) every kernel with the argument
        types of the run now, not inside a step where the bridge's deadline runs."""
        import copy
        c = self.case
        kin = messages.KinematicsOut(c.vehicle_ids, c.wheel_counts, self.dt, self.frame)
        end = copy.deepcopy(self.end)
        for n in (0, 1, 2):
            comp = end.component
            pos = np.zeros(sum(c.wheel_counts))
            pos[self.wheels] = comp.layout.positions(n * self.dt, comp.speeds)[0]
            z = np.zeros(pos.size)
            got, _, k = self.kin_in.read(bytes(kin.fill(n, pos, z, z, z)), n, full=n <= 1)
            cf = end.take(n, k)[0]
            d, v, a = comp.body_state()
            self.state_out.fill(n, d[0, 0], v[0, 0], a[0, 0], cf, pos[self.wheels])
            if n < self.N and self.peers:      # the coupler round, the peers' states read as they come
                self.couplers_out.fill(n, end.free()[self.index][0])
                for u in self.peers:
                    out = messages.CouplerStateOut(c.vehicle_ids[u], u, end.slots(u)[1], self.dt, self.frame)
                    self.couplers_in.read_into(bytes(out.fill(n, np.zeros(out.displacement.size))), u, n,
                                               self.points_in[u])
                    end.put_points(u, n, self.points_in[u])
            if n < self.N:
                self.forces_out.fill(n, end.give()[0], comp.tensile_total)

    def activated(self):
        self.last = time.monotonic()
        pending, self.pending = self.pending, []
        for buf in pending:
            self._on_kinematics(buf)
        pending, self.pending_couplers = self.pending_couplers, []
        for buf in pending:
            self._on_couplers(buf)

    def _on_kinematics(self, buf):
        if self.done:
            return
        if not self.active:
            self.pending.append(bytes(buf))
            return
        n = self.step
        got, pos, kin = self.kin_in.read(buf, n, full=n <= 1)
        reason = kin if pos is None else None
        if reason is not None and 0 <= got < n:        # a repeat of an old step: ignore
            return
        if reason is None and n <= 1:
            # Same scenario, speed and dt on both sides: the wheel positions must agree.
            own = self.component.layout.positions(n * self.dt, self.component.speeds)[0]
            if not np.allclose(pos, own, rtol=0, atol=1e-9 * max(1.0, float(np.abs(own).max()))):
                reason = (f"wrong_step: the bridge's wheel positions at step {n} differ from this node's "
                          f"(different scenario, speed or dt?)")
        if reason is not None:
            self.fail(f"vehicle {self.vehicle_id}: bad kinematics from the bridge: {reason}")
            return
        self.last = time.monotonic()
        end = self.end
        if n and n < end.last and not self.peers and not self._state_count():
            # The hot path: no state of step n to send, so take and give in one call.
            _, forces = end.take_and_give(n, kin)
            self._publish_forces(self.forces_out.fill(n, forces, end.component.tensile_total))
            self.step = n + 1
            return
        cf = end.take(n, kin)[0]
        if n == 0:
            self.started = True
            # Nothing may be lost: a volatile writer only delivers to readers it has matched when it
            # writes, so wait until this node's writers see the bridge and the state listeners.
            p = self.params
            recorder = ({lockstep.fq_name(self.get_namespace(), p["recorder_node"]): "the recorder"}
                        if p["wait_for_recorder"] else {})
            needs = [lockstep.Need(self, self.pub_forces, "subscribers", recorder, count=1 + len(recorder),
                                   what="contact_forces subscribers (the bridge and the recorder)"),
                     lockstep.Need(self, self.pub_state, "subscribers", count=self.params["state_subscribers"],
                                   what="vehicle_state subscribers")]
            if self.peers:                     # every other vehicle of the train, both ways
                ns, ids = self.get_namespace(), self.case.vehicle_ids
                peers = {lockstep.fq_name(ns, vehicle_node_name(u)): f"vehicle {ids[u]} (index {u})" for u in self.peers}
                needs += [lockstep.Need(self, self.pub_couplers, "subscribers", {**peers, **recorder},
                                        what="coupler_states subscribers (the other coupled vehicles, the recorder)"),
                          lockstep.Need(self, self.sub_couplers, "publishers", peers,
                                        what="coupler_states publishers (the other coupled vehicles)")]
            lockstep.wait_for_graph(self.context, needs, self.params["match_timeout"])
        # The state is built and sent only while someone listens (the recorder, a monitor, Foxglove):
        # before step 0 the node has waited for the `state_subscribers` it was told to expect.
        state = None
        if n == 0 or end.finished or self._state_count():
            d, v, a = end.component.body_state()
            state = self.state_out.fill(n, d[0, 0], v[0, 0], a[0, 0], cf, pos)
        if end.finished:
            self._publish_state(state)
            self.done = True
            return
        if self.peers:
            # the coupler round: this vehicle's points out, then the forces once every peer's are in
            self._publish_couplers(self.couplers_out.fill(n, end.free()[self.index][0]))
            if state is not None:
                self._publish_state(state)
            self.waiting_since = time.monotonic()
            self._give_if_complete()
            return
        forces = end.give()
        self._publish_forces(self.forces_out.fill(n, forces[0], end.component.tensile_total))
        if state is not None:
            self._publish_state(state)
        self.step = n + 1

    def _give_if_complete(self):
        """With this vehicle's free step done and every peer's coupler state of the step in: the forces."""
        end = self.end
        if self.waiting_since is None or end.points_due:
            return
        n = self.step
        forces = end.give()
        self._publish_forces(self.forces_out.fill(n, forces[0], end.component.tensile_total))
        self.waiting_since = None
        self.step = n + 1

    def _on_couplers(self, buf):
        """Another coupled vehicle's CouplerState (this node's own come back too: skipped)."""
        if self.done:
            return
        if not self.active:
            self.pending_couplers.append(bytes(buf))
            return
        n = self.step
        v = self.couplers_in.vehicle_of(buf)
        if v == self.index:
            return
        if v is not None:                 # the hot path: a peer node's message, read and checked in one call
            code, got = self.couplers_in.read_into(buf, v, n, self.points_in[v])
            if code == messages.OK:
                self._put_points(v, n, self.points_in[v])
                return
            if code == messages.STEP and 0 <= got < n:     # a repeat of an old step: ignore
                return
        try:
            msg = self.couplers_in.read(buf)
        except (ValueError, struct.error) as e:
            self._warn(f"{messages.WRONG_SIZE}: malformed CouplerState ({e})")
            return
        if msg.vehicle_index == self.index and msg.vehicle_id == self.vehicle_id or 0 <= msg.step < n:
            return
        reason = messages.check_coupler_state(msg, n, self.case.vehicle_ids, self.couplers_in.slots)
        if reason is not None:
            self._warn(reason)
            return
        self._put_points(msg.vehicle_index, msg.step, messages.f64(msg.displacement)[None])

    def _put_points(self, v, step, values):
        try:
            self.end.put_points(v, step, values)
        except Refused as e:
            self._warn(str(e))
            return
        self._give_if_complete()

    def _warn(self, reason):
        self.get_logger().warn(f"vehicle {self.vehicle_id}: rejected a coupler state: {reason}")

    @property
    def component(self):
        """This vehicle's component (the exchange's vehicle end drives it)."""
        return self.end.component

    @component.setter
    def component(self, component):
        self.end.component = component

    def tick(self):
        if self.done or not self.active:
            return
        if self.waiting_since is not None:
            self._check_peers(time.monotonic() - self.waiting_since)
            return
        idle = time.monotonic() - self.last
        if idle < lockstep.SLICE:
            return
        limit = self.params["step_timeout"] + (0.0 if self.started else self.params["match_timeout"])
        bridges = self.sub_kin.get_publisher_count()
        self.seen_bridge = self.seen_bridge or bridges > 0
        if self.seen_bridge and bridges == 0:
            self.fail(f"vehicle {self.vehicle_id}: the bridge went away while this vehicle waited for step {self.step}")
        elif not self.bridge_state.active:         # the bridge holds the lockstep (inactive): no time counts
            self.last = time.monotonic()
        elif idle > limit:
            self.fail(f"vehicle {self.vehicle_id}: no kinematics for step {self.step} from the bridge within {limit:g} s")

    def _check_peers(self, idle):
        """While this vehicle waits for coupler states: a peer that went away, or stayed silent too long."""
        if idle < lockstep.SLICE:
            return
        due = self.end.points_due
        ids, ns = self.case.vehicle_ids, self.get_namespace()
        if self.sub_couplers.get_publisher_count() < len(self.end.coupled):
            seen = {lockstep.fq_name(i.node_namespace, i.node_name)
                    for i in self.get_publishers_info_by_topic(self.sub_couplers.topic_name)}
            gone = [u for u in due if lockstep.fq_name(ns, vehicle_node_name(u)) not in seen]
            if gone:
                self.fail(f"vehicle {self.vehicle_id}: vehicle {', '.join(self._peer(u) for u in gone)} went away "
                          f"while this vehicle waited for its coupler state of step {self.step}")
                return
        limit = self.params["step_timeout"]
        if idle > limit:
            self.fail(f"vehicle {self.vehicle_id}: no coupler state for step {self.step} from vehicle "
                      f"{', '.join(self._peer(u) for u in due)} within {limit:g} s")

    def _peer(self, u):
        return f"{self.case.vehicle_ids[u]} (index {u}, node {vehicle_node_name(u)})"

    def fail(self, text):
        self.error = text
        self.done = True
        self.get_logger().error(text)
        self.publish_status(DiagnosticStatus.ERROR, text, {"step": self.step, "error": text})

    def finish(self, timeout=15.0):
        """Flush both publishers (see BridgeNode.finish); after a failure only the diagnostics, briefly."""
        pubs = (self.pub_forces, self.pub_state) + ((self.pub_couplers,) if self.peers else ())
        if self.error is not None:
            pubs, timeout = (self.pub_diag,), min(timeout, 1.0)
        self.flush(pubs, timeout)

    def run(self, loop=None):
        loop = loop or lockstep.Loop(self.context, [self])
        if not self.wait_active(loop):
            if not self.context.ok():
                raise LockstepError(f"vehicle {self.vehicle_index}: shut down before it was activated")
            return
        c0 = None

        def tick():
            nonlocal c0
            if c0 is None and self.started:
                c0 = time.process_time()
            self.tick()
        loop.spin_until(lambda: self.done, tick=tick)
        if c0 is not None and self.step:
            self.get_logger().info(f"{self.step} steps, cpu {1e6 * (time.process_time() - c0) / self.step:.0f} us/step")
        if not self.context.ok():
            raise LockstepError(f"vehicle {self.vehicle_id}: shut down at step {self.step}")
        self.finish()
        if self.error:
            raise LockstepError(self.error)


def main(args=None):
    if _wants_help(args, __doc__, "vehicle_node"):
        return 0
    sys.exit(run_node(VehicleNode, "vehicle_node", args))
