"""One analysis: a scenario at some speeds with one initial condition -> results per speed."""
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from . import budget, coupling
from .errors import InputError
from .impact import envelopes, impact
from .static import static_pass


@dataclass
class CaseResult:
    speed: float               # m/s
    speed_label: str
    initial_condition: str
    dt: float
    n_steps: int
    member_ids: list
    member_kinds: list
    member_planes: list
    joint_ids: list
    joint_planes: list
    member_divisor: np.ndarray  # area (truss) or section modulus (girder) per member
    static: dict               # member_max/min, joint_max/min (all members / joints)
    dynamic: dict              # same keys
    impact: dict               # member_pos/neg/gov, joint_pos/neg/gov
    tensile_steps: int         # steps with a tensile contact force (summed over wheels)
    tensile_wheels: int        # wheels that ever went tensile
    history: dict = field(default_factory=dict)
    irregularity: str = ""     # the track-irregularity realisation of the case (seed, PSD, band), "" if none
    bridge_kind: str = "truss"  # "truss" (member forces: axial, N) | "girder" (midpoint moments, N m)
    tensile_known: bool = True  # False: the contact forces were not all seen (a ROS run's), tensile_* are not counts


def selection(model, scenario):
    """Indices of the members and joints whose histories are kept."""
    out = scenario.outputs
    spec = model.spec

    def pick(choice, ids, report, key):
        if choice == "all":
            return np.arange(len(ids))
        wanted = report if choice == "report" else choice
        missing = [w for w in wanted if w not in ids]
        if missing:
            raise InputError(scenario.file if choice != "report" else spec.file,
                             f"outputs.{key}" if choice != "report" else f"report.{key}",
                             f"no {key[:-1]} {missing[0]!r} in bridge {spec.name!r}")
        return np.array([ids.index(w) for w in wanted], int)

    rep_m = _with_far(spec.report_members, model.member_ids, spec.far_member_offset)
    rep_j = _with_far(spec.report_joints, model.joint_ids, spec.far_joint_offset)
    return pick(out.members, model.member_ids, rep_m, "members"), pick(out.joints, model.joint_ids, rep_j, "joints")


def _with_far(ids, all_ids, offset):
    """Designated ids of the near plane, plus their far-plane counterparts (as the report's tables list them)."""
    out = list(ids)
    for i in ids:
        far = str(int(i) + int(offset)) if offset is not None and i.isdigit() else f"F{i}"
        if far in all_ids and far not in out:
            out.append(far)
    return out


def case_result(model, scenario, st, selected, speed, label, ic_name, dt, n_steps, dyn, tensile, histories=None,
                irregularity=""):
    """A CaseResult from a run's envelopes `dyn` and the static pass `st`: impacts of both signs
    (§5). `histories`, kept when outputs.history: (t, joint deflections, member forces) of the
    selected joints and members, and optionally (vehicle states, contact forces, vehicle ids).
    Used alike by the in-process run and by the ROS launcher's collected streams."""
    msel, jsel = selected
    static = {"member_max": st.member_max, "member_min": st.member_min, "joint_max": st.joint_max, "joint_min": st.joint_min}
    imp = {}
    for what, kinds in (("member", model.member_kinds), ("joint", None)):
        p, n_, g = impact(dyn[f"{what}_max"], dyn[f"{what}_min"], static[f"{what}_max"], static[f"{what}_min"],
                          kinds=kinds)
        imp[f"{what}_pos"], imp[f"{what}_neg"], imp[f"{what}_gov"] = p, n_, g
    hist = {}
    if scenario.outputs.history and histories is not None:
        t, joint, member, *vehicles = histories
        hist = {"t": t, "joint_deflection": joint, "member_force": member,
                "member_stress": member / model.stress_divisor[msel],
                "joint_ids": [model.joint_ids[j] for j in jsel], "member_ids": [model.member_ids[m] for m in msel],
                "static_s": st.s, "static_joint": st.joint[:, jsel], "static_member": st.member[:, msel]}
        if vehicles and vehicles[0] is not None:
            body, contact, vehicle_ids = vehicles
            hist.update(vehicle_state=body, contact_force=contact, vehicle_ids=list(vehicle_ids))
    return CaseResult(float(speed), label, ic_name, dt, int(n_steps), model.member_ids, model.member_kinds,
                      model.member_planes, model.joint_ids, model.joint_planes, model.stress_divisor, static, dyn, imp,
                      int(tensile.sum()), int((tensile > 0).sum()), hist, irregularity, model.kind)


def streamed_case_result(case, defl, force, states=None):
    """A CaseResult of one case (case.Case) from the responses a run streamed step by step (the ROS
    nodes'): joint deflections (N+1, nj) and member forces (N+1, nm) of every step, and, when every
    vehicle's state of every step arrived, states[v][n] = (body DOFs it has, contact forces)."""
    s, sc = case.setup, case.scenario
    model, N = s.model, case.n_steps
    msel, jsel = selection(model, sc)
    st = static_pass(model, s.fleet, s.layout, s.travel)
    body = np.zeros((N + 1, len(case.vehicle_ids), 3))
    contact = np.zeros((N + 1, s.layout.n_wheels))
    for v, per_step in enumerate(states or []):
        for n, (dofs, cf) in enumerate(per_step):
            body[n, v, :dofs.size] = dofs
            contact[n, case.wheels[v]] = cf
    histories = (np.arange(N + 1) * s.dt, defl[:, jsel], force[:, msel])
    if sc.outputs.vehicle_history and states is not None:
        histories += (body, contact, case.vehicle_ids)
    tensile = (contact[1:] < 0).sum(0) if states is not None else np.zeros(s.layout.n_wheels, int)
    r = case_result(model, sc, st, (msel, jsel), case.speed, case.speed_label, case.ic.name, s.dt, N,
                    envelopes(force, defl), tensile, histories,
                    irregularity="" if s.rails is None else s.rails.descriptions[0])
    r.tensile_known = states is not None
    return r


def simulate(scenario, speeds=None, labels=None, ic=None, model=None, progress=None, seeds=None):
    """Run one initial condition (or one per case) at several speeds; returns one CaseResult per
    speed, in the order given. Cases are integrated together only when they share a dt
    (coupling.setups), so each result is the one that case gives alone. `seeds`: one per speed, the
    track-irregularity realisation of each case (coupling.setups)."""
    speeds = list(scenario.speeds if speeds is None else speeds)
    labels = list(scenario.speed_labels if labels is None else labels)
    ic = scenario.initial_conditions[0] if ic is None else ic
    ics = list(ic) if isinstance(ic, (list, tuple)) else [ic] * len(speeds)   # one per case, or shared
    groups = coupling.setups(scenario, speeds, model=model, seeds=seeds)
    first = groups[0][1]
    model = first.model
    msel, jsel = selection(model, scenario)
    check_budget(scenario, groups, (msel, jsel))
    st = static_pass(model, first.fleet, first.layout, first.travel)
    results = [None] * len(speeds)
    for index, case in groups:
        if scenario.solver.coupling == "partitioned":
            batches = [(index, case)]
        else:
            batches = [(index[i:i + 1], coupling.CaseSetup(model, case.fleet, case.layout, case.dt, case.n_steps[i:i + 1],
                                                           case.speeds[i:i + 1], case.entry_x, case.travel,
                                                           limits=case.limits,
                                                           rails=None if case.rails is None else case.rails.subset([i])))
                       for i in range(index.size)]
        for rows, b in batches:
            for i, r in zip(rows, _run_batch(scenario, b, [ics[i] for i in rows], (msel, jsel), st, progress)):
                results[i] = r
                r.speed_label = labels[i]
    return results


def check_budget(scenario, groups, selected, batches=None, parallel=1, what="run", **realisations):
    """budget.check of the cases of coupling.setups `groups`, before anything is allocated.
    batches: the (speed indices) of each integration (default: simulate's own batching);
    `realisations` (realisations=True, batch_size, count_where): budget.check's, for a realisations sweep."""
    first = groups[0][1]
    order = np.concatenate([idx for idx, _ in groups])
    speeds = np.empty(order.size)
    dts = np.empty(order.size)
    n_steps = np.empty(order.size)
    for idx, case in groups:
        speeds[idx], dts[idx], n_steps[idx] = case.speeds, case.dt, case.n_steps
    if batches is None:
        mono = scenario.solver.coupling != "partitioned"
        batches = [[i] for i in order] if mono else [idx for idx, _ in groups]
    return budget.check(scenario, first.model, first.fleet, first.layout, first.travel, speeds, dts, n_steps,
                        [n_steps[list(b)] for b in batches], selected, parallel, what, **realisations)


def _run_batch(scenario, b, ics, selected, st, progress):
    """Integrate the cases of one CaseSetup together; CaseResults in its order (labels set by the caller)."""
    out = scenario.outputs
    msel, jsel = selected
    rec = coupling.Recorder(b.model, b.speeds.size, int(b.n_steps.max()), msel, jsel, out.history,
                            b.fleet, out.vehicle_history)
    run = coupling.run_partitioned if scenario.solver.coupling == "partitioned" else coupling.run_monolithic
    with threadpool_limits(1):            # small matrices: BLAS threads only contend
        tensile = run(b, scenario, ics if len(ics) > 1 else ics[0], rec, progress)
    results = []
    take = (lambda x: x) if b.speeds.size == 1 else np.copy      # one case: its histories are the recorder's
    for s in range(b.speeds.size):
        dyn = {key: v[s] for key, v in rec.env.items()}
        histories = None
        if out.history:
            ns = int(b.n_steps[s]) + 1
            histories = (take(rec.t[:ns]), take(rec.joint[:ns, s]), take(rec.member[:ns, s]))
            if rec.vehicle_history:
                histories += (take(rec.body[:ns, s]), take(rec.contact[:ns, s]), b.fleet.ids)
        results.append(case_result(b.model, scenario, st, selected, b.speeds[s], "", ics[s].name, b.dt,
                                   b.n_steps[s], dyn, tensile[s], histories,
                                   irregularity="" if b.rails is None else b.rails.descriptions[s]))
    return results
