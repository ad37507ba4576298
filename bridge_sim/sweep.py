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
    """Batches of cases [(ic index, speed index), ...]: speeds of similar step counts together,
    initial conditions mixed (one integration serves them all)."""
    cases = [(ic, i) for i in range(len(scenario.speeds)) for ic in range(len(scenario.initial_conditions))]
    if batch_size is None:
        batch_size = max(1, -(-len(cases) // max(1, workers)))       # spread cases over workers
    return [cases[i:i + batch_size] for i in range(0, len(cases), batch_size)]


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
    batches = plan(scenario, batch_size, workers)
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
    pending = [(cases, 0) for cases in batches]
    while pending:
        retry = []
        try:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(run_batch, path, cases, **args): (cases, tries) for cases, tries in pending}
                for fut, (cases, tries) in futures.items():
                    try:
                        done(fut.result())
                    except BrokenProcessPool as exc:
                        # a worker died: every unfinished batch of this pool is retried case by case, once
                        if tries >= 1:
                            for c in cases:
                                fail(tuple(c), RuntimeError(f"worker died twice running this case ({exc})"))
                        else:
                            retry += [([c], tries + 1) for c in cases]
                    except Exception as exc:
                        if len(cases) == 1:
                            fail(tuple(cases[0]), exc)
                        else:
                            retry += [([c], tries) for c in cases]
        except BrokenProcessPool:
            pass
        pending = retry


def _run_dask(address, path, batches, args, done, fail):
    from distributed import Client, as_completed
    client = Client(address)
    try:
        futures = {client.submit(run_batch, path, cases, **args, retries=1, pure=False): cases for cases in batches}
        for f in as_completed(list(futures)):
            cases = futures[f]
            try:
                done(f.result())
            except Exception as exc:
                if len(cases) == 1:
                    fail(tuple(cases[0]), exc)
                    continue
                for c in cases:             # isolate the failing case(s)
                    g = client.submit(run_batch, path, [c], **args, retries=1, pure=False)
                    try:
                        done(g.result())
                    except Exception as exc1:
                        fail(tuple(c), exc1)
    finally:
        client.close()


def format_traceback(exc):
    return "".join(traceback.format_exception_only(type(exc), exc)).strip()
