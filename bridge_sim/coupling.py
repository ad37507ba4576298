"""Coupling: the one place that wires bridge and vehicles together (R-447 §2.6, eq. 6).

* ``partitioned``: the bridge and the vehicles are separate components that exchange only wheel
  kinematics (bridge -> vehicles) and contact forces (vehicles -> bridge), once per step. The ROS
  nodes run exactly these components; here they run in process, batched over several speeds.
* ``monolithic``: the coupled eq. (6) is assembled and solved at every step (one case at a time).
"""
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.linalg import block_diag

from . import integrators, irregularity, stability
from .integrators import (ellpack, newmark_correct, newmark_predict, rowdot, rowdot_into, sparse_rowdot_into,
                          woodbury_correct)
from .bridge import BridgeModel
from .contact import ContactMap, lumped_mass_into, to_deck_into, weights_at
from .errors import InputError
from .exchange import Exchange, VehicleEnd, check_finite
from .couplers import ramp_left, ramp_steps
from .vehicles import G_ACC, VehicleComponent, build_fleet, entry_steps


@njit(cache=True)
def _newmark_bridge_step(d, v, a, forces, idx, w, deck_dofs, dt, beta, gamma, AKT, ACT, has_c, AinvT,
                         unsprung, has_mu, Md, PT, Q):
    """One Newmark step n -> n+1 of the bridge, with the wheel forces at n+1 (compiled as one call:
    it is the bridge's whole hot path, in process and in the bridge node).

    a_{n+1} = A⁻¹ (f_{n+1} − K d̃ − C ṽ) with the predictors d̃, ṽ and A = M + γdtC + βdt²K, written
    as A⁻¹f − (A⁻¹K) d̃ − (A⁻¹C) ṽ since f touches only the deck joints (eqs. 11–12). The unsprung
    masses riding the deck (eqs. 5, 8) enter through the Woodbury correction (integrators)."""
    S, n = d.shape
    nd2 = deck_dofs.size
    newmark_predict(d, v, a, dt, beta, gamma)
    anew = np.empty((S, n))
    rowdot_into(d, AKT, anew)
    for s in range(S):
        for col in range(n):
            anew[s, col] = -anew[s, col]
    if has_c:
        cv = np.empty((S, n))
        rowdot_into(v, ACT, cv)
        for s in range(S):
            for col in range(n):
                anew[s, col] -= cv[s, col]
    deck = np.empty((S, nd2))
    to_deck_into(forces, idx, w, deck)                     # eqs. (11)-(12): joint loads, compressive positive
    for s in range(S):
        for j in range(nd2):
            dof = deck_dofs[j]
            if dof < 0 or deck[s, j] == 0.0:
                continue
            fj = -deck[s, j]                           # DOFs are up positive
            for col in range(n):
                anew[s, col] += fj * AinvT[dof, col]
    if has_mu:
        lumped_mass_into(idx, w, unsprung, Md)
        woodbury_correct(anew, PT, Q, Md, deck_dofs)
    newmark_correct(d, v, a, anew, dt, beta, gamma)


class BridgeComponent:
    """Integrates the bridge for a batch of S cases.

    Takes in: contact forces (S, n_w) for the step n -> n+1 (N, compressive positive).
    Gives out: wheel kinematics (w, ẇ, ẅ) at step n, each (S, n_w), and the DOF state.
    """

    def __init__(self, model, layout, scheme, dt, speeds, unsprung_mass=None, initial_forces=None):
        self.model, self.layout, self.dt = model, layout, dt
        self.speeds = np.asarray(speeds, float)
        self.S = self.speeds.size
        self.contact = ContactMap(model.deck_x, model.plane_spacing, layout.lateral)
        self._x_start = np.ascontiguousarray(layout.x_start, float)
        self._direction = np.ascontiguousarray(layout.direction, float)
        # The unsprung masses never leave the rail (§2.2), so their inertia Mu·ẅ (eq. 5) is the
        # bridge's: it is added to the bridge mass at the deck joints under the wheels (eq. 8),
        # implicitly, and the vehicles send the contact force less that term.
        mu = None if unsprung_mass is None else np.asarray(unsprung_mass, float)
        self.unsprung = mu if mu is not None and np.any(mu > 0) else None
        dofs = model.deck_dofs if self.unsprung is not None else None
        self.integ = integrators.make(scheme, model.M, model.C, model.K, dt, moving_dofs=dofs)
        self.step_index = 0
        self._kin = None                   # kinematics()'s buffer and its views
        zero = np.zeros((self.S, model.n))
        f0 = zero if initial_forces is None else self.loads(initial_forces, 0)
        d0 = zero if initial_forces is None else model.static(f0)
        self.state = self.integ.start(d0, zero, f0, self.moving_mass(0))
        if not self.integ.explicit:
            ig = self.integ
            self._AKT = np.ascontiguousarray((ig.Ainv @ ig.K).T)
            self._ACT = np.ascontiguousarray((ig.Ainv @ ig.C).T)
            m = model.deck_dofs.size
            self._Md = np.empty((self.S, m, m))
            mu = np.zeros(layout.n_wheels) if self.unsprung is None else np.ascontiguousarray(self.unsprung)
            self._step_constants = (model.deck_dofs, dt, ig.beta, ig.gamma, self._AKT, self._ACT, ig.has_c, ig.AinvT,
                                    mu, self.unsprung is not None)
            self._woodbury = ig.moving_mass_terms
            self._warm_up()

    def _warm_up(self):
        """Load (or compile) the step kernels now, on zero cases, not inside the first step (where a
        ROS node's lockstep deadline is running)."""
        n, nw = self.model.n, self.layout.n_wheels
        e = np.empty((0, n))
        idx, w = np.empty((0, nw, 4), np.int64), np.empty((0, nw, 4))
        _newmark_bridge_step(e, e.copy(), e.copy(), np.empty((0, nw)), idx, w, *self._step_constants, self._Md[:0],
                             *self._woodbury)
        weights_at(self._x_start, self._direction, np.empty(0), 0.0, self.contact.deck_x, self.contact.lam, idx, w)

    def moving_mass(self, n):
        """Unsprung mass lumped onto the deck joints at step n (eqs. 5, 8): Md = Σ Mu_i w_i w_iᵀ, (S, 2nd, 2nd)."""
        if self.unsprung is None:
            return None
        idx, w = self.weights(n)
        return self.contact.lumped_mass(idx, w, self.unsprung)

    def positions(self, n):
        return self.layout.positions(n * self.dt, self.speeds)

    def weights(self, n):
        """Contact weights at step n; each step's are computed once (kinematics and loads share them)."""
        cache = getattr(self, "_weights", None)
        if cache is None or cache[0] != n:
            shape = (self.S, self.layout.n_wheels, 4)
            if cache is not None:          # overwritten: a step's weights are used within the step (keep() drops them)
                idx, w = cache[1], cache[2]
            else:
                idx, w = np.empty(shape, np.int64), np.empty(shape)
            weights_at(self._x_start, self._direction, self.speeds, n * self.dt, self.contact.deck_x, self.contact.lam, idx, w)
            self._weights = cache = (n, idx, w)
        return cache[1], cache[2]

    def loads(self, forces, n):
        """DOF load vector (S, n_dof) of wheel forces at the positions of step n (eqs. 11–12)."""
        idx, w = self.weights(n)
        return -rowdot(self.contact.to_deck(forces, idx, w), self.model.Jdeck)

    def kinematics(self):
        """Eqs. (7)–(8): displacement, velocity and acceleration of the bridge at step n under every wheel.

        With Newmark the vehicles integrate to step n+1 on a prediction from these, so they are
        sampled where the wheels will be at n+1 (where the returned forces act): the v·dt the wheels
        travel is then not lost and the coupling stays second order. Central difference uses the
        forces at n, so it samples at the positions of step n.
        """
        n = self.step_index if self.integ.explicit else self.step_index + 1
        idx, w = self.weights(n)
        d, v, a = self.integ.kinematics(self.state)
        # One buffer, overwritten every step (the step's users take them within the step), and
        # the same three views of it: allocations a step cost the ROS nodes' hot path.
        if self._kin is None:              # (made again after keep(), which changes S)
            out = np.empty((3,) + idx.shape[:2])
            self._kin = (out, (out[0], out[1], out[2]))
        self.contact.kinematics_at_wheels(d, v, a, self.model.deck_dofs, idx, w, self._kin[0])
        return self._kin[1]

    def step(self, forces):
        """Advance n -> n+1. Newmark takes the forces at n+1, central difference those at n."""
        n_load = self.step_index if self.integ.explicit else self.step_index + 1
        if not self.integ.explicit:
            idx, w = self.weights(n_load)
            if forces.shape != idx.shape[:2] or not forces.flags.c_contiguous:
                forces = np.ascontiguousarray(np.broadcast_to(forces, idx.shape[:2]), float)
            d, v, a = self.state
            _newmark_bridge_step(d, v, a, forces, idx, w, *self._step_constants, self._Md, *self._woodbury)
        else:
            self.integ.step(self.state, self.loads(forces, n_load), self.moving_mass(n_load))
        self.step_index += 1

    @property
    def displacement(self):
        return self.state[0]

    @property
    def rates(self):
        """DOF velocities and accelerations (V, A) at step n, as the integrator knows them then
        (central difference: V estimated, A of step n - 1; integrators.CentralDifference.kinematics)."""
        return self.integ.kinematics(self.state)[1:]

    def keep(self, mask):
        """Go on with only the cases in `mask` (the others have finished)."""
        self.speeds = self.speeds[mask]
        self.S = self.speeds.size
        self.state = [x[mask] for x in self.state]
        self._weights = None
        self._kin = None
        if hasattr(self, "_Md"):
            self._Md = self._Md[:self.S]   # the moving-mass scratch of the cases left (a leading slice: contiguous)


# ---------------------------------------------------------------- run set-up
@dataclass
class CaseSetup:
    model: BridgeModel
    fleet: object
    layout: object
    dt: float
    n_steps: np.ndarray        # per speed
    speeds: np.ndarray
    entry_x: tuple
    travel: float              # distance the train travels until its last wheel leaves the span, m
    notes: list = field(default_factory=list)
    limits: object = None      # stability.Limits
    rails: object = None       # irregularity.WheelRails of the cases, or None (level rails)


def travel_distance(layout, deck_x):
    """Distance until every wheel has left the span (and the first has entered)."""
    exit_x = np.where(layout.direction > 0, deck_x[-1], deck_x[0])
    return float(np.max(layout.direction * (exit_x - layout.x_start)))


MIN_STEPS_PER_PANEL = 4     # a user dt must keep at least this many steps per panel crossing
MIN_STEPS_PER_PERIOD = 10   # and this many per period of the bridge's first mode
STEPS_PER_PANEL = 40        # the default dt keeps this many


def accuracy_dt(model, solver, speed):
    """dt for accuracy from the modes kept and the speed: `steps_per_mode` steps per period of the
    highest mode kept (mode `modes_kept`, or by default every mode up to `max_frequency`), and at
    least STEPS_PER_PANEL steps per panel crossing."""
    f = model.modes().frequencies
    if solver.modes_kept is not None:
        f_cut = f[min(solver.modes_kept, f.size) - 1]
    else:
        kept = f[f <= solver.max_frequency]
        f_cut = kept[-1] if kept.size else f[0]
    panel = float(np.min(np.diff(model.deck_x)))
    return min(1.0 / (solver.steps_per_mode * f_cut), panel / (STEPS_PER_PANEL * speed))


def default_dt(model, solver, speed, limit=float("inf")):
    """The automatic dt of one case: accuracy_dt, and at most stability.SAFETY times the stability
    limit `limit` of the integrator and the exchange (stability.limits). Depends on this case only."""
    return min(accuracy_dt(model, solver, speed), stability.SAFETY * limit)


def case_limits(scenario, model, fleet, layout):
    """stability.Limits of the scenario's integrator and coupling (one per set-up: no speed enters)."""
    return stability.limits(model, fleet, layout, scenario.solver.integrator, scenario.solver.coupling)


def case_dt(scenario, model, speed, lim):
    """dt of one case (speed): the user's solver.dt, checked against the stability limit `lim` and
    the panel crossing, or default_dt, shortened where a track irregularity's shortest wave needs
    it (irregularity.wave_dt: a user's dt too long for the wave is refused, an automatic one adapts)."""
    solver = scenario.solver
    if solver.dt is None:
        return min(default_dt(model, solver, speed, lim.dt), irregularity.wave_dt(scenario, speed))
    dt = solver.dt
    if dt >= lim.dt:
        what = lim.governing()
        if solver.integrator == "central_difference" and lim.dt == lim.bridge:
            detail = f"2/ω_max = {2.0 / model.omega_max:.6g} s (ω_max = {model.omega_max:.6g} rad/s)"
        else:
            detail = f"set by {what}"
        alt = ("use dt < {:.6g} s or the newmark integrator" if solver.integrator == "central_difference"
               else "use dt < {:.6g} s")
        raise InputError(scenario.file, "solver.dt",
                         f"dt = {dt:.6g} s is above the {solver.integrator.replace('_', '-')} "
                         f"{solver.coupling} stability limit {lim.dt:.6g} s; {detail}; " + alt.format(lim.dt))
    t1 = 1.0 / model.modes(1).frequencies[0]
    if dt > t1 / MIN_STEPS_PER_PERIOD:
        raise InputError(scenario.file, "solver.dt",
                         f"dt = {dt:.6g} s gives {t1 / dt:.3g} steps per period of the bridge's first mode "
                         f"(T1 = {t1:.4g} s); the accuracy limit is {MIN_STEPS_PER_PERIOD}: "
                         f"use dt <= {t1 / MIN_STEPS_PER_PERIOD:.6g} s")
    panel = float(np.min(np.diff(model.deck_x)))
    crossing = panel / speed
    if dt > crossing / MIN_STEPS_PER_PANEL:
        raise InputError(scenario.file, "solver.dt",
                         f"dt = {dt:.6g} s gives {crossing / dt:.3g} steps per panel crossing at {speed:.6g} m/s "
                         f"(a wheel crosses the {panel:.4g} m panel in {crossing:.4g} s); the accuracy limit is "
                         f"{MIN_STEPS_PER_PANEL} steps: use dt <= {crossing / MIN_STEPS_PER_PANEL:.6g} s")
    return dt


def _prepare(scenario, speeds, model):
    speeds = np.atleast_1d(np.asarray(scenario.speeds if speeds is None else speeds, float))
    if np.any(speeds <= 0) or not np.all(np.isfinite(speeds)):
        raise InputError(scenario.file, "speeds", "a speed must be finite and greater than zero")
    if model is None:
        model = BridgeModel(scenario.bridge, condense=scenario.solver.condense, damping=scenario.damping)
    fleet, layout = build_fleet(scenario)
    if fleet.couplers is not None and scenario.solver.integrator != "newmark":
        raise InputError(scenario.file, "solver.integrator",
                         "trains with couplers need the newmark integrator (the coupler forces are solved implicitly)")
    travel = travel_distance(layout, model.deck_x)
    if travel <= 0:
        raise InputError(scenario.file, "trains", "the train never reaches the span (check start and direction)")
    lim = case_limits(scenario, model, fleet, layout)
    dts = np.array([case_dt(scenario, model, v, lim) for v in speeds])
    irregularity.check_resolution(scenario, speeds, dts)       # the shortest wave, against these dts
    t1 = 1.0 / model.modes(1).frequencies[0]
    short = travel / speeds + scenario.solver.extra_time < t1
    if short.any():
        v = speeds[np.argmax(short)]
        raise InputError(scenario.file, "speeds" if scenario.solver.extra_time == 0 else "solver.extra_time",
                         f"at {v:.6g} m/s the run lasts {travel / v + scenario.solver.extra_time:.3g} s, less than "
                         f"the bridge's first period T1 = {t1:.4g} s: the peak response would come after it ends "
                         f"(every impact near -100 %); check the speed, or set solver.extra_time to at least {t1:.4g} s")
    return speeds, model, fleet, layout, travel, lim, dts


def case_dts(scenario, speeds=None, model=None):
    """The dt of each case (speed), each from that case alone (case_dt)."""
    return _prepare(scenario, speeds, model)[-1]


def setups(scenario, speeds=None, model=None, seeds=None):
    """The cases (speeds) grouped by their dt: [(indices into speeds, CaseSetup)], in speed order
    within each group. Each case's dt depends on that case only, so a group gives the same numbers
    as each of its cases alone. `seeds`: one per speed, the realisation of each case's random track
    irregularity (irregularity.wheel_rails); default the scenario's."""
    speeds, model, fleet, layout, travel, lim, dts = _prepare(scenario, speeds, model)
    entry_x = (float(model.deck_x[0]), float(model.deck_x[-1]))
    out = []
    for dt in dict.fromkeys(dts.tolist()):
        idx = np.nonzero(dts == dt)[0]
        n_steps = np.ceil((travel / speeds[idx] + scenario.solver.extra_time) / dt).astype(int)
        rails = irregularity.wheel_rails(scenario, layout, speeds[idx], entry_x,
                                         None if seeds is None else np.asarray(seeds)[idx])
        out.append((idx, CaseSetup(model, fleet, layout, float(dt), n_steps, speeds[idx], entry_x, travel,
                                   limits=lim, rails=rails)))
    return out


def setup(scenario, speeds=None, model=None, seeds=None):
    """The set-up of cases that share one dt (see setups; a ValueError if they do not)."""
    groups = setups(scenario, speeds, model, seeds)
    if len(groups) > 1:
        raise ValueError("these speeds have different time steps; run them through coupling.setups")
    return groups[0][1]


# ---------------------------------------------------------------- recording
@njit(cache=True)
def _envelope(values, active, rows, mx, mn):
    """Running max/min of each response over the steps each case is active (row s of values is case rows[s])."""
    S, k = values.shape
    for s in range(S):
        if not active[s]:
            continue
        r = rows[s]
        for i in range(k):
            x = values[s, i]
            if x > mx[r, i]:
                mx[r, i] = x
            if x < mn[r, i]:
                mn[r, i] = x


@njit(cache=True)
def _respond_envelope(D, V, A, RT, VT, AT, rows_nz, vals_nz, out, tmp, active, rows, mx, mn):
    """out = D @ RT (+ V @ VT + A @ AT for a model with rate maps) (BridgeModel.response: the same
    maps, the same sums) and the running envelopes of it, in one compiled call (it runs every step).
    With the map's nonzeros (rows_nz, vals_nz, integrators.ellpack: a truss's member force reads
    four DOFs, a deflection one) only those are summed, to the same bits. VT empty: no rate maps."""
    if rows_nz.shape[0]:
        sparse_rowdot_into(D, rows_nz, vals_nz, out)
    else:
        rowdot_into(D, RT, out)
    if VT.shape[0]:
        for X, XT in ((V, VT), (A, AT)):
            rowdot_into(X, XT, tmp)
            for s in range(out.shape[0]):
                for i in range(out.shape[1]):
                    out[s, i] += tmp[s, i]
    _envelope(out, active, rows, mx, mn)


class Recorder:
    """Keeps the running envelopes of every member and joint, and histories of the outputs asked for."""

    def __init__(self, model, S, n_max, member_sel, joint_sel, history, fleet=None, vehicle_history=False, every=1):
        self.model, self.S = model, S
        self.member_sel, self.joint_sel = member_sel, joint_sel
        nm, nj = len(model.member_ids), len(model.joint_ids)
        self.history = history
        n_rec = n_max + 1 if history else 0
        self.t = np.zeros(n_rec)
        self.joint = np.zeros((n_rec, S, len(joint_sel)))
        self.member = np.zeros((n_rec, S, len(member_sel)))
        self.vehicle_history = vehicle_history and history
        if self.vehicle_history:
            nv, nw = len(fleet.ids), fleet.vehicle.size
            self.body = np.zeros((n_rec, S, nv, 3), np.float32)
            self.contact = np.zeros((n_rec, S, nw), np.float32)
        self.nj = nj
        self.n_out = nj + nm               # the deflection and member-force columns of BridgeModel.response
        # one (S, nj + nm) envelope pair; the per-kind views below share its memory
        self.env_max = np.full((S, nj + nm), -np.inf)
        self.env_min = np.full((S, nj + nm), np.inf)
        self.env = {"joint_max": self.env_max[:, :nj], "joint_min": self.env_min[:, :nj],
                    "member_max": self.env_max[:, nj:], "member_min": self.env_min[:, nj:]}
        RT = np.ascontiguousarray(model.response_map()[:, :self.n_out])     # BridgeModel.response's columns
        rates = model.rate_maps()
        if rates is not None:
            rates = tuple(np.ascontiguousarray(m[:, :self.n_out]) for m in rates)
        else:
            rates = (np.zeros((0, self.n_out)),) * 2
        nz = ellpack(RT)
        self._map = (RT,) + rates + (nz if nz is not None else (np.zeros((0, 1), np.int64), np.zeros((0, 1))))
        self._out = np.empty((S, self.n_out))                                   # the responses of the step
        self._tmp = np.empty((S, self.n_out)) if model.corrected else self._out[:0]
        self._all = np.arange(S)

    def record(self, n, t, D, active, body=None, contact=None, rows=None, rates=None):
        """Record step n of the cases `rows` (default: all), whose DOF states are D; rates: their
        DOF velocities and accelerations (V, A), which a ``corrected`` model's responses need
        (BridgeModel.response)."""
        if rows is None:
            rows = self._all
        D = np.ascontiguousarray(D, float)          # no copy when it already is
        out = self._out[:D.shape[0]]
        if self.model.corrected:
            if rates is None:
                raise ValueError("a dynamically condensed model's responses need the DOF velocities and "
                                 "accelerations (rates) of the state")
            V, A = (np.ascontiguousarray(x, float) for x in rates)
            tmp = self._tmp[:D.shape[0]]
        else:
            V = A = D
            tmp = self._tmp
        _respond_envelope(D, V, A, *self._map, out, tmp, np.asarray(active, bool), np.asarray(rows, np.int64),
                          self.env_max, self.env_min)
        if self.history:
            self.t[n] = t
            self.joint[n, rows] = out[:, self.joint_sel]
            self.member[n, rows] = out[:, self.nj + self.member_sel]
            if self.vehicle_history and body is not None:
                self.body[n, rows] = body
                self.contact[n, rows] = contact


# ---------------------------------------------------------------- the two loops
def run_partitioned(case, scenario, ic, recorder, progress=None):
    """Partitioned loop: the step exchange the ROS nodes drive (exchange.py), batched over speeds,
    with one vehicle component for every vehicle.

    Cases that have finished (slower speeds take more steps) are dropped from the batch as they end.
    """
    scheme = scenario.solver.integrator
    bridge = BridgeComponent(case.model, case.layout, scheme, case.dt, case.speeds, case.fleet.Mu)
    n_max = int(case.n_steps.max())
    exchange = Exchange(bridge, [slice(0, case.layout.n_wheels)], case.n_steps, names=["the vehicles"],
                        rails=case.rails)
    vehicles = VehicleEnd(VehicleComponent(case.fleet, case.layout, scheme, case.dt, case.speeds, ic, case.entry_x),
                          n_max)
    rows = np.arange(case.speeds.size)                 # case index of each batch row
    n_steps = case.n_steps
    next_finish = int(n_steps.min())               # the next step at which some case ends
    tensile = np.zeros_like(vehicles.component.tensile_steps)
    active = np.ones(rows.size, bool)              # every row in the batch: a case leaves it after its last step
    for n in range(n_max + 1):
        contact = vehicles.take(n, exchange.kinematics())       # bridge -> vehicles: wheel kinematics
        _record(recorder, n, case, exchange.displacement, vehicles.component, contact, rows=rows, active=active,
                rates=exchange.response_rates)
        if n == n_max:
            break
        if n >= next_finish:
            finished = n_steps[rows] <= n
            tensile[rows[finished]] = vehicles.component.tensile_steps[finished]
            keep = ~finished
            rows, active = rows[keep], active[keep]
            exchange.keep(keep)
            vehicles.keep(keep)
            next_finish = int(n_steps[rows].min())
        exchange.put(0, n, vehicles.give())           # vehicles -> bridge: contact forces
        exchange.advance()
        if progress is not None and n % 2000 == 0:
            progress(n, n_max)
    tensile[rows] = vehicles.component.tensile_steps
    return tensile


def _record(recorder, n, case, D, vehicles, forces, body=None, rows=None, active=None, rates=None):
    r = np.arange(D.shape[0]) if rows is None else rows
    if active is None:
        active = n <= case.n_steps[r]
    if body is None and recorder.vehicle_history:
        body = vehicles.body_state()[0]
    if rates is None:                  # (a full or statically condensed model: D alone)
        recorder.record(n, n * case.dt, D, active, body, forces, rows=r)
    else:
        recorder.record(n, n * case.dt, D, active, body, forces, rows=r, rates=rates)


def run_monolithic(case, scenario, ic, recorder, progress=None):
    """Eq. (6): assemble [M]_R, [C]_R, [K]_R and {F}_R of bridge + vehicles at every step and solve.

    One case (speed) at a time. State x = [bridge DOFs D, (y_b, φ_b, θ_b) of every vehicle].
    """
    if case.speeds.size != 1:
        raise ValueError("run_monolithic integrates one speed at a time")
    model, fleet, layout, dt = case.model, case.fleet, case.layout, case.dt
    n, V, nw = model.n, len(fleet.ids), fleet.vehicle.size
    contact = ContactMap(model.deck_x, model.plane_spacing, layout.lateral)
    Gbig = np.zeros((nw, 3 * V))                               # z = Gbig q
    Gbig[np.arange(nw)[:, None], 3 * fleet.vehicle[:, None] + np.arange(3)] = fleet.G
    Mv = block_diag(*fleet.M)
    explicit = scenario.solver.integrator == "central_difference"
    ic_vec = np.array([ic.bounce, ic.pitch, ic.roll]) if ic is not None else np.zeros(3)
    n_max = int(case.n_steps.max())
    tensile = np.zeros((1, nw), np.int64)
    k, c, mu = fleet.k, fleet.c, fleet.Mu
    Kc = 0.0 if fleet.couplers is None else fleet.couplers.stiffness_matrix(V, fleet.active)   # couplers (§2.2)
    rails = None if case.rails is None else case.rails.copy()
    entry = entry_steps(layout, case.speeds, dt, case.entry_x)      # (1, V): the same rule as partitioned
    ramp = ramp_steps(0.0 if fleet.couplers is None else fleet.couplers.ramp, case.speeds, dt)
    offsets = np.where(fleet.active, ic_vec, 0.0)                   # (V, 3): each vehicle's imposed offset

    def coupler_rest(step, before):
        """Cᵀ k_c δ0 at `step` of the entries at steps < `before` not yet taken up (couplers.ramp_left)."""
        if not ramp[0] or not ic_vec.any():
            return 0.0
        return Kc @ (ramp_left(entry, step, ramp, before)[0][:, None] * offsets).ravel()

    def track(step):
        """The rail under the wheels at a step, (r, ṙ, r̈), each (n_w,): zero on level rails."""
        if rails is None:
            return 0.0, 0.0, 0.0
        return tuple(q[0] for q in rails.at(step, dt))

    def matrices(step):
        idx, w = contact.weights(layout.positions(step * dt, case.speeds))
        W = np.zeros((nw, 2 * model.n_deck))
        np.add.at(W, (np.repeat(np.arange(nw), 4), idx[0].ravel()), w[0].ravel())
        Nb = W @ model.Jdeck                                   # w = Nb D (eq. 7)
        M = np.zeros((n + 3 * V, n + 3 * V)); K = np.zeros_like(M); C = np.zeros_like(M)
        M[:n, :n] = model.M + Nb.T @ (mu[:, None] * Nb)        # unsprung mass moves with the bridge (eqs. 5, 8)
        M[n:, n:] = Mv
        for A, coef, base in ((K, k, model.K), (C, c, model.C)):
            A[:n, :n] = base + Nb.T @ (coef[:, None] * Nb)
            A[:n, n:] = -Nb.T @ (coef[:, None] * Gbig)
            A[n:, :n] = A[:n, n:].T
            A[n:, n:] = Gbig.T @ (coef[:, None] * Gbig)
        K[n:, n:] += Kc
        F = np.concatenate([-Nb.T @ (fleet.P0 + mu * G_ACC), np.zeros(3 * V)])   # static wheel loads
        F[n:] += coupler_rest(step, step)                      # −Cᵀλ with λ = k_c (C q − δ0)
        if rails is not None:
            # the wheels ride v_b + r (eqs. 2-5): r, ṙ, r̈ are known forcing of both sides
            r, rd, rdd = track(step)
            spring = k * r + c * rd
            F[:n] -= Nb.T @ (spring + mu * rdd)
            F[n:] += Gbig.T @ spring
        return M, C, K, F, Nb

    x, v = np.zeros(n + 3 * V), np.zeros(n + 3 * V)
    M, C, K, F, Nb = matrices(0)
    a = np.linalg.solve(M, F - C @ v - K @ x)
    if explicit:
        v = v - 0.5 * dt * a                                   # v holds v_{n-1/2}
    for step in range(n_max + 1):
        v_now = v + 0.5 * dt * a if explicit else v
        new = entry[0] == step
        if new.any():
            if ic_vec.any():
                for j in np.nonzero(new)[0]:
                    x[n + 3 * j:n + 3 * j + 3] += offsets[j]
                F[n:] += coupler_rest(step, step + 1) - coupler_rest(step, step)   # a ramp takes it up later
                a = np.linalg.solve(M, F - C @ v_now - K @ x)
                if explicit:
                    v = v_now - 0.5 * dt * a
        z, zd = Gbig @ x[n:], Gbig @ v_now[n:]
        force = fleet.P0 + mu * (G_ACC + Nb @ a[:n]) + k * (Nb @ x[:n] - z) + c * (Nb @ v_now[:n] - zd)
        if rails is not None:
            r, rd, rdd = track(step)
            force = force + mu * rdd + k * r + c * rd
        if step > 0:
            tensile[0] += force < 0
        _record(recorder, step, case, x[None, :n], None, force[None], body=x[None, n:].reshape(1, V, 3),
                rates=(v_now[None, :n], a[None, :n]) if model.corrected else None)
        if step == n_max:
            break
        if explicit:
            a = np.linalg.solve(M, F - C @ v_now - K @ x)
            integrators.central_difference_advance(x, v, a, dt)
            M, C, K, F, Nb = matrices(step + 1)
        else:
            M, C, K, F, Nb = matrices(step + 1)
            gamma, beta = 0.5, 0.25                            # average acceleration, as integrators.Newmark
            newmark_predict(x[None], v[None], a[None], dt, beta, gamma)         # x, v: the predictors
            a_new = np.linalg.solve(M + gamma * dt * C + beta * dt * dt * K, F - C @ v - K @ x)
            newmark_correct(x[None], v[None], a[None], a_new[None], dt, beta, gamma)
        check_finite(x[None], step + 1, case.speeds)
        if progress is not None and step % 2000 == 0:
            progress(step, n_max)
    return tensile
