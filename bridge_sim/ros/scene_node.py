"""The scene node: a picture of the run for 3-D tools (Foxglove, RViz).

Input: the latched BridgeModel (geometry, ids, frame), BridgeResponse (joint displacements,
member stresses), ImpactEnvelope (impacts, for ``colour_by: impact``) and VehicleState (wheel
positions, bounce, pitch, roll). Output, at the first step of every 1/``rate`` s of simulated time
and at the final step, stamped with the response's simulated time in the BridgeModel's frame:

* ``markers`` (visualization_msgs/MarkerArray): namespace ``members``, one LINE_LIST of every
  member, each segment coloured by the member's current stress or by its impact / AREMA limit;
  namespace ``vehicles``, one CUBE per vehicle, id = vehicle index;
* ``vehicle_<i>/pose`` (geometry_msgs/PoseStamped): the centre and attitude of vehicle i's box.

A frame of step n is drawn from the response of step n and every vehicle's state of step n, never
another step's: it waits (in step order) until they are all in (a state DDS is still repairing may
come seconds after later responses). The wait is bounded: a frame whose states are not in once
the responses are ``frame_wait_steps`` steps past it, or when more than ``max_pending`` frames
wait, or ``end_wait`` s (wall clock) after the final step, is dropped, counted and reported on
``diagnostics`` (WARN), as is a frame whose response never came. A frame is dropped at once when
every vehicle it lacks has sent a later state: each vehicle's states come in order, so the missing
one was lost. States are held only for frame steps (those waiting, and at most ``max_pending``
ahead of the responses), and only frame steps' messages are decoded (the others are taken raw and
their step read from the CDR bytes).

The geometry and colours are ``bridge_sim.scene``'s; this node only fills messages. Its
subscriptions keep the last ``depth`` messages (reliable, keep last), so a slow scene never holds
the lockstep back (one starved of CPU loses the oldest: their frames are dropped, counted). It is a managed node (managed.py): configure reads the parameters and creates
the endpoints, it draws only while active, cleanup forgets the run; ``autostart`` (default true)
configures and activates it at start-up. It ends after the final step (BridgeModel.n_steps).
"""
import functools
import math
import struct
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from .. import scene
from ..errors import InputError
from . import cdr, topics
from .managed import ManagedNode, declare

COLOUR_BY = ("stress", "impact")


class SceneNode(ManagedNode):
    """The scene node, a managed node (managed.py): configure reads the parameters and creates the
    endpoints; frames are drawn only while active."""

    DIAG_NAME = "bridge_sim: scene"

    def __init__(self, node_name="scene", **kwargs):
        super().__init__(node_name, **kwargs)
        self.done = False
        self.autostart_now()

    def configure(self):
        d = lambda *a: declare(self, *a)  # noqa: E731
        self.rate = d("rate", 10.0, "Frames per second of simulated time (and always the final step).")
        self.colour_by = d("colour_by", "stress", "Colour the members by 'stress' (coolwarm, compression blue) "
                           "or by 'impact' (impact / AREMA limit, green to red).")
        self.deflection_scale = d("deflection_scale", 100.0, "Draw joints displaced by this many times their "
                                  "displacement.")
        self.line_width = d("line_width", 0.15, "Width of the member lines (m).")
        self.stress_scale = d("stress_scale", 0.0, "Stress (Pa) drawn at full colour; 0: the largest |stress| "
                              "seen so far.")
        depth = d("depth", 1000, "Depth of the input subscriptions (reliable, keep last: a scene starved of "
                  "CPU loses the oldest, and the frames they belong to are dropped, counted).")
        self.exit_at_end = d("exit_at_end", True, "Stop after the final step.")
        self.wait_for_subscribers = d("wait_for_subscribers", 0, "Skip frames until markers has this many "
                                      "subscribers (e.g. 1 for the recorder); the lockstep is never held.")
        self.frame_wait_steps = d("frame_wait_steps", 5000, "A frame waits for its vehicles' states of its own "
                                  "step until the responses are this many steps past it; then it is dropped "
                                  "(counted on diagnostics), never drawn with other steps' states.")
        self.max_pending = d("max_pending", 250, "Frames that may wait for their vehicles' states at once (and "
                             "frame steps whose states are held ahead of the responses); beyond, the oldest "
                             "waiting frame is dropped.")
        self.end_wait = d("end_wait", 5.0, "After the final step: wall-clock seconds the last frames wait for "
                          "their vehicles' states (a lost sample's DDS repair takes up to 3 s); then dropped.")
        if self.colour_by not in COLOUR_BY:
            raise InputError("<parameter>", "colour_by", f"expected one of {', '.join(COLOUR_BY)}, got {self.colour_by!r}")
        for name, value in (("rate", self.rate), ("frame_wait_steps", self.frame_wait_steps),
                            ("max_pending", self.max_pending), ("end_wait", self.end_wait), ("depth", depth)):
            if not value > 0:
                raise InputError("<parameter>", name, f"must be > 0, got {value}")
        from bridge_sim_msgs.msg import BridgeModel, BridgeResponse, ImpactEnvelope, VehicleState
        from geometry_msgs.msg import PoseStamped
        from visualization_msgs.msg import Marker, MarkerArray
        self._Marker, self._MarkerArray, self._Pose = Marker, MarkerArray, PoseStamped
        scene.stress_colours([0.0], 1.0)      # load matplotlib's colour maps now, not at the first frame
        keep = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_markers = self.create_publisher(MarkerArray, topics.MARKERS, topics.lockstep_qos())
        self._reset()
        self.create_subscription(BridgeModel, topics.BRIDGE_MODEL, self._on_model, topics.latched_qos())
        self.create_subscription(ImpactEnvelope, topics.IMPACT_ENVELOPE, self._on_envelope, keep)
        self._State, self._Response = VehicleState, BridgeResponse
        self.create_subscription(VehicleState, topics.VEHICLE_STATE, self._on_state, keep, raw=True)
        self.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, self._on_response, keep, raw=True)

    def _reset(self):
        self.pub_pose = []
        self.model = None
        self.dt, self.step = None, None          # of the latest response (diagnostics stamps: sim time)
        self.impact, self.limit = None, None
        self.waiting = {}                        # step -> BridgeResponse of a frame waiting for its states
        self.states = {}                         # frame step -> {vehicle index: VehicleState of that step}
        self.last_x = {}                         # vehicle index -> (step, mean wheel x) of its latest state read
        self.latest_state = {}                   # vehicle index -> latest step of its states (read or not)
        self.direction = {}                      # vehicle index -> +1 / -1 along x (constant in a run)
        self.frames = 0
        self.dropped = 0                         # frames not drawn: states missing in time, or no response
        self.last_drop = ""
        self.final_at = None                     # wall time the final response came
        self.resumed = False                     # activated again: the responses of the pause are not drops
        self.done = False
        self.error = None
        self.peak_stress = 0.0

    def unconfigure(self):
        self._reset()

    def activated(self):
        self.resumed = self.step is not None

    def _on_model(self, msg):
        if self.model is not None:
            return                                # one run: the latched model of that run
        self.model = msg
        self.dt = msg.dt
        self.vehicle_index = {v: i for i, v in enumerate(msg.vehicle_ids)}
        counts = np.asarray(msg.wheel_counts, int)
        lat = np.asarray(msg.wheel_lateral, float)
        if lat.size != counts.sum():
            lat = np.zeros(counts.sum())
        self.vehicle_lateral = np.split(lat, np.cumsum(counts)[:-1]) if counts.size else []
        self.pub_pose = [self.create_publisher(self._Pose, topics.vehicle_pose(i), topics.lockstep_qos())
                         for i in range(len(msg.vehicle_ids))]

    def _on_envelope(self, msg):
        if self.model is not None and (not msg.model_hash or msg.model_hash == self.model.model_hash):
            self.impact = np.fmax(np.asarray(msg.member_impact_positive), np.asarray(msg.member_impact_negative))
            self.limit = np.asarray(msg.member_arema_limit)

    # ------------------------------------------------------------ which steps are frames
    def is_frame_step(self, n):
        """Step 0, the first step of every 1/rate s of simulated time, and the final step."""
        m = self.model
        if n <= 0 or n >= m.n_steps:
            return True
        period = 1e9 / self.rate

        def slot(k):                               # the 1/rate interval of step k (1 ns of tolerance)
            return math.floor((round(k * m.dt * 1e9) + 1) / period)
        return slot(n) > slot(n - 1)

    def _frame_steps(self, lo, hi):
        """The frame steps in [lo, hi)."""
        return [k for k in range(max(lo, 0), hi) if self.is_frame_step(k)]

    # ------------------------------------------------------------ input
    def _on_state(self, buf):
        """A VehicleState, raw: only its step and vehicle are read, unless its step is a frame step
        (or the vehicle's travel direction is still to be learned)."""
        got = _head(buf, self._State, with_id=True)
        if not self.active or self.model is None or self.done or got is None or got[1] not in self.vehicle_index:
            return
        n, v = got[0], self.vehicle_index[got[1]]
        self.latest_state[v] = max(n, self.latest_state.get(v, -1))
        latest = -1 if self.step is None else self.step
        keep = self.is_frame_step(n) and (n in self.waiting or n in self.states or (
            n > latest and sum(k > latest for k in self.states) < self.max_pending))
        if keep or v not in self.direction:
            msg = _decode(buf, self._State)
            if msg is None:
                return
            x = float(np.mean(msg.wheel_position)) if len(msg.wheel_position) else None
            seen = self.last_x.get(v)
            if x is not None and (seen is None or n > seen[0]):
                if seen is not None and (v not in self.direction or x != seen[1]):
                    self.direction[v] = scene.travel_direction([seen[1]], [x])     # +1 until it has moved
                self.last_x[v] = (n, x)
            if keep:
                self.states.setdefault(n, {})[v] = msg
        if self.waiting:
            self._flush()

    def _on_response(self, buf):
        """A BridgeResponse, raw: only its step is read, unless it is a frame's."""
        m = self.model
        got = _head(buf, self._Response)
        if m is None or self.done or not self.active or got is None:
            return
        n = got[0]
        if self.step is not None and n <= self.step:
            return                                 # a repeat
        final = n >= m.n_steps
        counting = self.pub_markers.get_subscription_count() >= self.wait_for_subscribers
        msg = None
        if self.is_frame_step(n) and (final or counting):
            msg = _decode(buf, self._Response)
            if msg is None:
                return
            if msg.model_hash and m.model_hash and msg.model_hash != m.model_hash:
                if self.error is None:
                    self.error = f"bridge_response carries model {msg.model_hash!r}, bridge_model is {m.model_hash!r}"
                    self.get_logger().error(self.error)
                return
        if self.step is not None and counting and not self.resumed:
            for k in self._frame_steps(self.step + 1, n):    # responses this node never got (keep-last overflow)
                self._drop(k, "its response never came", states=False)
        self.step, self.resumed = n, False
        if final:
            self.final_at = time.monotonic()
        if msg is not None:
            self.waiting[n] = msg
        self._flush()

    def _ready(self, n):
        have = self.states.get(n, {})
        V = len(self.model.vehicle_ids)
        known = n >= self.model.n_steps or len(self.direction) == V     # the final step cannot wait for a later state
        return len(have) == V and known

    def _flush(self):
        """Draw the waiting frames in step order, each once its states are in; drop the oldest when it
        waited too long (steps, count, or wall time after the final step)."""
        while self.waiting:
            n = next(iter(self.waiting))
            missing = [v for v in range(len(self.model.vehicle_ids)) if v not in self.states.get(n, {})]
            if self._ready(n):
                self.publish(self.waiting.pop(n), self.states.pop(n))
            elif missing and all(self.latest_state.get(v, -1) > n for v in missing):
                # each writer's states come in order: one that sent a later step has lost this one
                # (the input's keep-last history overflowed, or it was not held: max_pending ahead)
                self._drop(n, "a later state of each missing vehicle came first (lost)")
            elif self.step - n > self.frame_wait_steps:
                self._drop(n, f"the responses are {self.step - n} steps past it (frame_wait_steps)")
            elif len(self.waiting) > self.max_pending:
                self._drop(n, f"more than {self.max_pending} frames wait (max_pending)")
            elif self.final_at is not None and time.monotonic() - self.final_at > self.end_wait:
                self._drop(n, f"{self.end_wait:g} s after the final step (end_wait)")
            else:
                break
        first = next(iter(self.waiting), -1 if self.step is None else self.step + 1)
        for k in [k for k in self.states if k < first]:      # a frame that is drawn, dropped or not due
            del self.states[k]
        if self.final_at is not None and not self.waiting and self.exit_at_end and not self.done:
            self.done = True
            self.publish_status(DiagnosticStatus.WARN if self.dropped else DiagnosticStatus.OK,
                                f"{self.frames} frames published, {self.dropped} dropped", self._counts())

    def _drop(self, n, why, states=True):
        """Count and report a frame not drawn (``states``: for want of vehicle states)."""
        self.waiting.pop(n, None)
        have = self.states.pop(n, {})
        self.dropped += 1
        missing = [vid for v, vid in enumerate(self.model.vehicle_ids) if v not in have]
        self.last_drop = f"frame of step {n} dropped: {why}"
        if states:
            self.last_drop += f" (no state of {', '.join(missing)})" if missing else " (travel direction unknown)"
        self.get_logger().warn(self.last_drop)
        self.publish_status(DiagnosticStatus.WARN, self.last_drop, self._counts())

    def _counts(self):
        return {"frames": self.frames, "frames_dropped": self.dropped, "last_drop": self.last_drop,
                "step": self.step if self.step is not None else ""}

    def tick(self):
        """After the final step the last frames wait at most end_wait s of wall time."""
        if self.final_at is not None and self.waiting:
            self._flush()

    # ------------------------------------------------------------ output
    def frame(self, response, states):
        """(MarkerArray, [(vehicle index, PoseStamped)]) of one response and the vehicles' states of
        its step ({vehicle index: VehicleState})."""
        m = self.model
        pts = scene.joint_points(m.joint_x, m.joint_y, m.joint_planes, m.plane_spacing, response.joint_deflection,
                                 response.joint_displacement_x, self.deflection_scale)
        seg = scene.member_segments(pts, m.joint_ids, m.member_start, m.member_end)
        if self.colour_by == "impact" and self.impact is not None:
            rgba = scene.impact_colours(self.impact, self.limit)
        else:
            stress = np.asarray(response.member_stress, float)
            self.peak_stress = max(self.peak_stress, float(np.nanmax(np.abs(stress), initial=0.0)))
            rgba = scene.stress_colours(stress, self.stress_scale or self.peak_stress)
        header = response.header
        header.frame_id = m.header.frame_id
        lines = self._marker(header, "members", 0, self._Marker.LINE_LIST)
        lines.scale.x = float(self.line_width)
        lines.points = [_point(p) for p in seg.reshape(-1, 3)]
        lines.colors = [_colour(c) for c in np.repeat(rgba, 2, axis=0)]
        out = self._MarkerArray(markers=[lines])
        poses = []
        for i, st in sorted(states.items()):
            q = np.asarray(st.displacement, float)
            bounce, pitch, roll = (list(q) + [0.0, 0.0, 0.0])[:3]
            wx = np.asarray(st.wheel_position, float)
            if wx.size == 0:
                continue
            centre, size, quat = scene.vehicle_box(wx, self.vehicle_lateral[i], m.deck_y, bounce, pitch, roll,
                                                   self.direction.get(i, 1.0))
            box = self._marker(header, "vehicles", i, self._Marker.CUBE)
            _pose(box.pose, centre, quat)
            box.scale.x, box.scale.y, box.scale.z = (float(v) for v in size)
            box.color = _colour(scene.VEHICLE_COLOUR)
            out.markers.append(box)
            p = self._Pose(header=header)
            _pose(p.pose, centre, quat)
            poses.append((i, p))
        return out, poses

    def _marker(self, header, ns, mid, kind):
        mk = self._Marker(header=header, ns=ns, id=int(mid), type=kind, action=self._Marker.ADD)
        mk.pose.orientation.w = 1.0
        mk.frame_locked = False
        return mk

    def publish(self, response, states):
        markers, poses = self.frame(response, states)
        self.pub_markers.publish(markers)
        for i, p in poses:
            self.pub_pose[i].publish(p)
        self.frames += 1

    def run(self, loop=None):
        from . import lockstep
        loop = loop or lockstep.Loop(self.context, [self])
        if not self.wait_active(loop):
            return self.error
        loop.spin_until(lambda: self.done, tick=self.tick)
        self.flush([self.pub_markers, self.pub_diag] + self.pub_pose, 5.0)
        self.get_logger().info(f"{self.frames} frames published, {self.dropped} dropped"
                               + (f" (last: {self.last_drop})" if self.dropped else ""))
        return self.error


_U64 = struct.Struct("<Q").unpack_from


@functools.lru_cache(maxsize=None)
def _head_plan(cls, last):
    """The first fields of ``cls``'s CDR layout (cdr.plan), up to and including ``last``."""
    fields = cdr.plan(cls)
    return fields[:[f[1] for f in fields].index(last) + 1]


def _head(buf, cls, with_id=False):
    """(step, vehicle_id or None) of a raw BridgeResponse / VehicleState (``cls``), from its first
    fields only (cdr.walk over the header, step and, in a VehicleState, vehicle_id); None if the
    bytes are not that."""
    try:
        f = cdr.walk(buf, _head_plan(cls, "vehicle_id" if with_id else "step"))
        step = _U64(buf, f["step"][0])[0]
        if not with_id:
            return step, None
        o, k = f["vehicle_id"]
        return step, bytes(buf[o:o + k]).decode()
    except (ValueError, struct.error, UnicodeDecodeError):
        return None


def _decode(buf, cls):
    try:
        return deserialize_message(bytes(buf), cls)
    except Exception:                          # a malformed message: not drawn
        return None


def _point(p):
    from geometry_msgs.msg import Point
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _colour(c):
    from std_msgs.msg import ColorRGBA
    return ColorRGBA(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))


def _pose(pose, centre, quat):
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in centre)
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (float(v) for v in quat)


def main(args=None):
    from .bridge_node import _wants_help, run_node
    if _wants_help(args, __doc__, "scene_node", usage="[-p colour_by:=impact] [-p rate:=10.0]"):
        return 0
    sys.exit(run_node(SceneNode, "scene_node", args, interrupt_code=0))


if __name__ == "__main__":
    main()
