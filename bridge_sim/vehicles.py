"""Vehicles (R-447 §2.2, §2.4, §2.5): moving forces, sprung masses and sprung rigid bodies.

Every vehicle carries three body DOFs q = (bounce y_b, pitch φ_b, roll θ_b), up positive, measured
from static equilibrium on rigid ground. Wheel i sits at longitudinal offset l_i from the body
centroid (positive forward) and lateral offset s_i = ±b, so the body point above it moves
z_i = y_b + l_i φ_b + s_i θ_b = G_i q. With wheel (bridge) displacement w_i:

    M_b ÿ_b + Σ [c_y (ż_i − ẇ_i) + k_y (z_i − w_i)]       = 0     eq. (2)
    I_b φ̈_b + Σ [c_y (ż_i − ẇ_i) + k_y (z_i − w_i)] l_i   = 0     eq. (3)
    J_b θ̈_b + Σ [c_y (ż_i − ẇ_i) + k_y (z_i − w_i)] s_i   = 0     eq. (4)

and the contact force at the rail (compressive positive), eq. (5) with the damper term added:

    F_i = M_u (g + ẅ_i) + k_y (w_i − z_i) + c_y (ẇ_i − ż_i) + P0_i

where P0_i is the wheel's share of the body weight (M_s g = M_b g / n for a symmetric body; in
general the static spring forces on rigid ground). Unused DOFs (pitch and roll of a sprung mass,
all DOFs of a moving force) have unit mass and no coupling, so they stay at rest.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import block_diag

from . import integrators
from .contact import WheelLayout
from .couplers import STIFF_FACTOR, CouplerSolve, ramp_left, ramp_steps, train_couplers
from .integrators import newmark_correct, newmark_predict, rowdot

G_ACC = 9.80665


@dataclass
class Fleet:
    """Arrays describing a set of vehicles and their wheels (no state)."""
    ids: list
    models: list
    M: np.ndarray       # (V, 3, 3)
    K: np.ndarray       # (V, 3, 3)
    C: np.ndarray       # (V, 3, 3)
    active: np.ndarray  # (V, 3) bool: DOFs the vehicle really has
    G: np.ndarray       # (n_w, 3) body-point kinematics of each wheel
    k: np.ndarray       # (n_w,) N/m
    c: np.ndarray       # (n_w,) N s/m
    Mu: np.ndarray      # (n_w,) kg unsprung mass per wheel
    P0: np.ndarray      # (n_w,) N static spring force (or applied force for moving_force)
    vehicle: np.ndarray  # (n_w,) vehicle index
    couplers: object = None  # couplers.Couplers between adjacent bodies, or None

    @property
    def static_force(self):
        """Static contact force of each wheel on rigid ground, N."""
        return self.P0 + self.Mu * G_ACC

    def subset(self, vehicles, couplers=True):
        """The vehicles `vehicles`; ``couplers=False``: without couplers (a component that takes part
        in the whole fleet's couplers through ``VehicleComponent(..., whole=...)``)."""
        vehicles = np.atleast_1d(vehicles)
        keep = np.isin(self.vehicle, vehicles)
        remap = -np.ones(len(self.ids), int)
        remap[vehicles] = np.arange(vehicles.size)
        couplers = None if self.couplers is None or not couplers else self.couplers.subset(vehicles)
        return Fleet([self.ids[v] for v in vehicles], [self.models[v] for v in vehicles], self.M[vehicles],
                     self.K[vehicles], self.C[vehicles], self.active[vehicles], self.G[keep], self.k[keep],
                     self.c[keep], self.Mu[keep], self.P0[keep], remap[self.vehicle[keep]], couplers)


def _vehicle_wheels(spec, rail_half):
    """(axle offset behind the vehicle's first axle, G row, side) for each wheel of a vehicle."""
    wheels = []
    if spec.model == "sprung_mass":
        return [(0.0, (1.0, 0.0, 0.0), 0.0)]
    b = spec.half_gauge if spec.half_gauge is not None else rail_half
    centroid = _centroid(spec)
    for a in spec.axles:
        l = centroid - a                     # l_i: positive for wheels ahead of the centroid
        for side in (-1.0, 1.0):             # near rail, far rail
            g = (0.0, 0.0, 0.0) if spec.model == "moving_force" else (1.0, l, side * b)
            wheels.append((a, g, side))
    return wheels


def build_fleet(scenario):
    """Vehicles of all trains of a scenario, in train order, and their wheel layout."""
    ids, models, Ms, Ks, Cs, act = [], [], [], [], [], []
    G, k, c, Mu, P0, veh = [], [], [], [], [], []
    x_start, direction, lateral, fronts, vdir = [], [], [], [], []
    joints = []                              # couplers: (lead, trail, l on lead, l on trail, k_c)
    for t_index, traffic in enumerate(scenario.traffic):
        track = scenario.track(traffic.track)
        offsets = traffic.train.axle_offsets()
        if traffic.train.couplers == "universal_joint":
            joints += _train_joints(traffic.train, len(ids))
        for spec, axle_pos in zip(traffic.train.vehicles, offsets):
            vi = len(ids)
            ids.append(spec.name if len(scenario.traffic) == 1 else f"{traffic.track}.{spec.name}")
            models.append(spec.model)
            front_behind = axle_pos[0]       # first axle of this vehicle behind the train's first axle
            fronts.append(traffic.start - traffic.direction * front_behind)
            vdir.append(traffic.direction)
            wheels = _vehicle_wheels(spec, track.rail_spacing / 2)
            g = np.array([w[1] for w in wheels])
            n = len(wheels)
            kw = np.full(n, spec.stiffness if spec.model != "moving_force" else 0.0)
            cw = np.full(n, spec.damping if spec.model != "moving_force" else 0.0)
            if spec.model == "moving_force":
                M = np.eye(3)
                active = np.zeros(3, bool)
                p0 = np.repeat(np.asarray(spec.axle_loads) / 2.0, 2)   # each axle load shared by its two wheels
                mu = np.zeros(n)
            else:
                if spec.model == "sprung_mass":
                    M = np.diag([spec.body_mass, 1.0, 1.0])
                    active = np.array([True, False, False])
                else:
                    M = np.diag([spec.body_mass, spec.pitch_inertia, spec.roll_inertia])
                    active = np.ones(3, bool)
                mu = np.full(n, spec.unsprung_mass)
                # Static spring forces on rigid ground: G^T k G q0 = (M_b g, 0, 0), P0 = k G q0
                Kg = (g * kw[:, None]).T @ g
                Kg_a = Kg[np.ix_(active, active)]
                q0 = np.zeros(3)
                q0[active] = np.linalg.solve(Kg_a, np.array([spec.body_mass * G_ACC, 0.0, 0.0])[active])
                p0 = kw * (g @ q0)
            Kv = (g * kw[:, None]).T @ g
            Cv = (g * cw[:, None]).T @ g
            Ms.append(M)
            Ks.append(Kv)
            Cs.append(Cv)
            act.append(active)
            G.append(g), k.append(kw), c.append(cw), Mu.append(mu), P0.append(p0), veh.append(np.full(n, vi))
            ax = np.array([w[0] for w in wheels])
            x_start.append(traffic.start - traffic.direction * (front_behind + ax))
            direction.append(np.full(n, traffic.direction))
            lateral.append(track.offset + np.array([w[2] for w in wheels]) * track.rail_spacing / 2)
    fleet = Fleet(ids, models, np.array(Ms), np.array(Ks), np.array(Cs), np.array(act), np.vstack(G),
                  np.concatenate(k), np.concatenate(c), np.concatenate(Mu), np.concatenate(P0), np.concatenate(veh),
                  train_couplers(*zip(*joints), ramp=scenario.solver.coupler_ramp) if joints else None)
    layout = WheelLayout(np.concatenate(veh), np.concatenate(x_start), np.concatenate(direction).astype(float),
                         np.concatenate(lateral), np.array(fronts), np.array(vdir, float), ids)
    return fleet, layout


def _train_joints(train, first):
    """Universal joints between the adjacent bodies of a train (R-447 §2.2), its first vehicle being
    vehicle `first` of the fleet. Each coupler point is on the centreline, midway between the last
    axle of the leading vehicle and the first axle of the trailing one."""
    out = []
    for j, (lead, trail, gap) in enumerate(zip(train.vehicles, train.vehicles[1:], train.gaps)):
        c_lead = _centroid(lead)
        c_trail = _centroid(trail)
        l_lead = c_lead - (lead.axles[-1] + 0.5 * gap)        # l = centroid − (distance behind the first axle)
        l_trail = c_trail + 0.5 * gap
        k_c = train.coupler_stiffness
        if k_c is None:
            k_c = STIFF_FACTOR * max(lead.stiffness * 2 * len(lead.axles), trail.stiffness * 2 * len(trail.axles))
        out.append((first + j, first + j + 1, l_lead, l_trail, k_c))
    return out


def _bodies_integrator(fleet, scheme, dt):
    """The integrator of the bodies of `fleet`, block-diagonal (3V × 3V)."""
    return integrators.make(scheme, block_diag(*fleet.M), block_diag(*fleet.C), block_diag(*fleet.K), dt)


def _centroid(spec):
    if spec.model == "sprung_mass":
        return 0.0
    return spec.centroid if spec.centroid is not None else 0.5 * (spec.axles[0] + spec.axles[-1])


def entry_steps(layout, speeds, dt, entry_x):
    """(S, V) int: the first step at which each vehicle's first axle is on the span. §5 imposes the
    initial bounce and roll then, "at the time of the entry of each vehicle on the span", coupled or
    not: a coupler between a vehicle that enters and one already on it takes the jump of its
    stretch (couplers.CouplerSolve.entry_jump). A vehicle already on the span at t = 0 enters at step 0."""
    x_in = np.where(layout.vehicle_direction > 0, entry_x[0], entry_x[1])
    distance = layout.vehicle_direction * (x_in - layout.vehicle_front)            # still to travel
    steps = np.ceil(distance[None, :] / (np.asarray(speeds, float)[:, None] * dt) - 1e-9)
    return np.maximum(steps, 0).astype(np.int64)


@njit(cache=True)
def _newmark_vehicles_step(d, v, a, w, wd, wdd, dt, beta, gamma, Ainv, K, C, G, k, c, vehicle, static_force, force):
    """One Newmark step of every vehicle body (eqs. 2–4 with dampers), each its own 3×3 system, on
    the wheel motion predicted at n+1 (Taylor, 2nd order); writes the contact force at n+1 (eq. 5
    less Mu·ẅ). States d, v, a (S, 3V) are advanced in place; Ainv (V, 3, 3) = (M + γdtC + βdt²K)⁻¹.
    Compiled as one call: it is the vehicles' whole hot path, in process and in every vehicle node."""
    S, nw = w.shape
    V = Ainv.shape[0]
    wp = np.empty((S, nw))
    wdp = np.empty((S, nw))
    a_new = np.empty_like(a)
    fb = np.empty(3 * V)
    r = np.empty(3)
    newmark_predict(d, v, a, dt, beta, gamma)     # d, v now hold the predictors d̃, ṽ
    for s in range(S):
        fb[:] = 0.0
        for i in range(nw):
            wp[s, i] = w[s, i] + dt * wd[s, i] + 0.5 * dt * dt * wdd[s, i]
            wdp[s, i] = wd[s, i] + dt * wdd[s, i]
            g = k[i] * wp[s, i] + c[i] * wdp[s, i]    # body generalized force of the wheel's spring and damper
            b = 3 * vehicle[i]
            for j in range(3):
                fb[b + j] += G[i, j] * g
        for u in range(V):
            b = 3 * u
            for j in range(3):
                acc = fb[b + j]
                for l in range(3):
                    acc -= K[u, j, l] * d[s, b + l] + C[u, j, l] * v[s, b + l]
                r[j] = acc
            for j in range(3):
                acc = 0.0
                for l in range(3):
                    acc += Ainv[u, j, l] * r[l]
                a_new[s, b + j] = acc
    newmark_correct(d, v, a, a_new, dt, beta, gamma)
    for s in range(S):
        for i in range(nw):
            b = 3 * vehicle[i]
            z = 0.0
            zd = 0.0
            for j in range(3):
                z += G[i, j] * d[s, b + j]
                zd += G[i, j] * v[s, b + j]
            force[s, i] = static_force[i] + k[i] * (wp[s, i] - z) + c[i] * (wdp[s, i] - zd)


@njit(cache=True)
def _complete_contact(sent, Mu, wdd, out, tensile):
    """Eq. (5) completed with the bridge acceleration under the wheels; counts tensile wheels
    (per case and wheel, and returns how many were tensile now)."""
    S, nw = sent.shape
    now = 0
    for s in range(S):
        for i in range(nw):
            f = sent[s, i] + Mu[i] * wdd[s, i]
            out[s, i] = f
            if f < 0.0:
                tensile[s, i] += 1
                now += 1
    return now


@njit(cache=True)
def _contact_then_newmark_step(sent, Mu, contact, tensile, d, v, a, w, wd, wdd, dt, beta, gamma, Ainv, K, C, G, k, c,
                               vehicle, static_force, force):
    """_complete_contact (eq. 5), then _newmark_vehicles_step (eqs. 2–5), in one compiled call: what
    ``VehicleComponent.contact_forces`` and ``step`` do one after the other, on the same numbers."""
    now = _complete_contact(sent, Mu, wdd, contact, tensile)
    _newmark_vehicles_step(d, v, a, w, wd, wdd, dt, beta, gamma, Ainv, K, C, G, k, c, vehicle, static_force, force)
    return now


class VehicleComponent:
    """Integrates a set of vehicles (one, or all of them) for a batch of S cases.

    Takes in: wheel kinematics (w, ẇ, ẅ) at step n, each (S, n_w).
    Gives out: contact forces (S, n_w) for the bridge's step n -> n+1 (eq. 5), and its state.
    """

    def __init__(self, fleet, layout, scheme, dt, speeds, initial_condition, entry_x, whole=None):
        """whole: (fleet, layout, indices) of the whole fleet when `fleet` holds only its vehicles
        `indices` (a vehicle node's car, ``Fleet.subset(..., couplers=False)``): the initial-condition
        steps and the couplers (couplers.py) are then the whole fleet's, of which this component
        gives its coupler points and takes λ (``exchange.VehicleEnd``)."""
        self.fleet, self.layout, self.dt = fleet, layout, dt
        self.speeds = np.asarray(speeds, float)
        S, V = self.speeds.size, len(fleet.ids)
        self.S, self.V = S, V
        # Block-diagonal (3V × 3V) matrices, states (S, 3V): plain 2-D algebra on the hot path.
        self.integ = _bodies_integrator(fleet, scheme, dt)
        whole_fleet, whole_layout, indices = whole if whole is not None else (fleet, layout, np.arange(V))
        nw = fleet.vehicle.size
        E = np.zeros((V, nw))
        E[fleet.vehicle, np.arange(nw)] = 1.0
        # body generalized force from wheel motion: f (S, V*3) = w @ Bk + wd @ Bc
        self.Bk = (E[:, None, :] * (fleet.G * fleet.k[:, None]).T[None]).reshape(V * 3, nw).T
        self.Bc = (E[:, None, :] * (fleet.G * fleet.c[:, None]).T[None]).reshape(V * 3, nw).T
        self.Gbig = (E[:, None, :] * fleet.G.T[None]).reshape(V * 3, nw).T     # z (S, n_w) = q (S, V*3) @ Gbig^T
        self._GbigT = np.ascontiguousarray(self.Gbig.T)
        # one initial condition for every case, or one per case (a batch may mix them)
        ics = initial_condition if isinstance(initial_condition, (list, tuple)) else [initial_condition] * S
        self.ic = np.array([[0.0, 0.0, 0.0] if c is None else [c.bounce, c.pitch, c.roll] for c in ics])   # (S, 3)
        self.entry_x = entry_x             # (x at span start for forward, x at span end for reverse)
        self.fleet_entry = entry_steps(whole_layout, self.speeds, dt, entry_x)   # (S, V whole), §5: each its own
        self.entry_step = self.fleet_entry[:, indices]
        self._entry_steps = set(np.unique(self.entry_step).tolist())    # steps at which some vehicle enters
        if not self.integ.explicit:
            # Newmark, compiled: each vehicle its own 3×3 system (the blocks of the block-diagonal one)
            blocks = [slice(3 * u, 3 * u + 3) for u in range(V)]
            self._Ainv = np.ascontiguousarray([self.integ.Ainv[b, b] for b in blocks])
            self._K, self._C = np.ascontiguousarray(fleet.K, float), np.ascontiguousarray(fleet.C, float)
            self._G = np.ascontiguousarray(fleet.G, float)
            self._static = np.ascontiguousarray(fleet.static_force, float)
            self._vehicle = np.ascontiguousarray(fleet.vehicle, np.int64)
            self._newmark_constants = (dt, self.integ.beta, self.integ.gamma, self._Ainv, self._K, self._C, self._G,
                                       fleet.k, fleet.c, self._vehicle, self._static)
            self._warm_up()
        self.couplers = self.part = None       # the whole fleet's coupler solve, and this component's side of it
        self._ramp = False                     # the couplers take up entry jumps at once (couplers.Couplers.ramp)
        self._ramp_until = -1
        wc = whole_fleet.couplers
        if wc is not None and wc.count:
            if self.integ.explicit:
                raise ValueError("couplers need the newmark integrator")
            ig = self.integ if whole is None else _bodies_integrator(whole_fleet, scheme, dt)
            solve = CouplerSolve(wc, len(whole_fleet.ids), whole_fleet.active, ig.Ainv, dt, ig.beta, ig.gamma)
            part = solve.part(indices)
            if part.count:
                self.couplers, self.part = solve, part
                # a coupled neighbour's entry jerks this component's vehicles too (_apply_entries)
                joined = np.unique(solve.point_vehicle[part.slot_coupler])
                self._entry_steps |= set(np.unique(self.fleet_entry[:, joined]).tolist())
                self._slot_incidence = np.zeros((part.count, V))        # coupler point -> its vehicle
                self._slot_incidence[np.arange(part.count), part.slot_vehicle] = 1.0
                self._ramp = wc.ramp > 0.0
                if self._ramp:       # the last step a joint may still be taking up a jump (a bound after keep too)
                    self._ramp_until = int(np.max(self.fleet_entry + np.ceil(self._ramp_steps())[:, None], initial=-1))
        self.coupler_force = np.zeros((S, 0 if self.couplers is None else self.couplers.count))   # λ, every coupler
        self.tensile_steps = np.zeros((S, nw), np.int64)
        self.tensile_total = 0             # wheel-steps with a tensile contact force, every case (a node's count)
        self.step_index = 0
        self.state = None
        self.contact_force = np.tile(fleet.static_force, (S, 1))   # eq. (5), at the last completed exchange
        self._sent = None
        self._free = None                  # the free step's contact forces, until finish_step
        self._reused = None                # contact_forces_and_step's (contact, forces) arrays

    def _warm_up(self):
        """Load (or compile) the step kernels now, on zero cases, not inside the first step (where a
        ROS node's lockstep deadline is running)."""
        nw = self.fleet.vehicle.size
        e = np.empty((0, 3 * self.V))
        w = np.empty((0, nw))
        _newmark_vehicles_step(e, e.copy(), e.copy(), w, w, w, self.dt, self.integ.beta, self.integ.gamma, self._Ainv,
                               self._K, self._C, self._G, self.fleet.k, self.fleet.c, self._vehicle, self._static,
                               w.copy())
        _complete_contact(w, self.fleet.Mu, w, w.copy(), np.empty((0, nw), np.int64))
        _contact_then_newmark_step(w, self.fleet.Mu, w.copy(), np.empty((0, nw), np.int64), e, e.copy(), e.copy(),
                                   w, w, w, *self._newmark_constants, w.copy())

    # --- helpers
    def _body_force(self, w, wd):
        return rowdot(w, self.Bk) + rowdot(wd, self.Bc)

    def _wheel_motion(self):
        d, v, _ = self.integ.kinematics(self.state)
        return rowdot(d, self._GbigT), rowdot(v, self._GbigT)

    def start(self, kinematics):
        w, wd, _ = kinematics
        zero = np.zeros((self.S, 3 * self.V))
        self.state = self.integ.start(zero, zero, self._body_force(w, wd))

    def _apply_entries(self, n, w, wd):
        """Initial bounce, pitch and roll are imposed when a vehicle's first axle enters the span (§5),
        each vehicle at its own entry. With couplers, the stretch of a coupler between a vehicle that
        enters and one that does not jumps (k_c times the jump of δ, CouplerSolve.entry_jump): the
        accelerations at n of both, in whichever component each is, follow from the new forces."""
        if n not in self._entry_steps:
            return
        has_ic = self.ic.any(axis=1)[:, None]        # cases without initial conditions are left untouched
        new = (self.entry_step == n) & has_ic
        reset = new
        if self.part is not None:
            # every component knows every vehicle's entry step, so each gets the same jump of λ at n;
            # with a ramp, only the share the couplers take up at the entry step (couplers.ramp_left)
            taken = (self.fleet_entry == n) & has_ic
            if self._ramp:
                taken = taken * (1.0 - ramp_left(self.fleet_entry, n, self._ramp_steps(), n + 1))
            jump = self.couplers.entry_jump(taken, self.ic)
            reset = new | (rowdot(np.abs(jump[:, self.part.slot_coupler]), self._slot_incidence) > 0.0)
        if not reset.any():
            return
        mask = (new[..., None] & self.fleet.active[None]).reshape(self.S, -1)
        ic = np.tile(self.ic, (1, self.V))
        self.state[0] = np.where(mask, self.state[0] + ic, self.state[0])
        f = self._body_force(w, wd)
        if self.part is not None:
            # λ at n after the jump: λ of the last step (= k_c (δ_n − δ0_n)) plus the jump it takes
            self.coupler_force = self.coupler_force + jump
            f = f + self.part.body_force(self.coupler_force)
            mask = (reset[..., None] & self.fleet.active[None]).reshape(self.S, -1)
        self.integ.reset_acceleration(self.state, f, mask)

    def step(self, kinematics):
        """Contact forces for the bridge step n -> n+1; advances the vehicles to n+1. With couplers
        the component must hold every coupled vehicle (else ``exchange.VehicleEnd`` runs the split)."""
        self.free_step(kinematics)
        lam = None
        if self.part is not None:
            if self.part.count != 2 * self.couplers.count:
                raise ValueError("this component holds some vehicles of a coupled train: step it through "
                                 "exchange.VehicleEnd, which exchanges the coupler points")
            points = np.empty((self.S, self.couplers.count, 2))
            self.part.scatter(self.coupler_points(), points)
            lam = self.coupler_forces(points)
        return self.finish_step(lam)

    def coupler_forces(self, points):
        """Step (b): λ (S, n_c) at n+1 of every coupler from every coupler point's free displacement,
        points (S, n_c, 2) (couplers.CouplerSolve.forces), after free_step (at n = step_index)."""
        return self.couplers.forces(points, self.coupler_rest(self.step_index + 1))

    def coupler_rest(self, step):
        """k_c δ0 (S, n_c) at `step` of the entries before it that the couplers have not yet taken up
        (``solver.coupler_ramp``, couplers.ramp_left); None without a ramp."""
        if step > self._ramp_until:
            return None
        return self.couplers.rest(self.fleet_entry, self.ic, step, self._ramp_steps(), step)

    def _ramp_steps(self):
        return ramp_steps(self.couplers.couplers.ramp, self.speeds, self.dt)

    def coupler_points(self):
        """(S, k) free displacements at n+1 of this component's coupler points (after free_step)."""
        return self.part.points(self.state[0])

    def free_step(self, kinematics):
        """Step (a) of the split (couplers.py): the vehicles advance freely to n+1 (no coupler forces)."""
        w, wd, wdd = kinematics
        dt = self.dt
        self._apply_entries(self.step_index, w, wd)
        f = self.fleet
        # Sent: eq. (5) less the unsprung inertia Mu·ẅ, which the bridge carries implicitly.
        if self.integ.explicit:
            z, zd = self._wheel_motion()
            force = f.static_force + f.k * (w - z) + f.c * (wd - zd)
            self.integ.step(self.state, self._body_force(w, wd))
        else:
            # Predict the wheel motion at n+1 from the kinematics at n (Taylor, 2nd order),
            # integrate the vehicle to n+1 on it, and send the contact force at n+1.
            force = np.empty((self.S, f.vehicle.size))
            d, v, a = self.state
            _newmark_vehicles_step(d, v, a, np.ascontiguousarray(w), np.ascontiguousarray(wd),
                                   np.ascontiguousarray(wdd), dt, self.integ.beta, self.integ.gamma, self._Ainv,
                                   self._K, self._C, self._G, f.k, f.c, self._vehicle, self._static, force)
        self._free = force

    def finish_step(self, lam=None):
        """Step (c): with the coupler forces λ (S, n_c) at n+1 (couplers.CouplerSolve.forces, or None
        without couplers), finish n -> n+1; returns the contact forces for the bridge's step."""
        force, self._free = self._free, None
        if lam is not None:
            # the bodies moved freely to n+1: add the exact coupler forces at n+1 (couplers.py)
            f = self.fleet
            self.coupler_force = lam
            dd, dv = self.part.correct(self.state, lam)
            force -= rowdot(dd, self._GbigT) * f.k + rowdot(dv, self._GbigT) * f.c
        self.step_index += 1
        self._sent = force
        return force

    def contact_forces_and_step(self, kinematics):
        """:meth:`contact_forces` then :meth:`step` on the same kinematics, for a driver that needs
        nothing in between (no state at n): (contact force at n, forces for n -> n+1). Where it can
        (Newmark, no couplers, no vehicle entering at this step) both run in one compiled call, the
        same arithmetic: a vehicle node's hot path, where every call a step costs (docs/ros.md).
        Then the two arrays returned are this component's own, overwritten by the next such call
        (an allocation a step cost the composed node system about 5 % of its CPU time)."""
        n = self.step_index
        if self._sent is None or self.integ.explicit or self.part is not None or n in self._entry_steps:
            return self.contact_forces(kinematics), self.step(kinematics)
        w, wd, wdd = kinematics
        sent = self._sent
        if self._reused is None:           # (made again after keep(), which changes S)
            self._reused = (np.empty_like(sent), np.empty_like(sent))
        # the forces sent at n are read (eq. 5 at n) before the step writes those for n+1 over them
        contact, force = self._reused
        d, v, a = self.state
        self.tensile_total += _contact_then_newmark_step(
            sent, self.fleet.Mu, contact, self.tensile_steps, d, v, a, np.ascontiguousarray(w),
            np.ascontiguousarray(wd), np.ascontiguousarray(wdd), *self._newmark_constants, force)
        self.contact_force = contact
        self.step_index = n + 1
        self._sent = force
        return contact, force

    def contact_forces(self, kinematics):
        """Eq. (5) at the instant of the last forces sent, completed with the bridge's acceleration
        under the wheels from the kinematics that followed; counts tensile (lifting) wheels."""
        if self._sent is None:
            return self.contact_force
        self.contact_force = np.empty_like(self._sent)
        self.tensile_total += _complete_contact(self._sent, self.fleet.Mu, np.ascontiguousarray(kinematics[2]),
                                                self.contact_force, self.tensile_steps)
        return self.contact_force

    def keep(self, mask):
        """Go on with only the cases in `mask` (the others have finished)."""
        self.speeds = self.speeds[mask]
        self.S = self.speeds.size
        self.state = [x[mask] for x in self.state]
        for name in ("entry_step", "fleet_entry", "tensile_steps", "contact_force", "ic", "coupler_force"):
            setattr(self, name, getattr(self, name)[mask])
        for name in ("_sent", "_free"):
            if getattr(self, name) is not None:
                setattr(self, name, getattr(self, name)[mask])
        self._reused = None

    def body_state(self):
        """(displacement, velocity, acceleration) of every vehicle body, each (S, V, 3)."""
        return tuple(x.reshape(self.S, self.V, 3) for x in self.integ.kinematics(self.state))
