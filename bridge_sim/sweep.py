"""Sweeps: every speed × initial-condition case of a scenario, in parallel.

Cases (speed × initial condition) that share a time step are grouped into batches (one integration
per batch: the engine is vectorised over cases); the batching depends only on the scenario and `batch_size`, never on the
executor, so a local process pool and a Dask cluster give bitwise identical results. A batch that
fails is re-run case by case, so one failing case loses only itself; a case whose worker dies is
retried once, then reported.

With `realisations` (descriptors of montecarlo.realisation: model, index, seed) every case is also
run for each realisation: a case is (ic, speed index, realisation). A realisation changes only the
track profile, so a batch holds realisations of one model (montecarlo.apply), each case its seed.
"""
import collections
import ctypes
import functools
import os
import pickle
import signal
import threading
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from .errors import InputError, InputWarning, SimulationError


class Interrupted(BaseException):
    """SIGINT or SIGTERM during a sweep; `entries` holds every case, finished or not."""

    def __init__(self, signum, entries=None):
        super().__init__(signal.Signals(signum).name)
        self.signum, self.entries = signum, entries


def _worker_init():
    """In each local worker: Ctrl-C is the parent's to handle (no worker tracebacks), the worker
    dies with the thread that started it, so none is left writing after the parent has gone, and
    the input warnings of the scenario it loads again are not repeated (the parent showed them)."""
    warnings.simplefilter("ignore", InputWarning)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)       # the parent's handler is for the parent
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)     # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class _Pools:
    """The local pools alive, so that an interruption can stop their workers at once."""

    def __init__(self):
        self.lock = threading.Lock()
        self.pools = set()
        self.stop = threading.Event()
        # Held while a finished or failed case is reported (on_entry writes the tables): kill()
        # waits for a report in progress, and every later one sees the stop, so nothing is written
        # into tables the caller closes after the interruption. Reentrant: the serial path reports
        # on the main thread, where SIGINT may interrupt a report.
        self.reporting = threading.RLock()

    def new(self):
        pool = ProcessPoolExecutor(max_workers=1, initializer=_worker_init)
        with self.lock:
            self.pools.add(pool)
        return pool

    def close(self, pool):
        with self.lock:
            self.pools.discard(pool)
        pool.shutdown(wait=not self.stop.is_set(), cancel_futures=True)

    def kill(self):
        """Stop every worker now (SIGKILL: a worker mid-write leaves only its temporary file); once
        it returns, no case is reported any more."""
        with self.reporting:
            self.stop.set()
        with self.lock:
            pools = list(self.pools)
        for pool in pools:
            for proc in list(getattr(pool, "_processes", {}).values()):   # no public API before 3.14
                try:
                    proc.kill()
                except (OSError, AttributeError):
                    pass


BATCH_SIZE = 16      # cases per integration; see plan()
REALISATION_BATCH = 128  # with realisations: cases of one speed share a batch (64 ran ~1.3x faster per case-step than 16, 128 5-10 % faster than 64)


def even_batch(n_cases, size):
    """Cases per batch when plan splits n_cases into even batches of at most `size`."""
    n_batches = -(-n_cases // size)
    return -(-n_cases // n_batches)


def plan(scenario, batch_size=None, model=None, realisations=None):
    """Batches of cases [(ic index, speed index), ...], in speed order (similar step counts
    together), initial conditions mixed: one integration serves them all. Only cases that share a
    time step are batched (each case's dt depends on that case alone, coupling.case_dts), so a case
    gives the same bits alone and in any batch. The batching depends only on the scenario and
    `batch_size`, never on the executor, so local and Dask runs agree bitwise.
    With `realisations`, cases are (ic, speed index, realisation) and a batch holds one model's
    realisations, speed by speed (equal step counts together; each case carries its own profile)."""
    from . import coupling
    dts = coupling.case_dts(scenario, model=model)
    size = batch_size or (BATCH_SIZE if realisations is None else REALISATION_BATCH)
    n_ic = len(scenario.initial_conditions)
    groups = [None] if realisations is None else sorted({r[0] for r in realisations})
    batches = []
    for m in groups:
        for dt in dict.fromkeys(dts.tolist()):
            speeds = [i for i in range(len(scenario.speeds)) if dts[i] == dt]
            if m is None:
                cases = [(ic, i) for i in speeds for ic in range(n_ic)]
            else:
                cases = [(ic, i, r) for i in speeds for r in realisations if r[0] == m for ic in range(n_ic)]
            even = even_batch(len(cases), size)
            batches += [cases[i:i + even] for i in range(0, len(cases), even)]
    return batches


def run_batch(scenario_path, cases, overrides=None, history_dir=None, history_format="npz"):
    """Worker entry point (top level, so it pickles): returns [((ic, speed index), CaseResult)]."""
    from . import analysis
    from .config import load_scenario
    from .results import write_history
    scenario = load_scenario(scenario_path)
    apply_overrides(scenario, overrides)
    if history_dir is None:
        scenario.outputs.history = False    # not written: not kept either
    seeds = None
    if len(cases[0]) > 2:                    # one model per batch (plan), a seed per case
        from . import montecarlo
        scenario = montecarlo.apply(scenario, cases[0][2][0])
        seeds = [c[2][2] for c in cases]
    speeds = [scenario.speeds[c[1]] for c in cases]
    labels = [scenario.speed_labels[c[1]] for c in cases]
    ics = [scenario.initial_conditions[c[0]] for c in cases]
    results = analysis.simulate(scenario, speeds, labels, ics, model=_model(scenario),
                                **({"seeds": seeds} if seeds else {}))
    out = []
    for key, r in zip(cases, results):
        if history_dir is not None:
            write_history(history_dir, r, scenario.outputs.units, history_format)
        r.history = {}                      # written by the worker; do not ship it back
        out.append((tuple(key), r))
    return out


def _model(scenario):
    """The BridgeModel of the scenario's bridge, condensation and damping, built once per worker
    process (building it costs about as much as a few hundred steps, paid by every batch before):
    keyed by the pickled specs, so equal specs from separately loaded scenarios share it."""
    return _model_of(pickle.dumps((scenario.bridge, scenario.solver.condense, scenario.damping)))


@functools.lru_cache(maxsize=4)
def _model_of(specs):
    from .bridge import BridgeModel
    bridge, condense, damping = pickle.loads(specs)
    return BridgeModel(bridge, condense=condense, damping=damping)


def apply_overrides(scenario, overrides):
    for key, value in (overrides or {}).items():
        setattr(scenario.solver, key, value)


def _describe(exc):
    if isinstance(exc, (InputError, SimulationError)):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


def sweep(scenario, scenario_path, workers=None, scheduler=None, batch_size=None, overrides=None,
          history_dir=None, history_format="npz", progress=True, on_entry=None, batches=None, realisations=None):
    """Run every case. Returns a list of entries {speed, label, ic, result | error} in case order
    (with `realisations`, each entry also names its `realisation`). `on_entry(entry)` is called as
    each case finishes or fails. On SIGINT (or an Interrupted raised by a SIGTERM handler) the
    workers are stopped and Interrupted is raised with the entries so far."""
    from tqdm import tqdm
    workers = workers or (os.cpu_count() or 1)
    batches = plan(scenario, batch_size, realisations=realisations) if batches is None else batches
    entries = {c: {"speed": scenario.speeds[c[1]], "label": scenario.speed_labels[c[1]],
                   "ic": scenario.initial_conditions[c[0]].name, **({"realisation": c[2]} if len(c) > 2 else {})}
               for b in batches for c in b}
    bar = tqdm(total=len(entries), desc="cases", unit="case", disable=not progress, leave=True)
    args = dict(overrides=overrides, history_dir=history_dir, history_format=history_format)

    pools = _Pools()

    def done(out):
        with pools.reporting:
            if pools.stop.is_set():
                return
            for key, r in out:
                entries[key]["result"] = r
                if on_entry is not None:
                    on_entry(entries[key])
            bar.update(len(out))

    def fail(key, exc):
        with pools.reporting:
            if pools.stop.is_set():
                return
            entries[key]["error"] = _describe(exc)
            if on_entry is not None:
                on_entry(entries[key])
            bar.update(1)
            if progress:
                bar.write(f"case {entries[key]['label']} / {entries[key]['ic']} failed: {_describe(exc)}")

    try:
        if scheduler:
            _run_dask(scheduler, scenario_path, batches, args, done, fail)
        elif workers == 1:
            for cases in batches:
                _serial(scenario_path, cases, args, done, fail)
        else:
            _run_pool(workers, scenario_path, batches, args, done, fail, pools)
    except (KeyboardInterrupt, Interrupted) as exc:
        pools.kill()
        bar.close()
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        raise Interrupted(signum, [entries[k] for k in sorted(entries)]) from None
    bar.close()
    return [entries[k] for k in sorted(entries)]


def _serial(path, cases, args, done, fail):
    try:
        done(run_batch(path, cases, **args))
    except Exception as exc:
        if len(cases) == 1:
            fail(tuple(cases[0]), exc)
            return
        for c in cases:                     # isolate the failing case(s)
            try:
                done(run_batch(path, [c], **args))
            except Exception as exc1:
                fail(tuple(c), exc1)


def _run_pool(workers, path, batches, args, done, fail, pools=None):
    """`workers` slots side by side, each a one-worker process pool running one batch at a time, so a
    worker death names the batch it ran. A batch that dies or raises is split into its cases; a case
    whose worker dies is run once more, then reported; a case that raises is reported. A slot whose
    worker died gets a fresh one.

    Kept, rather than a distributed.LocalCluster driven by _run_dask (one fault path instead of two),
    for a measured reason (bench/pool_startup.py, 2 workers, 17 December 2026 on the 2-core machine):
    the pool reaches its first finished task in 0.1 s, LocalCluster in 9-16 s plus 3 s of import and
    2-4 s to close, against sweeps that often last under a minute."""
    todo = collections.deque((cases, 0) for cases in batches)
    lock = threading.Lock()
    pools = pools or _Pools()

    def slot():
        pool = None
        try:
            while True:
                with lock:
                    if not todo or pools.stop.is_set():
                        return
                    cases, tries = todo.popleft()
                pool = pool or pools.new()
                try:
                    out = pool.submit(run_batch, path, cases, **args).result()
                except BrokenProcessPool as exc:
                    pools.close(pool)
                    pool = None
                    if pools.stop.is_set():
                        return
                    with lock:
                        if len(cases) > 1:
                            todo.extend(([c], 0) for c in cases)
                        elif tries == 0:
                            todo.append((cases, 1))
                        else:
                            fail(tuple(cases[0]), RuntimeError(f"worker died twice running this case ({exc})"))
                except Exception as exc:
                    with lock:
                        if len(cases) > 1:
                            todo.extend(([c], tries) for c in cases)
                        else:
                            fail(tuple(cases[0]), exc)
                else:
                    with lock:
                        done(out)
        finally:
            if pool is not None:
                pools.close(pool)

    threads = [threading.Thread(target=slot, daemon=True) for _ in range(max(1, min(workers, len(batches))))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def _run_dask(address, path, batches, args, done, fail):
    """Batches on a Dask cluster. A failed batch is split into its cases (in parallel); a case whose
    worker was killed is run once more, then reported. Results are released as they arrive, so a
    later worker death costs no recomputation."""
    from distributed import Client
    from distributed import as_completed as dask_completed
    from distributed.scheduler import KilledWorker
    client = Client(address)
    try:
        jobs = {}

        def submit(cases, tries=0):
            f = client.submit(run_batch, path, cases, **args, pure=False)   # errors are not retried; worker deaths are (below)
            jobs[f.key] = (cases, tries)
            return f

        pending = dask_completed([submit(cases) for cases in batches])
        for f in pending:
            cases, tries = jobs.pop(f.key)
            try:
                out = f.result()
            except Exception as exc:
                if len(cases) > 1:
                    for c in cases:
                        pending.add(submit([c], tries))
                elif isinstance(exc, KilledWorker) and tries == 0:
                    pending.add(submit(cases, 1))   # the scheduler also blames tasks only queued on a dying worker
                else:
                    fail(tuple(cases[0]), exc)
            else:
                done(out)
            f.release()
    finally:
        client.close()

