"""Bounded work: the size of a run estimated before anything is allocated, and refused with the
estimate and the key to change when it would not fit.

Two limits, both the user's to raise (`--max-steps`, `--max-memory`; kept on the solver spec as
`max_steps`, `max_memory`):

* integration steps, summed over the cases (steps × cases): DEFAULT_MAX_STEPS;
* memory: the largest integration batch (time histories of the outputs asked for, the engine's
  matrices and states for the bridge DOFs, vehicles and wheels), times the batches run side by
  side, plus the static pass (R-447 §5) over the train's travel. Default: half the machine's RAM.

A track-irregularity profile whose grid alone would not fit is refused before it is allocated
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

    @property
    def memory(self):
        return self.batch_bytes * self.parallel + self.static_bytes * self.parallel


def static_positions(model, layout, travel):
    ds = float(np.min(np.diff(model.deck_x))) / 100.0
    return travel / ds + 2 + layout.n_wheels * model.deck_x.size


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


def estimate(scenario, model, fleet, layout, travel, batches, selected, parallel=1):
    """Estimate for `batches`: [(n_steps array of the batch's cases)], `parallel` at a time;
    `selected`: (member indices, joint indices) whose histories are kept (analysis.selection)."""
    out = scenario.outputs
    n, nw, V = model.n, layout.n_wheels, len(fleet.ids)
    m = 2 * model.deck_x.size
    nm, nj = len(selected[0]), len(selected[1])
    steps, worst, worst_hist = 0.0, 0.0, 0.0
    for n_steps in batches:
        n_steps = np.asarray(n_steps, float)
        S, n_rec = n_steps.size, float(n_steps.max()) + 1
        steps += float(n_steps.sum())
        hist = 0.0
        if out.history:
            hist = n_rec * S * 8 * (1 + nj + 2 * nm)             # t, deflections, forces (+ stresses)
            if out.vehicle_history:
                hist += n_rec * S * 4 * (3 * V + nw)             # float32 body states, contact forces
            hist *= 2 if S > 1 else 1                             # each case's copy out of the batch
        engine = (8 * 14 * n * n + 8 * S * (m * m + 12 * n + 24 * nw + 10 * 3 * V)
                  + 8 * 10 * (3 * V) ** 2 + 8 * 4 * nw * 3 * V + 8 * 6 * (n + m) ** 2)
        if hist + engine > worst:
            worst, worst_hist = hist + engine, hist
    ns = static_positions(model, layout, travel)
    static = 8 * ns * (m + len(model.joint_ids) + len(model.member_ids) + 1) + 8 * 3 * min(ns * nw, STATIC_CHUNK) * 4
    return Estimate(steps, worst, static, max(1, int(parallel)), worst_hist)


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
    panel = float(np.min(np.diff(model.deck_x))) / (coupling.STEPS_PER_PANEL * v)
    if dt < coupling.accuracy_dt(model, solver, v) and dt < panel:
        return "trains (the vehicles' springs, dampers and masses set the stability limit)"
    if dt == panel:
        return "speeds"
    return "solver.steps_per_mode" if solver.modes_kept is None or solver.steps_per_mode > 1000 else "solver.modes_kept"


def check(scenario, model, fleet, layout, travel, speeds, dts, n_steps, batches, selected, parallel=1, what="run"):
    """Refuse (InputError) a run whose steps or memory exceed the limits; returns the Estimate.
    speeds, dts, n_steps: per speed; batches: the n_steps of each integration batch's cases."""
    max_steps, max_memory = limits_of(scenario.solver)
    est = estimate(scenario, model, fleet, layout, travel, batches, selected, parallel)
    speeds, dts = np.asarray(speeds, float), np.asarray(dts, float)
    if est.steps > max_steps:
        key = _step_key(scenario, model, speeds, dts, travel)
        i = int(np.argmax(n_steps))
        raise InputError(scenario.file, key,
                         f"the {what} needs {est.steps:.3g} integration steps over its cases (the longest case "
                         f"{float(n_steps[i]):.3g}: travel {travel:.4g} m at {speeds[i]:.4g} m/s + extra_time "
                         f"{scenario.solver.extra_time:.4g} s, dt {dts[i]:.3g} s), above --max-steps {max_steps:.3g}; "
                         f"change {key} or raise --max-steps")
    if est.memory > max_memory:
        if est.static_bytes > est.batch_bytes:
            key, fix = "trains (the train's travel, for the static pass)", "shorten the train"
        elif est.history_bytes > 0.5 * est.batch_bytes:
            key, fix = "outputs.history", "set outputs.history or outputs.vehicle_history false, or select fewer outputs"
        else:
            key, fix = "trains (vehicles and wheels)", "use fewer vehicles or a smaller bridge model"
        if est.parallel > 1:
            fix += ", or use fewer --workers / a smaller --batch"
        raise InputError(scenario.file, key,
                         f"the {what} needs about {_gb(est.memory)} of memory ({est.parallel} batch(es) side by side of "
                         f"{_gb(est.batch_bytes)}, {_gb(est.history_bytes)} of it time histories; static pass "
                         f"{_gb(est.static_bytes)}), above --max-memory {_gb(max_memory)}; {fix}, or raise --max-memory")
    return est
