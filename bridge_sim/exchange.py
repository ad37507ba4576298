"""The one step of the partitioned scheme: what the bridge and the vehicles exchange, and when.

Step n (R-447 §2.6 split into components, docs/architecture.md "The one step"):

1. the bridge hands out the wheel kinematics of step n, w, ẇ, ẅ under every wheel (eqs. 7–8):
   :meth:`Exchange.kinematics`, all wheels or one sender's;
2. each vehicle component takes them (:meth:`VehicleEnd.take`: the contact force at n, eq. 5) and
   gives its contact forces for the bridge's step n -> n+1 (:meth:`VehicleEnd.give`);
3. the bridge takes those forces from every sender, in any order (:meth:`Exchange.put`; what is
   still due: :attr:`Exchange.due`), and when all are in it advances n -> n+1 (:meth:`Exchange.advance`);
4. its response at n+1 comes out through the one map of the model (``BridgeModel.response``).

Three drivers run this same object: ``coupling.run_partitioned`` (in process, batched over
speeds, one sender for all vehicles), the ROS bridge and vehicle nodes (one sender per vehicle;
the nodes only translate messages), and the composed run (those nodes in one process).

Effects that change what is exchanged enter here, each in one place:
* what a wheel rides on, the track irregularity (``irregularity.WheelRails``: r, ṙ, r̈ under each
  wheel), is added to the kinematics in :meth:`Exchange.wheel_motion` (the wheels ride v_b + r,
  eqs. 2–5), and the known inertia force of the unsprung masses on it, M_u r̈, to the forces the
  bridge applies in :meth:`Exchange.advance` (M_u v̈_b the bridge carries implicitly, eq. 8);
* forces between vehicle components (couplers, couplers.py) are settled among the vehicle ends
  before they give their contact forces: :meth:`VehicleEnd.free` takes the free step and gives
  the component's coupler points, :meth:`VehicleEnd.put_points` takes every other coupled
  vehicle's, and :meth:`VehicleEnd.give` solves λ (the same system in every end) and finishes the
  step. One more message round per step between the vehicle nodes; in process one end holds
  every vehicle and the round is its own points.
"""
import numpy as np
from numba import njit

from .errors import SimulationError

WRONG_STEP, DUPLICATE, INCOMPLETE, OUT_OF_RANGE = "wrong_step", "duplicate", "incomplete", "out_of_range"
# A contact force from another process is refused beyond this many times its wheel's static load:
# the largest dynamic wheel load of R-447's cases is a small multiple of the static one (impact
# factors of tens of percent, hammer blow included), so 100x is never physics, only a bad sender.
FORCE_BOUND = 100.0


class Refused(ValueError):
    """Input the exchange does not take; ``str()`` is ``"<kind>: <text>"`` and ``kind`` the kind."""

    def __init__(self, kind, text):
        super().__init__(f"{kind}: {text}")
        self.kind = kind


@njit(cache=True)
def all_finite(x):
    """No NaN or inf in x (one compiled pass; it runs every step)."""
    for v in x.flat:
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True)
def within(x, limit):
    """|x| <= limit everywhere (x of any shape, its last axis the wheels of `limit`); NaN is not."""
    k = limit.size
    for j, v in enumerate(x.flat):
        if not abs(v) <= limit[j % k]:
            return False
    return True


def check_finite(D, step, speeds):
    """SimulationError naming the step and the speeds of the rows of D (S, n) that are not finite."""
    if not all_finite(D):
        bad = np.flatnonzero(~np.all(np.isfinite(D), axis=1))
        raise SimulationError(f"the solution diverged (non-finite displacements) at step {step} for speed "
                              + ", ".join(f"{speeds[b]:.4g} m/s" for b in bad))


class Exchange:
    """The bridge's side of the step, for a batch of S cases (rows).

    bridge: a ``coupling.BridgeComponent`` at step 0. senders: the wheels (a slice or an index
    array into the layout's wheels) whose forces each sender gives: one per vehicle node, or one
    for a component that integrates every vehicle. n_steps: the last step of each case.
    names: what the refusals call each sender (default: ``sender <i>``). rails: the track under the
    wheels (``irregularity.WheelRails`` of the same rows), or None: level rails. static_load: each
    wheel's static load (n_w,), N: forces beyond ``FORCE_BOUND`` times it are refused
    (``out_of_range``); None: not checked (the in-process loop, whose forces are its own).
    """

    def __init__(self, bridge, senders, n_steps, names=None, rails=None, static_load=None):
        self.bridge, self.model = bridge, getattr(bridge, "model", None)
        self.rails = None if rails is None else rails.copy()       # this exchange drops finished rows
        mu = getattr(bridge, "unsprung", None)
        self._unsprung = mu if self.rails is not None and mu is not None else None
        self.senders = list(senders)
        self.names = list(names) if names is not None else [f"sender {i}" for i in range(len(self.senders))]
        self.n_steps = np.atleast_1d(np.asarray(n_steps, np.int64))
        self.last = int(self.n_steps.max())          # the last step of the batch: no forces are due there
        self.step = 0
        nw = bridge.layout.n_wheels
        self.forces = np.zeros((len(bridge.speeds), nw))   # (S, n_w), N, compressive +
        # one sender for every wheel (the in-process loop): its forces are taken as they are, not copied
        self._whole = len(self.senders) == 1 and self.senders[0] == slice(0, nw)
        self.got = [False] * len(self.senders)
        self._waiting = len(self.senders)
        self._kin = None
        self._limits = None if static_load is None else [
            np.ascontiguousarray(FORCE_BOUND * np.abs(np.asarray(static_load, float))[w]) for w in self.senders]
        self._slots = self._sender_slots()

    def _sender_slots(self):
        """Each sender's columns of ``forces`` as a view where its wheels are a slice (made once: a
        view a message cost the node system's hot path), else None (an index array: put copies)."""
        return [self.forces[:, w] if isinstance(w, slice) else None for w in self.senders]

    # ------------------------------------------------------------ out: kinematics of step n

    def wheel_motion(self):
        """The motion each wheel follows at step n, (w, ẇ, ẅ) each (S, n_w), up positive: the deck's
        under the wheel (eqs. 7–8, ``BridgeComponent.kinematics``) plus the rail's profile there.
        This is the one place where what a wheel rides on enters the kinematics the vehicles see.

        The rail's motion at step n is known exactly (r, d v r', v² r'' at the wheels' positions of
        step n), so the vehicles' Taylor prediction to n+1 carries it as it carries the bridge's."""
        kin = self.bridge.kinematics()
        if self.rails is None:
            return kin
        r, rd, rdd = self.rails.at(self.step, self.bridge.dt)
        return kin[0] + r, kin[1] + rd, kin[2] + rdd

    def kinematics(self, sender=None):
        """Wheel kinematics of step n (computed once per step): every wheel, or one sender's."""
        if self._kin is None:
            self._kin = self.wheel_motion()
        if sender is None:
            return self._kin
        return self.kinematics_at(self.senders[sender])

    def kinematics_at(self, wheels):
        """Wheel kinematics of step n at some wheels (a slice or index array), each (S, k)."""
        return tuple(k[:, wheels] for k in self.kinematics())

    def positions(self):
        """Wheel positions at step n, (S, n_w), m."""
        return self.bridge.positions(self.step)

    # ------------------------------------------------------------ in: forces of step n
    @property
    def due(self):
        """The senders whose forces for step n are still due (none after the last step)."""
        return [] if self.step >= self.last else [i for i, got in enumerate(self.got) if not got]

    @property
    def complete(self):
        """Every sender's forces for step n are in: the bridge may advance."""
        return self._waiting == 0 and self.step < self.last

    def put(self, sender, step, forces):
        """Forces (S, k) of `sender`'s wheels for the bridge's step n -> n+1, sent at step `step`.
        Refused (:class:`Refused`) unless step == n < last and this sender's are still due.
        Returns how many senders are still due."""
        if step != self.step or step >= self.last or self.got[sender]:
            self._refuse(sender, step)
        if self._limits is not None and not within(forces, self._limits[sender]):
            lim = self._limits[sender]
            worst = float(np.nanmax(np.abs(np.asarray(forces, float)))) if np.size(forces) else float("nan")
            raise Refused(OUT_OF_RANGE, f"forces of {self.names[sender]} for step {step}: {worst:.4g} N beyond "
                          f"{FORCE_BOUND:g} x the static wheel load (at most {float(lim.max()):.4g} N)")
        if self._whole:
            self.forces = forces
        elif self._slots[sender] is not None:
            self._slots[sender][...] = forces
        else:
            self.forces[:, self.senders[sender]] = forces
        self.got[sender] = True
        self._waiting -= 1
        return self._waiting

    def _refuse(self, sender, step):
        name = self.names[sender]
        if step != self.step:
            raise Refused(WRONG_STEP, f"forces of {name} for step {step} while the bridge is at step {self.step}")
        if step >= self.last:
            raise Refused(WRONG_STEP, f"forces of {name} for step {step}: the last step, nothing is due")
        raise Refused(DUPLICATE, f"second set of forces of {name} for step {step}")

    def advance(self):
        """With every sender's forces in, integrate the bridge n -> n+1 (SimulationError if it diverges)."""
        if self._waiting or self.step >= self.last:
            raise Refused(INCOMPLETE, f"step {self.step}: forces still due from "
                          f"{', '.join(self.names[i] for i in self.due) or 'nobody (the last step)'}")
        forces = self.forces
        if self._unsprung is not None:
            # the unsprung masses ride v_b + r: M_u r̈ where the forces act (step n+1, or n explicitly)
            n_load = self.step if self.bridge.integ.explicit else self.step + 1
            forces = forces + self._unsprung * self.rails.at(n_load, self.bridge.dt)[2]
        self.bridge.step(forces)
        self.step += 1
        self.got = [False] * len(self.senders)
        self._waiting = len(self.senders)
        self._kin = None
        if not all_finite(self.bridge.displacement):
            check_finite(self.bridge.displacement, self.step, self.bridge.speeds)

    # ------------------------------------------------------------ the response at step n
    @property
    def displacement(self):
        """DOF displacements at step n, (S, n_dof)."""
        return self.bridge.displacement

    @property
    def response_rates(self):
        """The DOF velocities and accelerations (V, A) at step n (``BridgeComponent.rates``) when the
        model's responses depend on them (a dynamic condensation, ``BridgeModel.response``), else None."""
        return self.bridge.rates if self.model.corrected else None

    def response(self, count=None):
        """Responses at step n through the model's one map (``BridgeModel.response``)."""
        return self.model.response(self.bridge.displacement, count, self.response_rates)

    # ------------------------------------------------------------ batch
    def keep(self, mask):
        """Go on with only the rows in `mask` (the other cases have finished)."""
        self.bridge.keep(mask)
        if self.rails is not None:
            self.rails.keep(mask)
        self.forces = np.ascontiguousarray(self.forces[mask])
        self._slots = self._sender_slots()
        self.n_steps = self.n_steps[mask]
        self.last = int(self.n_steps.max())
        if self._kin is not None:
            self._kin = tuple(k[mask] for k in self._kin)


class VehicleEnd:
    """The vehicles' side of the step for one ``vehicles.VehicleComponent`` (one vehicle, some, or
    all of them): it takes the kinematics of step n and gives the forces for n -> n+1, in that order,
    once per step, and gives nothing after the last step.

    With couplers (couplers.py) the forces of step n also need the coupler points of every coupled
    vehicle (:attr:`coupled`): this end's own come from :meth:`free`, the others' through
    :meth:`put_points` (they may come before this end's kinematics of step n); :attr:`points_due`
    lists the vehicles still due. names: what refusals call each vehicle of the fleet (by index)."""

    def __init__(self, component, last, names=None):
        self.component, self.last = component, int(last)
        self.step = 0
        self._kin = None
        solve, part = getattr(component, "couplers", None), getattr(component, "part", None)
        self.coupled = [] if part is None else list(solve.coupled)     # fleet indices
        self.own = [] if part is None else [v for v in part.vehicles if v in part.slots_of]
        self.names = names
        if part is not None:
            self._slots = {v: (solve.point_vehicle == v).nonzero() for v in self.coupled}   # its (couplers, sides)
            self._points = np.zeros((component.S, solve.count, 2))
            self._reset_points()

    def _reset_points(self):
        self._got = dict.fromkeys(self.coupled, False)
        self._waiting = len(self.coupled)
        self._freed = False

    def _name(self, v):
        return self.names[v] if self.names is not None else f"vehicle {v}"

    def take(self, n, kinematics):
        """Kinematics (w, ẇ, ẅ) of this component's wheels at step n in; returns its contact force
        at step n, (S, k) (eq. 5: at step 0 static equilibrium on the bridge's start, afterwards
        the forces last given completed with the bridge acceleration of step n)."""
        if n != self.step or self._kin is not None:
            raise Refused(WRONG_STEP, f"kinematics for step {n}, expected step {self.step}")
        c = self.component
        self._kin = kinematics
        if n == 0:
            c.start(kinematics)
            return c.contact_force
        return c.contact_forces(kinematics)

    def take_and_give(self, n, kinematics):
        """:meth:`take` then, unless that was the last step, :meth:`give`, for a driver that needs
        nothing in between (the state at n): (contact force at n, forces for n -> n+1 or None).
        Without couplers both run as one call of the component (the same arithmetic)."""
        if n == 0 or self.coupled or n >= self.last or n != self.step or self._kin is not None:
            contact = self.take(n, kinematics)
            return contact, (None if self.finished else self.give())
        contact, forces = self.component.contact_forces_and_step(kinematics)
        self.step = n + 1
        return contact, forces

    @property
    def finished(self):
        """The kinematics of the last step are in: nothing more to give."""
        return self._kin is not None and self.step >= self.last

    def _check_due(self, what):
        if self._kin is None:
            raise Refused(WRONG_STEP, f"{what} for step {self.step} asked before its kinematics")
        if self.step >= self.last:
            raise Refused(WRONG_STEP, f"step {self.step} is the last: no forces are due")

    # ------------------------------------------------------------ couplers (couplers.py)
    def free(self):
        """Step (a) with couplers: the free step n -> n+1 of this end's vehicles; returns their
        coupler points, {fleet vehicle index: (S, k_v) free displacements at n+1}, to send to the others."""
        self._check_due("coupler points")
        if self._freed:
            raise Refused(DUPLICATE, f"second free step {self.step}")
        c = self.component
        c.free_step(self._kin)
        z = c.coupler_points()
        c.part.scatter(z, self._points)
        for v in self.own:
            self._got[v] = True
        self._waiting -= len(self.own)
        self._freed = True
        return {v: z[:, c.part.slots_of[v]] for v in self.own}

    def slots(self, vehicle):
        """How many coupler points vehicle `vehicle` (fleet index) sends; its couplers (indices,
        ``couplers.Couplers.of``)."""
        c, _ = self._slots[vehicle]
        return c.size, c

    @property
    def points_due(self):
        """The coupled vehicles whose coupler points of step n are still due."""
        return [] if not self.coupled or self.step >= self.last else [v for v in self.coupled if not self._got[v]]

    def put_points(self, vehicle, step, values):
        """Another vehicle's coupler points (S, k_v) of step `step` (its free displacements at n+1).
        Refused unless step == n < last, the vehicle is coupled, not this end's and not in yet.
        Returns how many vehicles are still due."""
        if vehicle not in self._got or vehicle in self.own:
            raise Refused("unknown_vehicle", f"coupler points from {self._name(vehicle)}, which is "
                          + ("this component's own" if vehicle in self.own else "not coupled to this train"))
        if step != self.step or step >= self.last:
            raise Refused(WRONG_STEP, f"coupler points of {self._name(vehicle)} for step {step} while this "
                          f"vehicle is at step {self.step}" + (" (the last)" if self.step >= self.last else ""))
        if self._got[vehicle]:
            raise Refused(DUPLICATE, f"second coupler points of {self._name(vehicle)} for step {step}")
        c, side = self._slots[vehicle]
        values = np.asarray(values, float)
        if values.shape != (self._points.shape[0], c.size):
            raise Refused("wrong_size", f"{self._name(vehicle)} sent {values.shape[-1]} coupler points, "
                          f"it has {c.size}")
        self._points[:, c, side] = values
        self._got[vehicle] = True
        self._waiting -= 1
        return self._waiting

    # ------------------------------------------------------------ forces
    def give(self):
        """The contact forces (S, k) for the bridge's step n -> n+1; the vehicles advance to n+1.
        With couplers: after every coupled vehicle's points are in (Refused ``incomplete`` before)."""
        self._check_due("forces")
        c = self.component
        if not self.coupled:
            forces = c.step(self._kin)
        else:
            if not self._freed:
                self.free()
            if self._waiting:
                raise Refused(INCOMPLETE, f"step {self.step}: coupler points still due from "
                              + ", ".join(self._name(v) for v in self.points_due))
            forces = c.finish_step(c.coupler_forces(self._points))         # steps (b) and (c)
            self._reset_points()
        self._kin = None
        self.step += 1
        return forces

    def keep(self, mask):
        """Go on with only the rows in `mask` (the other cases have finished)."""
        self.component.keep(mask)
        if self._kin is not None:
            self._kin = tuple(k[mask] for k in self._kin)
        if self.coupled:
            self._points = np.ascontiguousarray(self._points[mask])
