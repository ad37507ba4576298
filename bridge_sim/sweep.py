"""Sweeps: every speed × initial-condition case of a scenario, in parallel.

Cases (speed × initial condition) are grouped into batches (one integration per batch: the engine
is vectorised over cases); the batching depends only on the scenario and `batch_size`, never on the
executor, so a local process pool and a Dask cluster give bitwise identical results. A batch that
fails is re-run case by case, so one failing case loses only itself; a case whose worker dies is
retried once, then reported.
"""
import collections
import os
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from .errors import InputError, SimulationError


BATCH_SIZE = 16      # cases per integration; see plan()


def plan(scenario, batch_size=None):
    """Batches of cases [(ic index, speed index), ...], in speed order (similar step counts
    together), initial conditions mixed: one integration serves them all. The batching depends only
    on the scenario and `batch_size`, never on the executor, so local and Dask runs agree bitwise."""
    cases = [(ic, i) for i in range(len(scenario.speeds)) for ic in range(len(scenario.initial_conditions))]
    size = batch_size or BATCH_SIZE
    n_batches = -(-len(cases) // size)
    size = -(-len(cases) // n_batches)                    # even batches
    return [cases[i:i + size] for i in range(0, len(cases), size)]


def run_batch(scenario_path, cases, overrides=None, history_dir=None, history_format="npz"):
    """Worker entry point (top level, so it pickles): returns [((ic, speed index), CaseResult)]."""
    from . import analysis
    from .config import load_scenario
    from .results import write_history
    scenario = load_scenario(scenario_path)
    apply_overrides(scenario, overrides)
    speeds = [scenario.speeds[i] for _, i in cases]
    labels = [scenario.speed_labels[i] for _, i in cases]
    ics = [scenario.initial_conditions[ic] for ic, _ in cases]
    results = analysis.simulate(scenario, speeds, labels, ics)
    out = []
    for key, r in zip(cases, results):
        if history_dir is not None:
            write_history(history_dir, r, scenario.outputs.units, history_format)
        r.history = {}                      # written by the worker; do not ship it back
        out.append((tuple(key), r))
    return out


def apply_overrides(scenario, overrides):
    for key, value in (overrides or {}).items():
        setattr(scenario.solver, key, value)


def _describe(exc):
    if isinstance(exc, (InputError, SimulationError)):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


def sweep(scenario, scenario_path, workers=None, scheduler=None, batch_size=None, overrides=None,
          history_dir=None, history_format="npz", progress=True):
    """Run every case. Returns a list of entries {speed, label, ic, result | error} in case order."""
    from tqdm import tqdm
    workers = workers or (os.cpu_count() or 1)
    batches = plan(scenario, batch_size)
    entries = {(ic, i): {"speed": scenario.speeds[i], "label": scenario.speed_labels[i],
                         "ic": scenario.initial_conditions[ic].name}
               for ic in range(len(scenario.initial_conditions)) for i in range(len(scenario.speeds))}
    bar = tqdm(total=len(entries), desc="cases", unit="case", disable=not progress, leave=True)
    args = dict(overrides=overrides, history_dir=history_dir, history_format=history_format)

    def done(out):
        for key, r in out:
            entries[key]["result"] = r
        bar.update(len(out))

    def fail(key, exc):
        entries[key]["error"] = _describe(exc)
        bar.update(1)
        if progress:
            bar.write(f"case {entries[key]['label']} / {entries[key]['ic']} failed: {_describe(exc)}")

    if scheduler:
        _run_dask(scheduler, scenario_path, batches, args, done, fail)
    elif workers == 1:
        for cases in batches:
            _serial(scenario_path, cases, args, done, fail)
    else:
        _run_pool(workers, scenario_path, batches, args, done, fail)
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


def _run_pool(workers, path, batches, args, done, fail):
    """`workers` slots side by side, each a one-worker process pool running one batch at a time, so a
    worker death names the batch it ran. A batch that dies or raises is split into its cases; a case
    whose worker dies is run once more, then reported; a case that raises is reported. A slot whose
    worker died gets a fresh one."""
    todo = collections.deque((cases, 0) for cases in batches)
    lock = threading.Lock()

    def slot():
        pool = None
        try:
            while True:
                with lock:
                    if not todo:
                        return
                    cases, tries = todo.popleft()
                pool = pool or ProcessPoolExecutor(max_workers=1)
                try:
                    out = pool.submit(run_batch, path, cases, **args).result()
                except BrokenProcessPool as exc:
                    pool.shutdown()
                    pool = None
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
                pool.shutdown()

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

