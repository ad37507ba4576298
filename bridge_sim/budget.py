"""Bounded work: the size of a run estimated before anything is allocated, and refused with the
estimate and the key to change when it would not fit.

Two limits, both the user's to raise (`--max-steps`, `--max-memory`; kept on the solver spec as
`max_steps`, `max_memory`):

* integration steps, summed over the cases (steps × cases): DEFAULT_MAX_STEPS;
* memory: the largest integration batch (time histories of the outputs asked for, the engine's
  matrices and states for the bridge DOFs, vehicles and wheels, the track-irregularity profiles
  of its cases), times the batches run side by side, plus the static pass (R-447 §5) over the
  train's travel, plus the results kept until the tables are written (one per case). Default:
  half the machine's RAM.

With `realisations:` the cases are speeds × initial conditions × realisations × models, counted
from `count` and `round` without listing them (a count of 10⁹ is refused, not enumerated). A
track-irregularity profile whose grid alone would not fit is refused before it is allocated
(check_profiles, called where the profiles are made).

The estimates are upper bounds of what coupling.Recorder, the components and static.static_pass
allocate; they count bytes, never time.
"""
import os
from dataclasses import dataclass

import numpy as np

from .errors import InputError

DEFAULT_MAX_STEPS = 1e8
STATIC_CHUNK = 2_000_000          # static.static_pass works on this many wheel positions at a time
# A CaseResult kept in the sweep's process until the tables are written (envelopes, statics,
# impacts, ids, the entry; with realisations the samples' rows): measured 10 kB (test_warren, 48
# members and joints) to 20 kB (devils_river, 114) once unpickled; bounded by
RESULT_BYTES, RESULT_BYTES_PER_ITEM = 4096, 256


def default_max_memory():
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 4 * 2**30


def limits_of(solver):
    ms = getattr(solver, "max_steps", None)
    mm = getattr(solver, "max_memory", None)
    return (DEFAULT_MAX_STEPS if ms is None else float(ms)), (default_max_memory() if mm is None else float(mm))


def _gb(x):
    return f"{x / 2**30:.3g} GB" if x >= 2**27 else f"{x / 2**20:.3g} MB"


@dataclass
class Estimate:
    steps: float               # case-steps, all cases
    batch_bytes: float         # the largest batch
    static_bytes: float
    parallel: int              # batches side by side
    history_bytes: float       # of the largest batch, the time histories
    profile_bytes: float = 0.0     # of the largest batch, the track-irregularity profiles
    result_bytes: float = 0.0      # the results kept, all cases
    cases: float = 0.0

    @property
    def memory(self):
        return self.batch_bytes * self.parallel + self.static_bytes * self.parallel + self.result_bytes


def static_positions(model, layout, travel):
    ds = float(np.min(np.diff(model.deck_x))) / 100.0
    return travel / ds + 2 + layout.n_wheels * model.deck_x.size


def _irregular(scenario):
    """(specs, profiles per case): every irregularity a case may ride (the tracks' own and the
    realisation models'), and how many profiles one case needs at most."""
    specs = [t.irregularity for t in scenario.tracks if getattr(t, "irregularity", None) is not None]
    rs = getattr(scenario, "realisations", None)
    models = [m.irregularity for m in (rs.models if rs else []) if m.irregularity is not None]
    return specs + models, (len(scenario.tracks) if models else len(specs))


def profile_memory(scenario, model, cases, total):
    """Bytes of the track-irregularity profiles of a batch of `cases` cases, in a process that
    makes `total` profiles in all: each profile's grid (kept, and copied into the batch's
    irregularity.WheelRails), the largest one's peak while it is made, and the latest KEEP random
    profiles the process keeps (irregularity.realise). A case has its own profiles with
    realisations (its seed), else every case rides the same."""
    from . import irregularity
    specs, per_case = _irregular(scenario)
    if not specs:
        return 0.0
    span = (float(model.deck_x[0]), float(model.deck_x[-1]))
    sizes = [irregularity.profile_bytes(sp, span) for sp in specs]
    n, kept, peak = (max(x[i] for x in sizes) for i in range(3))
    P = per_case * (cases if getattr(scenario, "realisations", None) else 1)
    return P * (kept + 64.0 * n) + peak + min(irregularity.KEEP, total) * kept


def check_profiles(scenario, items, span):
    """Refuse (InputError) the profiles [(track index, spec)] a batch is about to make when their
    grids alone exceed --max-memory, naming the key that sets the grid of the largest; `span` =
    (x of the first, of the last deck joint)."""
    from . import irregularity
    if not items:
        return
    _, max_memory = limits_of(scenario.solver)
    sizes = [irregularity.profile_bytes(spec, span) for _, spec in items]
    n_max = max(x[0] for x in sizes)
    need = sum(x[1] for x in sizes) + 64.0 * n_max * len(items) + max(x[2] - x[1] for x in sizes)
    if need <= max_memory:
        return
    t, spec = items[max(range(len(items)), key=lambda i: sizes[i][0])]
    lo, hi = irregularity.window(spec, span)
    h, n, _ = irregularity.grid_spacing(spec, lo, hi)
    file, key = spec.where or (scenario.file, f"tracks[{t}].irregularity")
    sub, why, fix = {
        "harmonic": ("wavelength", f"the wavelength / {irregularity.HARMONIC_POINTS}", "use a longer wavelength"),
        "measured": ("file", "a quarter of the file's closest points' spacing", "thin out the file's closest points"),
    }.get(spec.model, ("band", f"the band's shortest wavelength / {irregularity.POINTS_PER_WAVELENGTH} or finer",
                       "raise the band's shortest wavelength"))
    more = f" ({len(items)} profiles)" if len(items) > 1 else ""
    raise InputError(file, f"{key}.{sub}",
                     f"the profile grid needs {n:.3g} points (spacing {h:.3g} m, {why}, over the {hi - lo:.4g} m of "
                     f"span and approaches) and about {_gb(need)} of memory{more}, above --max-memory "
                     f"{_gb(max_memory)}; {fix}" + (", or use a smaller --batch" if more else "") + ", or raise --max-memory")


def realisation_batches(scenario, n_steps, dts, batch_size=None):
    """(batches, runs, side by side) of a realisations sweep, counted, not listed: per dt, the
    largest batch sweep.plan makes of a round (one model's `round` realisations × initial
    conditions × the dt's speeds), each case at that dt's longest n_steps; the runs of every speed
    (realisations × models × initial conditions); the batches of a round, which run side by side."""
    from .sweep import REALISATION_BATCH, even_batch
    rs = scenario.realisations
    size = batch_size or REALISATION_BATCH
    per_speed = len(scenario.initial_conditions) * min(rs.round, rs.count)
    batches, in_round = [], 0
    for dt in dict.fromkeys(np.asarray(dts).tolist()):
        idx = np.nonzero(np.asarray(dts) == dt)[0]
        batches.append(np.full(even_batch(idx.size * per_speed, size), float(np.max(np.asarray(n_steps)[idx]))))
        in_round += len(rs.models) * -(-idx.size * per_speed // size)
    return batches, float(rs.count) * len(rs.models) * len(scenario.initial_conditions), in_round


def estimate(scenario, model, fleet, layout, travel, batches, selected, parallel=1, steps=None, cases=None):
    """Estimate for `batches`: [(n_steps array of the batch's cases)], `parallel` at a time;
    `selected`: (member indices, joint indices) whose histories are kept (analysis.selection).
    `steps`, `cases`: the run's case-steps and cases when the batches are only its largest ones
    (realisation_batches); default the batches' own."""
    out = scenario.outputs
    n, nw, V = model.n, layout.n_wheels, len(fleet.ids)
    m = 2 * model.deck_x.size
    nm, nj = len(selected[0]), len(selected[1])
    total = float(sum(np.asarray(b).size for b in batches)) if cases is None else float(cases)
    rs = getattr(scenario, "realisations", None)
    profiles_made = total * max(1, _irregular(scenario)[1]) if rs else float(len(_irregular(scenario)[0]))
    sum_steps, worst, worst_hist, worst_prof = 0.0, 0.0, 0.0, 0.0
    for n_steps in batches:
        n_steps = np.asarray(n_steps, float)
        S, n_rec = n_steps.size, float(n_steps.max()) + 1
        sum_steps += float(n_steps.sum())
        hist = 0.0
        if out.history:
            hist = n_rec * S * 8 * (1 + nj + 2 * nm)             # t, deflections, forces (+ stresses)
            if out.vehicle_history:
                hist += n_rec * S * 4 * (3 * V + nw)             # float32 body states, contact forces
            hist *= 2 if S > 1 else 1                             # each case's copy out of the batch
        engine = (8 * 14 * n * n + 8 * S * (m * m + 12 * n + 24 * nw + 10 * 3 * V)
                  + 8 * 10 * (3 * V) ** 2 + 8 * 4 * nw * 3 * V + 8 * 6 * (n + m) ** 2)
        prof = profile_memory(scenario, model, S, profiles_made)
        if hist + engine + prof > worst:
            worst, worst_hist, worst_prof = hist + engine + prof, hist, prof
    ns = static_positions(model, layout, travel)
    static = 8 * ns * (m + len(model.joint_ids) + len(model.member_ids) + 1) + 8 * 3 * min(ns * nw, STATIC_CHUNK) * 4
    results = total * (RESULT_BYTES + RESULT_BYTES_PER_ITEM * (len(model.member_ids) + len(model.joint_ids)))
    return Estimate(sum_steps if steps is None else float(steps), worst, static, max(1, int(parallel)), worst_hist,
                    worst_prof, results, total)


def _step_key(scenario, model, speeds, dts, travel):
    """The key that makes the step count large, for the refusal."""
    from . import coupling
    solver = scenario.solver
    i = int(np.argmax((travel / speeds + solver.extra_time) / dts))
    v, dt = speeds[i], dts[i]
    crossing = travel / v
    if solver.extra_time > crossing:
        return "solver.extra_time"
    span = float(model.deck_x[-1] - model.deck_x[0])
    if travel > 1000 * span:
        return "trains (the train's length and gaps)"
    if crossing > 1000.0:                              # over a quarter of an hour on the span
        return "speeds"
    if solver.dt is not None:
        return "solver.dt"
    from . import irregularity
    if dt == irregularity.wave_dt(scenario, v):
        spec, key = min(irregularity.irregular_specs(scenario), key=lambda sk: irregularity.shortest_wave(sk[0])[0])
        key = spec.where[1] if spec.where else key
        return f"{key}.{irregularity.shortest_wave(spec)[1]} (its shortest wave sets the automatic dt)"
    panel = float(np.min(np.diff(model.deck_x))) / (coupling.STEPS_PER_PANEL * v)
    if dt < coupling.accuracy_dt(model, solver, v) and dt < panel:
        return "trains (the vehicles' springs, dampers and masses set the stability limit)"
    if dt == panel:
        return "speeds"
    return "solver.steps_per_mode" if solver.modes_kept is None or solver.steps_per_mode > 1000 else "solver.modes_kept"


def _profile_key(scenario, model):
    """(file, key) of the irregularity whose grid is the largest."""
    from . import irregularity
    span = (float(model.deck_x[0]), float(model.deck_x[-1]))
    spec = max(_irregular(scenario)[0], key=lambda sp: irregularity.profile_bytes(sp, span)[0])
    file, key = spec.where or (scenario.file, "tracks[0].irregularity")
    return file, f"{key}.{irregularity.shortest_wave(spec)[1]}"


def check(scenario, model, fleet, layout, travel, speeds, dts, n_steps, batches, selected, parallel=1, what="run",
          realisations=False, batch_size=None, count_where=None):
    """Refuse (InputError) a run whose steps or memory exceed the limits; returns the Estimate.
    speeds, dts, n_steps: per speed; batches: the n_steps of each integration batch's cases.
    realisations: the run is the scenario's realisations sweep (batches are then counted from it,
    realisation_batches, with `batch_size` cases at most); count_where: (file, key) that set
    realisations.count (default the scenario's)."""
    max_steps, max_memory = limits_of(scenario.solver)
    speeds, dts = np.asarray(speeds, float), np.asarray(dts, float)
    steps = cases = None
    if realisations:
        batches, runs, in_round = realisation_batches(scenario, n_steps, dts, batch_size)
        steps, cases, parallel = runs * float(np.sum(n_steps)), runs * speeds.size, min(parallel, in_round)
    est = estimate(scenario, model, fleet, layout, travel, batches, selected, parallel, steps, cases)
    count_file, count_key = count_where or (scenario.file, "realisations.count")
    rs = scenario.realisations if realisations else None
    of = (f"{speeds.size} speed(s) × {len(scenario.initial_conditions)} initial condition(s) × {rs.count} "
          f"realisation(s) × {len(rs.models)} model(s) = {est.cases:.3g} cases") if rs else ""
    if est.steps > max_steps:
        file, key = scenario.file, _step_key(scenario, model, speeds, dts, travel)
        if rs and est.steps / rs.count <= max_steps:
            file, key = count_file, count_key
        i = int(np.argmax(n_steps))
        raise InputError(file, key,
                         f"the {what} needs {est.steps:.3g} integration steps over its cases (the longest case "
                         f"{float(n_steps[i]):.3g}: travel {travel:.4g} m at {speeds[i]:.4g} m/s + extra_time "
                         f"{scenario.solver.extra_time:.4g} s, dt {dts[i]:.3g} s" + (f"; {of}" if of else "") +
                         f"), above --max-steps {max_steps:.3g}; change {key} or raise --max-steps")
    if est.memory > max_memory:
        file = scenario.file
        if est.result_bytes > 0.5 * est.memory:
            if rs:
                file, key, fix = count_file, count_key, "run fewer realisations"
            else:
                key, fix = "speeds", "run fewer speeds or initial conditions"
            raise InputError(file, key, f"the {what} keeps {est.cases:.3g} results" + (f" ({of})" if of else "")
                             + f" until its tables are written, about {_gb(est.result_bytes)} of memory, above "
                             f"--max-memory {_gb(max_memory)}; {fix}, or raise --max-memory")
        if est.static_bytes > est.batch_bytes:
            key, fix = "trains (the train's travel, for the static pass)", "shorten the train"
        elif est.profile_bytes > 0.5 * est.batch_bytes:
            (file, key), fix = _profile_key(scenario, model), "use a coarser track irregularity or a smaller --batch"
        elif est.history_bytes > 0.5 * est.batch_bytes:
            key, fix = "outputs.history", "set outputs.history or outputs.vehicle_history false, or select fewer outputs"
        else:
            key, fix = "trains (vehicles and wheels)", "use fewer vehicles or a smaller bridge model"
        if est.parallel > 1:
            fix += ", or use fewer --workers / a smaller --batch"
        prof = f", {_gb(est.profile_bytes)} track profiles" if est.profile_bytes else ""
        raise InputError(file, key,
                         f"the {what} needs about {_gb(est.memory)} of memory ({est.parallel} batch(es) side by side of "
                         f"{_gb(est.batch_bytes)}, {_gb(est.history_bytes)} of it time histories{prof}; static pass "
                         f"{_gb(est.static_bytes)}), above --max-memory {_gb(max_memory)}; {fix}, or raise --max-memory")
    return est
