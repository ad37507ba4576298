"""Sweeps: every speed × initial-condition case of a scenario, in parallel.

Cases are grouped into batches of speeds (one integration per batch, the engine is vectorised over
speeds); the batching depends only on the scenario and `batch_size`, never on the executor, so a
local process pool and a Dask cluster give identical results. A batch that fails is re-run case by
case, so one failing case loses only itself; a case whose worker dies is retried once, then
reported.
"""
import os
import traceback
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from .errors import InputError, SimulationError


def plan(scenario, batch_size=None, workers=1):
    """List of batches: (ic index, [speed indices])."""
    n = len(scenario.speeds)
    if batch_size is None:
        batch_size = max(1, -(-n // max(1, workers)))       # spread speeds over workers
    batches = []
    for ic in range(len(scenario.initial_conditions)):
        for i in range(0, n, batch_size):
            batches.append((ic, list(range(i, min(n, i + batch_size)))))
    return batches


def run_batch(scenario_path, ic_index, speed_indices, overrides=None, history_dir=None, history_format="npz"):
    """Worker entry point (top level, so it pickles): returns [(speed index, CaseResult)]."""
    from . import analysis
    from .config import load_scenario
    from .results import write_history
    scenario = load_scenario(scenario_path)
    apply_overrides(scenario, overrides)
    speeds = [scenario.speeds[i] for i in speed_indices]
    labels = [scenario.speed_labels[i] for i in speed_indices]
    ic = scenario.initial_conditions[ic_index]
    results = analysis.simulate(scenario, speeds, labels, ic)
    out = []
    for i, r in zip(speed_indices, results):
        if history_dir is not None:
            write_history(history_dir, r, scenario.outputs.units, history_format)
        r.history = {}                      # written by the worker; do not ship it back
        out.append((i, r))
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
    batches = plan(scenario, batch_size, workers)
    entries = {(ic, i): {"speed": scenario.speeds[i], "label": scenario.speed_labels[i],
                         "ic": scenario.initial_conditions[ic].name}
               for ic in range(len(scenario.initial_conditions)) for i in range(len(scenario.speeds))}
    bar = tqdm(total=len(entries), desc="cases", unit="case", disable=not progress, leave=True)
    args = dict(overrides=overrides, history_dir=history_dir, history_format=history_format)

    def done(ic, out):
        for i, r in out:
            entries[(ic, i)]["result"] = r
        bar.update(len(out))

    def fail(ic, i, exc):
        entries[(ic, i)]["error"] = _describe(exc)
        bar.update(1)
        bar.write(f"case {entries[(ic, i)]['label']} / {entries[(ic, i)]['ic']} failed: {_describe(exc)}")

    if scheduler:
        _run_dask(scheduler, scenario_path, batches, args, done, fail)
    elif workers == 1:
        for ic, idx in batches:
            _serial(scenario_path, ic, idx, args, done, fail)
    else:
        _run_pool(workers, scenario_path, batches, args, done, fail)
    bar.close()
    return [entries[k] for k in sorted(entries)]


def _serial(path, ic, idx, args, done, fail):
    try:
        done(ic, run_batch(path, ic, idx, **args))
    except Exception as exc:
        if len(idx) == 1:
            fail(ic, idx[0], exc)
            return
        for i in idx:                       # isolate the failing case(s)
            try:
                done(ic, run_batch(path, ic, [i], **args))
            except Exception as exc1:
                fail(ic, i, exc1)


def _run_pool(workers, path, batches, args, done, fail):
    pending = [(ic, idx, 0) for ic, idx in batches]
    while pending:
        retry = []
        try:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(run_batch, path, ic, idx, **args): (ic, idx, tries) for ic, idx, tries in pending}
                for fut, (ic, idx, tries) in futures.items():
                    try:
                        done(ic, fut.result())
                    except BrokenProcessPool as exc:
                        # a worker died: every unfinished batch of this pool is retried case by case, once
                        if tries >= 1:
                            for i in idx:
                                fail(ic, i, RuntimeError(f"worker died twice running this case ({exc})"))
                        else:
                            retry += [(ic, [i], tries + 1) for i in idx]
                    except Exception as exc:
                        if len(idx) == 1:
                            fail(ic, idx[0], exc)
                        else:
                            retry += [(ic, [i], tries) for i in idx]
        except BrokenProcessPool:
            pass
        pending = retry


def _run_dask(address, path, batches, args, done, fail):
    from distributed import Client, as_completed
    client = Client(address)
    try:
        futures = {}
        for ic, idx in batches:
            f = client.submit(run_batch, path, ic, idx, **args, retries=1, pure=False)
            futures[f] = (ic, idx)
        for f in as_completed(list(futures)):
            ic, idx = futures[f]
            try:
                done(ic, f.result())
            except Exception as exc:
                if len(idx) == 1:
                    fail(ic, idx[0], exc)
                    continue
                for i in idx:
                    g = client.submit(run_batch, path, ic, [i], **args, retries=1, pure=False)
                    try:
                        done(ic, g.result())
                    except Exception as exc1:
                        fail(ic, i, exc1)
    finally:
        client.close()


def format_traceback(exc):
    return "".join(traceback.format_exception_only(type(exc), exc)).strip()
