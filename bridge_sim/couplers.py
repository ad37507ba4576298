"""Couplers between adjacent car bodies (R-447 §2.2): universal joints.

The report joins adjacent vehicles of a train by universal joints: the vertical force passes
through the coupler, no moment does. bridge_sim models each joint as a vertical spring of
stiffness k_c between the coupler points of the two bodies (a stiff one by default, a soft link
when the train gives ``coupler_stiffness``). The coupler point of a body sits on its centreline at
longitudinal offset l from the centroid (positive forward), so it moves z = y_b + l·φ_b; roll does
not move it. With δ = z_rear(lead) − z_front(trail) = C q over the body DOFs q of all vehicles,

    spring force  λ = k_c δ,           generalized force on the bodies  −Cᵀ λ      (added to eqs. 2–3)

and the spring is unstressed when every body is at its own static equilibrium (q = 0).

Partitioned (``VehicleComponent``): each body is integrated on its own (eqs. 2–4), then the
coupler forces at n+1 are solved for exactly: with Newmark, a_{n+1} = a_free − A⁻¹Cᵀλ and
d_{n+1} = d_free − βdt²A⁻¹Cᵀλ, so λ = k_c C d_{n+1} gives (I/k_c + βdt² C A⁻¹ Cᵀ) λ = C d_free,
a tridiagonal system per train (A = M + γdtC + βdt²K of the bodies). That is the implicit coupled
step, not a lagged exchange, so it has no stability limit of its own.
Monolithic (eq. 6): k_c Cᵀ C is added to the vehicle block of [K]_R.

The step split, for vehicles integrated in different components (ROS vehicle nodes) and in one:
(a) each component takes its free step and gives the free displacements at n+1 of its coupler
    points, z = y_b + l·φ_b (:meth:`CouplerPart.points`; A and so S are constant: every process
    builds the same S⁻¹ from the same case, no compliance needs to travel);
(b) with every coupled vehicle's points in, each component solves the same system for the whole
    fleet (:meth:`CouplerSolve.forces`: δ = z_lead − z_trail, λ = S⁻¹δ, the same operations in
    the same order everywhere, so every node and the in-process run get the same λ);
(c) each component applies λ to its own bodies (:meth:`CouplerPart.correct`).
The in-process run goes through the same three calls, so it equals the node system.

Entries (R-447 §5): each vehicle gets its initial bounce, pitch and roll when its own first axle
enters the span, so the stretch δ of a coupler between it and a car already on the span jumps by
the offset of its coupler point (:meth:`CouplerSolve.entry_jump`). Taken at once, k_c times that
sets a stiff joint ringing in its own mode, and where that mode lies among the bridge's the
response depends on a stiffness that only stands for "rigid". So the coupler takes the jump up over
a ramp of ``Couplers.ramp`` of travel (``solver.coupler_ramp``): λ = k_c (δ − δ0), the rest offset
δ0 equal to the jump at the entry and gone along a cycloid by the ramp's end (:func:`ramp_left`,
:meth:`CouplerSolve.rest`, in (b) as the right-hand side C d_free − δ0). A ramp of one step of
travel or less is the jump at once. Every component knows every vehicle's entry step, so each
takes the same jump of λ at the entry step and makes the accelerations of its vehicles on either
side of the coupler consistent with it (``vehicles.VehicleComponent._apply_entries``).
"""
from dataclasses import dataclass

import numpy as np

from .integrators import rowdot

STIFF_FACTOR = 1.0e3     # default k_c: this many times the larger body's total suspension stiffness


@dataclass
class Couplers:
    """Couplers of a fleet: coupler i joins the rear of vehicle ``lead[i]`` to the front of ``trail[i]``."""
    lead: np.ndarray          # (n_c,) vehicle index
    trail: np.ndarray         # (n_c,) vehicle index
    lever_lead: np.ndarray    # (n_c,) l of the coupler point on the leading body, m (negative: behind its centroid)
    lever_trail: np.ndarray   # (n_c,) l of the coupler point on the trailing body, m (positive)
    stiffness: np.ndarray     # (n_c,) k_c, N/m
    ramp: float = 0.0         # m of travel over which a coupler takes up an entry's jump (0: at once, R-447)

    @property
    def count(self):
        return int(self.lead.size)

    @property
    def vehicles(self):
        """The vehicles some coupler joins, in order."""
        return sorted(set(self.lead.tolist()) | set(self.trail.tolist()))

    def of(self, vehicle):
        """The couplers vehicle `vehicle` takes part in, in order (its front joint before its rear)."""
        return np.flatnonzero((self.lead == vehicle) | (self.trail == vehicle))

    def matrix(self, n_vehicles, active):
        """C (n_c, 3V): δ = C q. Only DOFs a vehicle really has take part (a sprung mass has no pitch)."""
        C = np.zeros((self.count, 3 * n_vehicles))
        rows = np.arange(self.count)
        for veh, lever, sign in ((self.lead, self.lever_lead, 1.0), (self.trail, self.lever_trail, -1.0)):
            C[rows, 3 * veh] += sign * active[veh, 0]
            C[rows, 3 * veh + 1] += sign * lever * active[veh, 1]
        return C

    def subset(self, vehicles, where="couplers"):
        """The couplers among `vehicles` (renumbered); refuses a coupler joining one of them to another vehicle."""
        vehicles = np.atleast_1d(vehicles)
        inside = np.isin(self.lead, vehicles), np.isin(self.trail, vehicles)
        if np.any(inside[0] != inside[1]):
            raise ValueError(f"{where}: a coupler joins a vehicle of this component to one outside it")
        keep = inside[0]
        remap = -np.ones(max(int(vehicles.max()) + 1, int(self.trail.max(initial=0)) + 1), int)
        remap[vehicles] = np.arange(vehicles.size)
        return Couplers(remap[self.lead[keep]], remap[self.trail[keep]], self.lever_lead[keep],
                        self.lever_trail[keep], self.stiffness[keep], self.ramp)

    def stiffness_matrix(self, n_vehicles, active):
        """k_c Cᵀ C (3V, 3V): the couplers' contribution to the vehicle block of [K]_R (eq. 6)."""
        C = self.matrix(n_vehicles, active)
        return C.T @ (self.stiffness[:, None] * C)


def train_couplers(lead, trail, lever_lead, lever_trail, stiffness, ramp=0.0):
    return Couplers(np.asarray(lead, np.int64), np.asarray(trail, np.int64), np.asarray(lever_lead, float),
                    np.asarray(lever_trail, float), np.asarray(stiffness, float), float(ramp))


def ramp_steps(ramp, speeds, dt):
    """(S,): how many steps of travel the ramp (``Couplers.ramp``, m) is at each speed; 0 without one."""
    return np.asarray(ramp, float) / (np.asarray(speeds, float) * dt)


def ramp_left(entry, step, ramp_steps, before):
    """(S, V): the share of each vehicle's entry offset its couplers have not yet taken up at `step`,
    of the vehicles that entered at steps < `before`; entry (S, V) steps, ramp_steps (S,) (ramp_steps).
    The couplers take up an offset along a cycloid, r(x) = x − sin(2πx)/2π over the ramp (x from 0
    to 1; its first two derivatives vanish at both ends, so the joint's own stiff mode is hardly
    excited), the first share at the entry step itself: a ramp of one step of travel or less takes
    it all then (the jump at once)."""
    x = (step - entry + 1) / np.maximum(ramp_steps, 1.0)[:, None]
    on = (entry < before) & (entry <= step) & (x < 1.0)
    return np.where(on, 1.0 - x + np.sin(2.0 * np.pi * x) / (2.0 * np.pi), 0.0)


class CouplerSolve:
    """The exact coupler forces of a Newmark step of the bodies (module docstring), for the whole fleet.

    Ainv: (3V, 3V) = (M + γdtC + βdt²K)⁻¹ of the bodies (block diagonal)."""

    def __init__(self, couplers, n_vehicles, active, Ainv, dt, beta, gamma):
        self.couplers = couplers
        self.C = C = couplers.matrix(n_vehicles, active)
        self.dt, self.beta, self.gamma = dt, beta, gamma
        AinvCT = Ainv @ C.T                                            # (3V, n_c)
        S = np.diag(1.0 / couplers.stiffness) + beta * dt * dt * (C @ AinvCT)
        # products row by row (integrators.rowdot): a case gets the same bits alone and in any batch
        self._SinvT = np.ascontiguousarray(np.linalg.inv(S).T)        # n_c is small (one per joint)
        self._P = np.ascontiguousarray(AinvCT.T)                      # (n_c, 3V): Δa = −λ P
        self._CT = np.ascontiguousarray(C.T)
        # each coupler's two points: vehicle, and the coefficients of its (y_b, φ_b) in z = C_point q
        a = np.asarray(active, float)
        self.point_vehicle = np.stack([couplers.lead, couplers.trail], axis=1)            # (n_c, 2)
        lever = np.stack([couplers.lever_lead, couplers.lever_trail], axis=1)
        self.point_coef = np.stack([a[self.point_vehicle, 0], lever * a[self.point_vehicle, 1]], axis=-1)  # (n_c, 2, 2)
        self.coupled = couplers.vehicles

    @property
    def count(self):
        return self.couplers.count

    def forces(self, points, rest=None):
        """λ (S, n_c), N (tension of the spring positive), from every coupler point's free
        displacement at n+1, points (S, n_c, 2): [..., 0] on the leading body, [..., 1] on the trailing.
        rest: k_c δ0 (S, n_c) at n+1, the part of the entry jumps not yet taken up (:meth:`rest`),
        λ = k_c (δ − δ0); None: δ0 = 0."""
        delta = points[..., 0] - points[..., 1]
        if rest is not None:
            delta = delta - rest / self.couplers.stiffness
        return rowdot(np.ascontiguousarray(delta), self._SinvT)

    def entry_jump(self, entering, ic):
        """The change of λ when the initial condition ic (S, 3) is imposed on the vehicles `entering`
        (S, V) (each at its own entry, vehicles.entry_steps): k_c times the jump of δ, (S, n_c). A
        coupler between an entering vehicle and one already on the span takes the whole offset of
        the one; between two entering at once, the difference of their offsets. `entering` may
        also weigh each vehicle's offset (floats, :meth:`rest`)."""
        c = self.point_coef
        jump = ic[:, None, None, 0] * c[None, :, :, 0] + ic[:, None, None, 1] * c[None, :, :, 1]    # (S, n_c, 2)
        jump = jump * entering[:, self.point_vehicle]
        return (jump[..., 0] - jump[..., 1]) * self.couplers.stiffness

    def rest(self, entry, ic, step, ramp_steps, before):
        """k_c δ0 (S, n_c) at `step`: the part of the jumps of the vehicles that entered at steps <
        `before` (entry (S, V)) that the couplers have not yet taken up (``Couplers.ramp``,
        ramp_left); λ = k_c (δ − δ0). With a ramp of ``ramp_steps`` (S,) steps of travel a coupler
        reaches k_c δ smoothly instead of jumping; as the ramp shortens the response tends to the
        jump's at once, which a ramp of one step or less is. None when nothing is left to take up."""
        left = ramp_left(entry, step, ramp_steps, before)
        return self.entry_jump(left, ic) if left.any() else None

    def part(self, vehicles):
        """This solve's side of a component holding the fleet's vehicles `vehicles` (in its order)."""
        return CouplerPart(self, vehicles)

    def body_force(self, d):
        """Generalized coupler force on the bodies at displacements d (S, 3V): −Cᵀ k_c C d."""
        return -rowdot(rowdot(d, self._CT) * self.couplers.stiffness, self.C)


class CouplerPart:
    """What one vehicle component (some vehicles of the fleet, in its own DOF order) gives to and
    takes from the fleet's coupler solve: its coupler points' displacements, and λ applied to its bodies.

    Its points ("slots") are ordered by vehicle (component order), then coupler: a vehicle's slots
    are contiguous, :attr:`slots_of`, front joint before rear joint."""

    def __init__(self, solve, vehicles):
        self.solve = solve
        self.vehicles = [int(v) for v in np.atleast_1d(vehicles)]
        slots = [(loc, c, side) for loc, v in enumerate(self.vehicles)
                 for c, side in zip(*np.nonzero(solve.point_vehicle == v))]
        loc, c, side = (np.array(x, np.int64).reshape(-1) for x in zip(*slots)) if slots else (np.zeros(0, np.int64),) * 3
        self.slot_coupler, self.slot_side, self.slot_vehicle = c, side, loc      # slot_vehicle: in component order
        self._y, self._phi = 3 * loc, 3 * loc + 1
        self._coef = solve.point_coef[c, side]                         # (k, 2)
        self.slots_of = {}                                             # fleet vehicle -> slice of its slots
        for j, v in enumerate(self.vehicles):
            at = np.flatnonzero(loc == j)
            if at.size:
                self.slots_of[v] = slice(int(at[0]), int(at[-1]) + 1)
        cols = (3 * np.asarray(self.vehicles)[:, None] + np.arange(3)).ravel()
        self._P = np.ascontiguousarray(solve._P[:, cols])              # (n_c, 3V_part)
        self._C = np.ascontiguousarray(solve.C[:, cols])

    @property
    def count(self):
        """How many coupler points this component has (0: none of its vehicles is coupled)."""
        return int(self.slot_coupler.size)

    def points(self, d):
        """(S, k) displacement of this component's coupler points at its body displacements d (S, 3V_part)."""
        return d[:, self._y] * self._coef[:, 0] + d[:, self._phi] * self._coef[:, 1]

    def scatter(self, values, into):
        """Put points (S, k) of this component (or of one of its vehicles' slots) into the fleet's (S, n_c, 2)."""
        into[:, self.slot_coupler, self.slot_side] = values

    def correct(self, state, lam):
        """Add the couplers' action to the free Newmark state (d, v, a) at n+1, in place; returns Δd, Δv."""
        da = -rowdot(lam, self._P)
        d, v, a = state
        dd, dv = self.solve.beta * self.solve.dt * self.solve.dt * da, self.solve.gamma * self.solve.dt * da
        a += da
        d += dd
        v += dv
        return dd, dv

    def body_force(self, lam):
        """Generalized force on this component's bodies of the coupler forces λ (S, n_c): −Cᵀλ."""
        return -rowdot(lam, self._C)
