"""Realisations of the track irregularity: the scenario's `realisations:` section, the seed of each
realisation, and the rounds of sweeps that add realisations until the 95th percentile converges.

* Realisation k (0, 1, ...) gets the seed ``SeedSequence(seed).spawn(k + 1)[k]`` (as an integer):
  it depends on the base seed and k only, never on batching, workers or rounds. Every model
  (irregularity, e.g. FRA class) uses the same seeds, so models are compared on paired phases.
* A realisation changes only the track profile: the model sets every track's irregularity
  (`apply`) and the realisation's seed goes to the run (analysis.simulate(seeds=...): the first
  random track gets the seed, a second one seed + 1, ...).
* Realisations are added in rounds of `round`; after each, a model whose 95th-percentile interval
  is narrower than `tolerance` (percentage points) for every designated member and joint, speed and
  initial condition stops (the rule of `probabilistic.converged`). Rounds depend on the scenario
  only, so the count used is the same locally and on any cluster.
* The rule looks at the main side of each designated item only: its impact against its larger
  static extreme (the sign of its governing static force). A member whose static range has both
  signs also has a reversal side (a diagonal's −166 psi against +3970), whose small static value
  makes small increments large percentages; it is reported, never part of the rule. An item whose
  impact is undefined (impact.py: static below the floor of its kind, or zero) is counted apart and
  enters no percentile. Designated: the bridge file's `report.members` / `report.joints` with their
  far-plane counterparts, or the scenario's `outputs` selection where the bridge names none
  (report.designated).
"""
import dataclasses
from dataclasses import dataclass, field

import numpy as np

from . import probabilistic, results
from .errors import InputError


@dataclass
class Model:
    name: str
    irregularity: object = None      # replaces every track's irregularity; None: each track's own
    track_class: object = None       # or: each track's own, of this class (FRA 1-6, German low/high)


@dataclass
class RealisationSpec:
    count: int
    seed: int
    tolerance: float = None          # percentage points; None: run every realisation
    round: int = None                # realisations between convergence checks
    confidence: float = probabilistic.CONFIDENCE
    models: list = field(default_factory=list)


def parse(sec, tracks, traffic, span):
    """The `realisations:` mapping of a scenario (a config.Section); `span` = (x of the first, of the
    last deck joint)."""
    count = sec.number("count", positive=True, integer=True)
    from .units import show
    seed = sec.raw("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        # numpy's SeedSequence takes any whole number >= 0; samples.npz stores the base seed as int64
        raise InputError(sec.file, sec.key("seed"), f"expected a whole number from 0 to 2**63 - 1 = {MAX_SEED} "
                         f"(it is kept as a 64-bit integer), got {show(seed)}")
    tol = sec.number("tolerance", default=None, positive=True)
    rnd = sec.number("round", default=None, positive=True, integer=True)
    conf = sec.number("confidence", default=probabilistic.CONFIDENCE)
    if not 0.5 <= conf < 1:
        raise InputError(sec.file, sec.key("confidence"), f"expected a level between 0.5 and 1, got {conf!r}")
    own = [t.irregularity for t in tracks if getattr(t, "irregularity", None) is not None]
    random = [s for s in own if s.model in ("fra", "german")]
    models = []
    for m in sec.items("models", default=None):
        from .irregularity import check_start, parse_irregularity
        name = m.text("name")
        irr = parse_irregularity(m.raw("irregularity"), m.where("irregularity"), span)
        for tr in traffic:
            check_start(irr, tr.start, tr.direction, span, m.where("irregularity"))
        m.done()
        models.append(Model(name, irr))
    classes = sec.raw("classes", None)
    if classes is not None:
        if not isinstance(classes, list) or not classes:
            raise InputError(sec.file, sec.key("classes"), f"expected a non-empty list of track classes, got {classes!r}")
        kinds = {s.model for s in random}
        if len(kinds) != 1:
            raise InputError(sec.file, sec.key("classes"), "needs the tracks' irregularity to be fra or german "
                             f"(one of them), got {', '.join(sorted({s.model for s in own})) or 'none'}")
        kind = kinds.pop()
        from .irregularity import FRA, GERMAN
        for i, c in enumerate(classes):
            known = FRA if kind == "fra" else GERMAN
            if isinstance(c, bool) or c not in known:
                raise InputError(sec.file, f"{sec.key('classes')}[{i}]", f"unknown {'FRA track class' if kind == 'fra' else 'German spectrum'} "
                                 f"{c!r} (known: {', '.join(map(str, known))})")
            models.append(Model(f"FRA class {int(c)}" if kind == "fra" else f"German {c} disturbance", track_class=c))
    if not models:
        if not random:
            raise InputError(sec.file, sec.key("models"), "missing key (and no track has a random irregularity, "
                             "fra or german: every realisation would be the same)")
        models = [Model(random[0].describe().split(",")[0] if len(random) == 1 else "track irregularity")]
    names = [x.name for x in models]
    if len(set(names)) < len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError(sec.file, sec.key("models" if sec.has("models") else "classes"), f"model {dup!r} is given twice")
    sec.done()
    return RealisationSpec(count, seed, tol, rnd or (count if tol is None else min(count, 25)), conf, models)


MAX_SEED = 2**63 - 1        # realisations.seed: numpy takes any whole number >= 0, samples.npz keeps an int64


def realisation_seed(base, k):
    """The seed of realisation k: child k of SeedSequence(base), as a 63-bit integer. The child is
    built directly, SeedSequence(base, spawn_key=(k,)), which is what SeedSequence(base).spawn(k + 1)[k]
    returns, in O(1) instead of building the k children before it."""
    child = np.random.SeedSequence(base, spawn_key=(int(k),))
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


def realisation(spec, model, k):
    """The hashable descriptor a case carries: (model index, realisation index, seed)."""
    return (int(model), int(k), realisation_seed(spec.seed, k))


def apply(scenario, m):
    """A copy of the scenario whose tracks carry model m's irregularity (the seed of each case is
    given to the run: analysis.simulate(seeds=...)), and that keeps no time histories."""
    model = scenario.realisations.models[m]
    tracks = []
    for t in scenario.tracks:
        irr = model.irregularity if model.irregularity is not None else t.irregularity
        if irr is not None and model.track_class is not None:
            irr = dataclasses.replace(irr, track_class=model.track_class)
        tracks.append(dataclasses.replace(t, irregularity=irr))
    # no time histories: thousands of cases, and the statistics need only the envelopes
    return dataclasses.replace(scenario, tracks=tracks, outputs=dataclasses.replace(scenario.outputs, history=False))


# ---------------------------------------------------------------- samples of a run
@dataclass
class Samples:
    """Impacts (%) of every realisation run, per model: member[m] (K, n_ic, n_speed, n_members),
    joint[m] likewise, ok[m] (K, n_ic, n_speed); seeds[m] (K,); errors: failed cases' messages.
    member/joint: the governing impact (the larger of the two signs', §5). main[m], main_joint[m]:
    the impact against the item's larger static extreme only (the main side, the stopping rule's);
    reversal[m]: the members' impact against the other static extreme (NaN where the static range
    has one sign); tensile[m] (K, n_ic, n_speed): 1 where a contact force of the case went below
    zero, 0 where none did, -1 not known. NaN: an undefined impact (impact.py)."""
    models: list
    ics: list
    speeds: list
    labels: list
    member: dict
    joint: dict
    ok: dict
    seeds: dict
    errors: dict
    template: object = None          # one CaseResult (ids, kinds, planes, statics)
    main: dict = field(default_factory=dict)
    main_joint: dict = field(default_factory=dict)
    reversal: dict = field(default_factory=dict)
    tensile: dict = field(default_factory=dict)

    PER_MODEL = ("member", "joint", "ok", "main", "main_joint", "reversal", "tensile")

    def first(self, n):
        """The same samples, of the first n realisations of every model (seeds do not depend on rounds)."""
        return dataclasses.replace(self, **{f: {m: a[:n] for m, a in getattr(self, f).items()} for f in self.PER_MODEL},
                                   seeds={m: a[:n] for m, a in self.seeds.items()})


def main_sign(st_max, st_min):
    """True where an item's larger static extreme is its maximum (its main side is positive)."""
    return np.abs(np.asarray(st_max, float)) >= np.abs(np.asarray(st_min, float))


def gather(scenario, entries):
    """Samples from sweep entries carrying a `realisation` descriptor (any order, any rounds)."""
    spec = scenario.realisations
    ics = [c.name for c in scenario.initial_conditions]
    n_ic, n_sp = len(ics), len(scenario.speeds)
    by_model = {}
    template = None
    for e in entries:
        m, k, seed = e["realisation"]
        by_model.setdefault(m, {})[(k, ics.index(e["ic"]), scenario.speeds.index(e["speed"]))] = e
        if template is None and "result" in e:
            template = e["result"]
    out = Samples([spec.models[m].name for m in sorted(by_model)], ics, list(scenario.speeds),
                  list(scenario.speed_labels), {}, {}, {}, {}, {}, template)
    if template is None:
        return out
    nm, nj = len(template.member_ids), len(template.joint_ids)
    for m, cases in sorted(by_model.items()):
        K = 1 + max(k for k, _, _ in cases)
        mem, main, rev = (np.full((K, n_ic, n_sp, nm), np.nan) for _ in range(3))
        jnt, jmain = (np.full((K, n_ic, n_sp, nj), np.nan) for _ in range(2))
        ok = np.zeros((K, n_ic, n_sp), bool)
        tensile = np.full((K, n_ic, n_sp), -1, np.int8)
        seeds = np.zeros(K, np.int64)
        for (k, ic, i), e in cases.items():
            seeds[k] = e["realisation"][2]
            r = e.get("result")
            if r is None:
                out.errors[(m, k, ic, i)] = e.get("error", "")
                continue
            imp, st = r.impact, r.static
            mem[k, ic, i] = imp["member_gov"] * 100.0
            jnt[k, ic, i] = imp["joint_gov"] * 100.0
            big = main_sign(st["member_max"], st["member_min"])
            main[k, ic, i] = np.where(big, imp["member_pos"], imp["member_neg"]) * 100.0
            rev[k, ic, i] = np.where(big, imp["member_neg"], imp["member_pos"]) * 100.0
            jmain[k, ic, i] = np.where(main_sign(st["joint_max"], st["joint_min"]), imp["joint_pos"], imp["joint_neg"]) * 100.0
            t = results.tensile_contact(r)
            tensile[k, ic, i] = -1 if t is None else t
            ok[k, ic, i] = True
        out.member[m], out.joint[m], out.ok[m], out.seeds[m], out.main[m] = mem, jnt, ok, seeds, main
        out.main_joint[m], out.reversal[m], out.tensile[m] = jmain, rev, tensile
    return out


def rule_samples(samples, m, msel, jsel):
    """The samples the stopping rule checks, (K, n_ic, n_speed, items): the main side of the
    designated members, then of the designated joints (hand-made Samples without main_joint: the
    joints' governing impact)."""
    joints = samples.main_joint.get(m, samples.joint[m])
    return np.concatenate([samples.main[m][..., msel], joints[..., jsel]], axis=-1)


def converged(samples, m, msel, jsel, tolerance, confidence):
    """Whether model m's 95th percentile has converged on the main side of every designated item,
    at every speed and initial condition (over the realisations that ran there; an undefined
    impact is left out of the percentile, an item undefined in every realisation out of the rule)."""
    ok = samples.ok[m]
    x_all = rule_samples(samples, m, msel, jsel)
    for ic in range(ok.shape[1]):
        for i in range(ok.shape[2]):
            rows = ok[:, ic, i]
            if not rows.any():
                continue
            if not probabilistic.converged(x_all[rows, ic, i], tolerance, 95.0, confidence):
                return False
    return True


def stop_count(scenario, samples, m, msel, jsel):
    """(count, converged) that the rounds would use on these samples (the first n realisations of
    each round's end n): the seeds do not depend on the rounds, so this is what `run` gives."""
    spec = scenario.realisations
    K = samples.ok[m].shape[0]
    for n in range(spec.round, K + spec.round, spec.round):
        n = min(n, K)
        if spec.tolerance is not None and converged(samples.first(n), m, msel, jsel, spec.tolerance, spec.confidence):
            return n, True
    return K, False


def run(scenario, scenario_path, msel, jsel, progress=True, **sweep_args):
    """Every speed × initial condition × realisation case, in rounds; returns (entries, used) with
    used[m] the realisation count of model m and whether it converged."""
    from .sweep import sweep
    spec = scenario.realisations
    active = list(range(len(spec.models)))
    done = {m: 0 for m in active}
    conv = {m: False for m in active}
    entries = []
    while active:
        descs = [realisation(spec, m, k) for m in active for k in range(done[m], min(done[m] + spec.round, spec.count))]
        entries += sweep(scenario, scenario_path, realisations=descs, progress=progress, **sweep_args)
        samples = gather(scenario, entries)
        for m in list(active):
            done[m] = min(done[m] + spec.round, spec.count)
            if spec.tolerance is not None and m in samples.ok:
                conv[m] = converged(samples, m, msel, jsel, spec.tolerance, spec.confidence)
            if conv[m] or done[m] >= spec.count:
                active.remove(m)
        if progress and active:
            print(f"realisations: {', '.join(f'{spec.models[m].name} {done[m]}' for m in active)} "
                  f"(95th-percentile interval, main side, not yet within {spec.tolerance} points)")
    return entries, {m: (done[m], conv[m]) for m in done}
