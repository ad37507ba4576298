"""Conversions between the core components' arrays and bridge_sim_msgs, and checks of what arrives.

The lockstep topics travel as raw CDR (``publish_raw`` / ``raw=True`` subscriptions): building
and parsing rclpy message objects costs tens of microseconds per message, more than DDS itself.

* Outgoing messages (``*Out``) are serialized once, by rclpy, from a template of the right sizes;
  each step only patches the step, the stamp and the numbers in place (numpy views onto the
  buffer), and the buffer is published as is. ``.message()`` gives the rclpy message back.
* Incoming messages are parsed by :func:`decode` (the walk of cdr.py over the little-endian XCDR1
  layout of the type, :data:`FIELDS`), arrays as zero-copy numpy views. Tests check both
  directions against rclpy's own (de)serializer.

Validation functions return ``None`` for a good message or a reason string ``"<kind>: <text>"``;
``<kind>`` is one of :data:`REJECT_KINDS` and is what the bridge counts in its diagnostics.
"""
import struct

import numpy as np
from numba import njit
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from bridge_sim_msgs.msg import (BridgeModel, BridgeResponse, CouplerState, VehicleState, WheelContactForces,
                                 WheelKinematics)

from ..case import wheel_counts
from ..exchange import DUPLICATE, WRONG_STEP
from . import cdr
from .cdr import plan, walk

WRONG_SIZE, NON_FINITE, UNKNOWN_VEHICLE = "wrong_size", "non_finite", "unknown_vehicle"   # and the exchange's kinds
REJECT_KINDS = (WRONG_STEP, WRONG_SIZE, NON_FINITE, UNKNOWN_VEHICLE, DUPLICATE)


def kind_of(reason):
    return reason.split(":", 1)[0]


# ---------------------------------------------------------------- CDR layout
# The wire layout of each type, from its rosidl definition (the one CDR walker is cdr.py).
FIELDS = {cls: plan(cls) for cls in (WheelKinematics, WheelContactForces, VehicleState, BridgeResponse, Clock)}
LAYOUTS = {**FIELDS, CouplerState: plan(CouplerState)}     # and the coupler round's (couplers.py)
_U32 = struct.Struct("<I")


def decode(buf, msg_type):
    """A raw CDR message as a namespace of its fields (numbers as int, arrays as numpy views)."""
    return cdr.decode(buf, msg_type, LAYOUTS.get(msg_type))


def f64(values):
    """Zero-copy float64 view of a float64[] field (array.array from rclpy, or a numpy array)."""
    return values if isinstance(values, np.ndarray) else np.frombuffer(values, np.float64)


def stamp_parts(step, dt):
    """(sec, nanosec) of the simulated time step * dt, from integer nanoseconds (no float drift)."""
    return divmod(int(round(step * dt * 1e9)), 1_000_000_000)


def set_stamp(header, step, dt):
    header.stamp.sec, header.stamp.nanosec = stamp_parts(step, dt)


# ---------------------------------------------------------------- outgoing, preallocated raw CDR
class RawOut:
    """A message serialized once by rclpy, cut to its own length (cdr.serialize: what a DDS
    subscriber of the message object would receive); fill() patches step, stamp and numbers in place."""

    def __init__(self, template, dt):
        self.type = type(template)
        self.buf = bytearray(cdr.serialize(template))
        self.offsets = walk(self.buf, LAYOUTS[self.type])
        self.dt = dt
        self._stamp = self.offsets["sec"][0]
        self._step = self.offsets["step"][0] if "step" in self.offsets else None

    def view(self, name):
        o, n = self.offsets[name]
        return np.frombuffer(self.buf, np.float64, n, o)

    def set_step(self, step):
        struct.pack_into("<iI", self.buf, self._stamp, *stamp_parts(step, self.dt))
        if self._step is not None:
            struct.pack_into("<Q", self.buf, self._step, step)

    def message(self):
        """The current content as an rclpy message (tests, logging)."""
        return deserialize_message(bytes(self.buf), self.type)


def _zeros(n):
    return [0.0] * int(n)


class KinematicsOut(RawOut):
    """WheelKinematics of every wheel at one step (bridge -> vehicles)."""

    def __init__(self, vehicle_ids, wheel_counts, dt, frame_id=""):
        n = int(sum(wheel_counts))
        super().__init__(WheelKinematics(header=_header(frame_id), vehicle_ids=list(vehicle_ids),
                                         wheel_counts=[int(c) for c in wheel_counts], position=_zeros(n),
                                         displacement=_zeros(n), velocity=_zeros(n), acceleration=_zeros(n)), dt)
        self.position, self.displacement = self.view("position"), self.view("displacement")
        self.velocity, self.acceleration = self.view("velocity"), self.view("acceleration")

    def fill(self, step, position, displacement, velocity, acceleration):
        """Each (n,) or one case's row (1, n). (``[...] =`` copies without making a view first.)"""
        self.set_step(step)
        self.position[...] = position
        self.displacement[...] = displacement
        self.velocity[...] = velocity
        self.acceleration[...] = acceleration
        return self.buf


class ForcesOut(RawOut):
    """WheelContactForces of one vehicle (vehicle -> bridge)."""

    def __init__(self, vehicle_id, vehicle_index, n_wheels, dt, frame_id=""):
        super().__init__(WheelContactForces(header=_header(frame_id), vehicle_id=vehicle_id,
                                            vehicle_index=int(vehicle_index), force=_zeros(n_wheels)), dt)
        self.force = self.view("force")
        self._tensile = self.offsets["tensile_count"][0]

    def fill(self, step, force, tensile_count):
        """force: (n_wheels,) or one case's row (1, n_wheels)."""
        self.set_step(step)
        self.force[...] = force
        _U32.pack_into(self.buf, self._tensile, int(tensile_count) & 0xFFFFFFFF)
        return self.buf


class StateOut(RawOut):
    """VehicleState of one vehicle body: [bounce, pitch, roll] of the DOFs it has."""

    def __init__(self, vehicle_id, n_dof, n_wheels, dt, frame_id=""):
        super().__init__(VehicleState(header=_header(frame_id), vehicle_id=vehicle_id, displacement=_zeros(n_dof),
                                      velocity=_zeros(n_dof), acceleration=_zeros(n_dof),
                                      contact_force=_zeros(n_wheels), wheel_position=_zeros(n_wheels)), dt)
        self.n_dof = n_dof
        self.displacement, self.velocity = self.view("displacement"), self.view("velocity")
        self.acceleration = self.view("acceleration")
        self.contact_force, self.wheel_position = self.view("contact_force"), self.view("wheel_position")

    def fill(self, step, displacement, velocity, acceleration, contact_force, wheel_position):
        self.set_step(step)
        k = self.n_dof
        self.displacement[:] = displacement[:k]
        self.velocity[:] = velocity[:k]
        self.acceleration[:] = acceleration[:k]
        self.contact_force[:] = contact_force
        self.wheel_position[:] = wheel_position
        return self.buf


class CouplerStateOut(RawOut):
    """CouplerState of one vehicle: the free displacements of its coupler points (vehicle -> vehicles)."""

    def __init__(self, vehicle_id, vehicle_index, couplers, dt, frame_id=""):
        super().__init__(CouplerState(header=_header(frame_id), vehicle_id=vehicle_id, vehicle_index=int(vehicle_index),
                                      couplers=[int(c) for c in couplers], displacement=_zeros(len(couplers))), dt)
        self.displacement = self.view("displacement")

    def fill(self, step, displacement):
        self.set_step(step)
        self.displacement[...] = displacement
        return self.buf


class ResponseOut(RawOut):
    """BridgeResponse of the whole bridge at one step, from the DOF vector D (``BridgeModel.response``)."""

    def __init__(self, model, dt, frame_id=""):
        nj, nm = len(model.joint_ids), len(model.member_ids)
        super().__init__(BridgeResponse(header=_header(frame_id), model_hash=model.geometry_hash(),
                                        joint_deflection=_zeros(nj),
                                        joint_displacement_x=_zeros(nj), member_force=_zeros(nm),
                                        member_stress=_zeros(nm)), dt)
        self.model = model
        self.defl, self.ux = self.view("joint_deflection"), self.view("joint_displacement_x")
        self.force, self.stress = self.view("member_force"), self.view("member_stress")

    def fill(self, step, D, rates=None):
        """The message of step `step` for DOF displacements D (n,) or (1, n), through BridgeModel.response;
        rates: the state's DOF velocities and accelerations (V, A), which a dynamically condensed
        model's responses need (a ValueError without them)."""
        self.set_step(step)
        m = self.model
        if m.corrected:
            if rates is None:
                raise ValueError("a dynamically condensed model's response needs the DOF velocities and accelerations")
            rates = tuple(np.atleast_2d(x) for x in rates)
        self.defl[:], self.ux[:], self.force[:], self.stress[:] = m.split_response(
            m.response(np.atleast_2d(D), rates=rates)[0])
        return self.buf


class ClockOut(RawOut):
    """rosgraph_msgs/Clock of the simulated time step * dt."""

    def __init__(self, dt):
        super().__init__(Clock(), dt)

    def fill(self, step):
        self.set_step(step)
        return self.buf


def _header(frame_id):
    from std_msgs.msg import Header
    return Header(frame_id=frame_id)


# ---------------------------------------------------------------- incoming, checked
LAYOUT, OK, STEP, NOT_FINITE = -1, 0, 1, 2      # codes of FixedLayout.read


@njit(cache=True)
def _read_fixed(buf, fixed_at, fixed_val, step_at, want_step, f64_at, finite_from, out):
    """(code, step) of a raw message of known layout: LAYOUT if a fixed byte differs, STEP if its
    step is not want_step, NOT_FINITE if a value of the runs from finite_from on is NaN or inf; OK,
    and only then, the float64 runs starting at f64_at[r] (out.shape[1] values each) are copied
    into out[r]."""
    for j in range(fixed_at.size):
        if buf[fixed_at[j]] != fixed_val[j]:
            return -1, -1
    step = np.int64(buf[step_at:step_at + 8].view(np.uint64)[0])
    if step != want_step:
        return 1, step
    k, n = out.shape
    for r in range(finite_from, k):
        vals = buf[f64_at[r]:f64_at[r] + 8 * n].view(np.float64)
        for i in range(n):
            if not np.isfinite(vals[i]):
                return 2, step
    for r in range(k):
        vals = buf[f64_at[r]:f64_at[r] + 8 * n].view(np.float64)
        for i in range(n):
            out[r, i] = vals[i]
    return 0, step


@njit(cache=True)
def _read_fixed_raw(raw, scratch, fixed_at, fixed_val, step_at, want_step, f64_at, finite_from, out):
    """:func:`_read_fixed` on the message as it came (bytes): copied into ``scratch`` (uint8, its
    length) first, in compiled code, instead of an ``np.frombuffer`` array made a message in Python."""
    for i in range(scratch.size):
        scratch[i] = raw[i]
    return _read_fixed(scratch, fixed_at, fixed_val, step_at, want_step, f64_at, finite_from, out)


class FixedLayout:
    """The hot-path reader of a message laid out exactly like a template (same length, same bytes
    in the ``fixed`` ranges: encapsulation, count words, ids): its step and some float64 runs are
    checked and read by one compiled call. Anything else is for :func:`decode`.

    Hand-written for a measured reason: per WheelContactForces the bridge reads each step, this
    took 17-33 us against 110-180 us for :func:`decode` + :func:`check_forces` and 270-360 us for
    rclpy's deserialize_message + check_forces (December 2026, 2 cores at load 20: ratios, not
    figures, are what carries over)."""

    def __init__(self, template, fixed, step_at, f64_at, finite_from=0):
        tmpl = np.frombuffer(bytes(template), np.uint8)
        self.length = tmpl.size
        at = np.concatenate([np.arange(o, o + n) for o, n in [(0, 4)] + list(fixed)]).astype(np.int64)
        self.fixed_at, self.fixed_val = at, tmpl[at].copy()
        self.step_at = int(step_at)
        self.f64_at = np.asarray(f64_at, np.int64)
        self.finite_from = int(finite_from)
        self.scratch = np.empty(self.length, np.uint8)

    def read(self, buf, step, out):
        """(code, step read) and, if OK, the values in out (len(f64_at), n). buf: bytes as a
        subscription takes it (or any buffer of bytes)."""
        if len(buf) != self.length:
            return LAYOUT, -1
        return _read_fixed_raw(buf, self.scratch, self.fixed_at, self.fixed_val, self.step_at, step,
                               self.f64_at, self.finite_from, out)


class KinematicsIn:
    """A vehicle's reader of the bridge's WheelKinematics: when a message has exactly the layout the
    bridge of this scenario sends (same length and sequence counts), its wheels' numbers are read at
    fixed offsets (:class:`FixedLayout`); anything else, and any message read with ``full``, goes
    through :func:`decode` and :func:`check_kinematics`."""

    FIELDS = ("position", "displacement", "velocity", "acceleration")

    def __init__(self, vehicle_ids, wheel_counts, wheels, dt, frame_id=""):
        tmpl = KinematicsOut(vehicle_ids, wheel_counts, dt, frame_id)
        off = tmpl.offsets
        # every count word: frame_id length, ids count, wheel_counts count, the four array counts
        counts = [(off["#" + k], 4) for k in ("frame_id", "vehicle_ids", "wheel_counts") + self.FIELDS]
        a, b = wheels.start, wheels.stop
        self.fixed = FixedLayout(tmpl.buf, counts, off["step"][0], [off[k][0] + 8 * a for k in self.FIELDS],
                                 finite_from=1)        # positions are not checked (as in check_kinematics)
        self.out = np.zeros((4, b - a))                # this vehicle's rows, overwritten by every read
        self.position, self.kin = self.out[0], (self.out[1:2], self.out[2:3], self.out[3:4])
        self.vehicle_ids, self.wheel_counts, self.wheels = list(vehicle_ids), list(wheel_counts), wheels

    def read(self, buf, step, full=False):
        """(step, position, (w, ẇ, ẅ)) of this vehicle's wheels, or (step, None, reason). ``full``:
        check everything, the vehicle ids too (the fast path trusts the layout). The fast path's
        arrays are reused by the next read."""
        if not full:
            code, got = self.fixed.read(buf, step, self.out)
            if code == OK:
                return got, self.position, self.kin
            if code == STEP:
                return got, None, f"{WRONG_STEP}: kinematics for step {got}, expected step {step}"
            if code == NOT_FINITE:
                return got, None, f"{NON_FINITE}: kinematics at step {step} are not finite"
        try:
            msg = decode(buf, WheelKinematics)
        except (ValueError, struct.error) as e:
            return -1, None, f"{WRONG_SIZE}: malformed WheelKinematics ({e})"
        reason = check_kinematics(msg, step, self.vehicle_ids, self.wheel_counts)
        if reason is None:      # a layout this reader did not expect, but valid (e.g. another frame_id)
            return msg.step, msg.position[self.wheels], kinematics_of(msg, self.wheels)
        return msg.step, None, reason


class _PerVehicleIn:
    """Fixed layouts (:class:`FixedLayout`) of one message type as each vehicle's node sends it,
    keyed by length and the vehicle's index; subclasses register them with :meth:`_add`."""

    def _add(self, template, v, counts, values, extra=()):
        """template's layout for vehicle v: its count words `counts`, id, index and `extra` fixed;
        the float64 run `values` read. Returns the template's offsets."""
        off = template.offsets
        fixed = [(off["#" + k], 4) for k in ("frame_id", "vehicle_id") + counts]
        fixed += [(off["vehicle_id"][0], off["vehicle_id"][1]), (off["vehicle_index"][0], 4), *extra]
        lay = FixedLayout(template.buf, fixed, off["step"][0], [off[values][0]])
        self.layouts.setdefault(len(template.buf), (off["vehicle_index"][0], {}))[1][v] = lay
        return off

    def vehicle_of(self, buf):
        """The vehicle index of a message laid out as that vehicle's node sends it, else None."""
        known = self.layouts.get(len(buf))
        if known is None:
            return None
        v = _U32.unpack_from(buf, known[0])[0]
        return v if v in known[1] else None


class ForcesIn(_PerVehicleIn):
    """The bridge's reader of WheelContactForces: a message laid out exactly as this scenario's
    vehicle nodes send it (length, count words, its vehicle's id and index) is checked and read
    by :meth:`read_into` (:class:`FixedLayout`); any other goes through :meth:`read` (:func:`decode`)
    and :func:`check_forces`."""

    def __init__(self, vehicle_ids, wheel_counts, dt, frame_id=""):
        self.layouts = {}                                # length -> (index offset, {index: FixedLayout})
        self._tensile_at = {}                            # index -> offset of tensile_count
        for v, (vid, nw) in enumerate(zip(vehicle_ids, wheel_counts)):
            off = self._add(ForcesOut(vid, v, nw, dt, frame_id), v, ("force",), "force")
            self._tensile_at[v] = off["tensile_count"][0]
        self.vehicle_ids, self.wheel_counts = list(vehicle_ids), list(wheel_counts)

    def read_into(self, buf, v, step, out):
        """(code, tensile_count) for a message of vehicle v (see :meth:`vehicle_of`): the forces go
        into out (1, n_wheels) only if the code is OK."""
        code, _ = self.layouts[len(buf)][1][v].read(buf, step, out)
        return code, (_U32.unpack_from(buf, self._tensile_at[v])[0] if code == OK else 0)

    def read(self, buf):
        """A namespace with step, vehicle_id, vehicle_index, force, tensile_count; ValueError if malformed."""
        return decode(buf, WheelContactForces)


class CouplerStatesIn(_PerVehicleIn):
    """A vehicle node's reader of the other coupled vehicles' CouplerState: a message laid out
    exactly as that vehicle's node sends it (length, count words, id, index, coupler indices) is
    checked and read by :meth:`read_into` (:class:`FixedLayout`); any other goes through
    :meth:`read` (:func:`decode`) and :func:`check_coupler_state`.

    slots: {vehicle index: the couplers it takes part in} (``exchange.VehicleEnd.slots``)."""

    def __init__(self, vehicle_ids, slots, dt, frame_id=""):
        self.layouts = {}                                # length -> (index offset, {index: FixedLayout})
        for v, couplers in slots.items():
            t = CouplerStateOut(vehicle_ids[v], v, couplers, dt, frame_id)
            self._add(t, v, ("couplers", "displacement"), "displacement",
                      extra=[(t.offsets["couplers"][0], 4 * len(couplers))])
        self.vehicle_ids = list(vehicle_ids)
        self.slots = {v: [int(c) for c in cs] for v, cs in slots.items()}

    def read_into(self, buf, v, step, out):
        """(code, step read) of a message of vehicle v (see :meth:`vehicle_of`); the displacements
        go into out (1, k) only if the code is OK."""
        return self.layouts[len(buf)][1][v].read(buf, step, out)

    def read(self, buf):
        """A namespace with step, vehicle_id, vehicle_index, couplers, displacement; ValueError if malformed."""
        return decode(buf, CouplerState)


def check_coupler_state(msg, step, vehicle_ids, slots):
    """Another vehicle's CouplerState for a vehicle at ``step``: None if usable, else a reason."""
    i = msg.vehicle_index
    if i >= len(vehicle_ids) or msg.vehicle_id != vehicle_ids[i] or i not in slots:
        return (f"{UNKNOWN_VEHICLE}: coupler state of vehicle {msg.vehicle_id!r} with index {i}, which is not "
                f"a coupled vehicle of this system")
    if msg.step != step:
        return f"{WRONG_STEP}: coupler state of vehicle {msg.vehicle_id} for step {msg.step} while this vehicle is at step {step}"
    if [int(c) for c in msg.couplers] != list(slots[i]) or len(msg.displacement) != len(slots[i]):
        return (f"{WRONG_SIZE}: vehicle {msg.vehicle_id} sent couplers {[int(c) for c in msg.couplers]} with "
                f"{len(msg.displacement)} displacements, it takes part in couplers {list(slots[i])}")
    if not np.isfinite(f64(msg.displacement).sum()):
        return f"{NON_FINITE}: vehicle {msg.vehicle_id} sent non-finite coupler displacements at step {step}"
    return None


def check_forces(msg, step, vehicle_ids, wheel_counts):
    """A vehicle's WheelContactForces for the bridge at ``step``: None if usable, else a reason."""
    i = msg.vehicle_index
    if i >= len(vehicle_ids) or msg.vehicle_id != vehicle_ids[i]:
        return (f"{UNKNOWN_VEHICLE}: vehicle {msg.vehicle_id!r} with index {i} is not in this system "
                f"(vehicles: {', '.join(vehicle_ids)})")
    if msg.step != step:
        return f"{WRONG_STEP}: forces of vehicle {msg.vehicle_id} for step {msg.step} while the bridge is at step {step}"
    n = len(msg.force)
    if n != wheel_counts[i]:
        return f"{WRONG_SIZE}: vehicle {msg.vehicle_id} sent {n} wheel forces, it has {wheel_counts[i]} wheels"
    if not np.isfinite(f64(msg.force).sum()):           # NaN or ±inf anywhere makes the sum non-finite
        return f"{NON_FINITE}: vehicle {msg.vehicle_id} sent non-finite forces at step {step}"
    return None


def check_kinematics(msg, step, vehicle_ids, wheel_counts):
    """WheelKinematics for a vehicle expecting ``step``: None if usable, else a reason."""
    if msg.step != step:
        return f"{WRONG_STEP}: kinematics for step {msg.step}, expected step {step}"
    if list(msg.vehicle_ids) != list(vehicle_ids) or [int(c) for c in msg.wheel_counts] != list(wheel_counts):
        return (f"{UNKNOWN_VEHICLE}: the bridge's vehicles {list(msg.vehicle_ids)} with wheel counts "
                f"{[int(c) for c in msg.wheel_counts]} differ from this scenario's {list(vehicle_ids)} / {list(wheel_counts)}")
    n = int(sum(wheel_counts))
    for name in ("position", "displacement", "velocity", "acceleration"):
        if len(getattr(msg, name)) != n:
            return f"{WRONG_SIZE}: kinematics field {name} has {len(getattr(msg, name))} values, expected {n}"
    for name in ("displacement", "velocity", "acceleration"):
        if not np.isfinite(f64(getattr(msg, name))).all():
            return f"{NON_FINITE}: kinematics field {name} at step {step} is not finite"
    return None


def kinematics_of(msg, wheels):
    """(w, ẇ, ẅ), each (1, len(wheels)), of the wheels ``wheels`` (a slice) from WheelKinematics."""
    return (f64(msg.displacement)[None, wheels], f64(msg.velocity)[None, wheels], f64(msg.acceleration)[None, wheels])


def response_arrays(msg):
    """(joint_deflection, joint_displacement_x, member_force, member_stress) of a BridgeResponse."""
    return (f64(msg.joint_deflection), f64(msg.joint_displacement_x), f64(msg.member_force), f64(msg.member_stress))


# ---------------------------------------------------------------- the model description
def static_transform(parent, child, pose):
    """tf2_msgs/TFMessage holding the transform parent -> child at [x, y, z, yaw] (m, rad), for
    /tf_static; None if no tf2_msgs is importable (scripts/build_msgs builds one)."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    from geometry_msgs.msg import TransformStamped
    x, y, z, yaw = (list(map(float, pose)) + [0.0] * 4)[:4]
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
    t.transform.rotation.z, t.transform.rotation.w = float(np.sin(0.5 * yaw)), float(np.cos(0.5 * yaw))
    return TFMessage(transforms=[t])


def vehicle_dofs(fleet, v):
    """How many leading [bounce, pitch, roll] DOFs vehicle v really has (0 for a moving force)."""
    active = np.asarray(fleet.active[v], bool)
    return int(active.size - np.argmax(active[::-1])) if active.any() else 0


def bridge_model_msg(model, fleet, dt, n_steps, frame_id="", layout=None):
    """The latched BridgeModel: fixes the order of every joint / member / vehicle array.
    ``layout`` (contact.WheelLayout) gives the wheels' lateral positions (zeros without it)."""
    import array
    m = BridgeModel()
    m.header.frame_id = frame_id
    m.step = 0
    m.name = model.spec.name
    m.model_hash = model.geometry_hash()
    m.plane_spacing = float(model.plane_spacing)
    m.deck_y = float(model.deck_y)
    m.joint_ids = list(model.joint_ids)
    m.joint_planes = list(model.joint_planes)
    m.joint_x = array.array("d", np.asarray(model.joint_x, float))
    m.joint_y = array.array("d", np.asarray(model.joint_y, float))
    m.member_ids = list(model.member_ids)
    m.member_kinds = list(model.member_kinds)
    m.member_planes = list(model.member_planes)
    m.member_start = list(model.member_start)
    m.member_end = list(model.member_end)
    m.member_area = array.array("d", np.asarray(model.member_area, float))
    m.vehicle_ids = list(fleet.ids)
    m.wheel_counts = array.array("I", wheel_counts(fleet))
    lateral = np.zeros(len(fleet.vehicle)) if layout is None else np.asarray(layout.lateral, float)
    m.wheel_lateral = array.array("d", lateral)
    m.dt = float(dt)
    m.n_steps = int(n_steps)
    return m
