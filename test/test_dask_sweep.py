"""Sweeps over a Dask cluster (two worker processes on loopback) and over the local process pool.

* `sweep.plan` batches the cases by the scenario and `batch_size` only: speed order, initial
  conditions mixed in one batch, batches as even as possible.
* Both executors give bitwise identical envelopes and impacts (the same batching); a batched
  integration equals the one-case runs to rounding.
* A worker killed while it runs a batch loses only that batch: its cases are run again (the pool runs
  them one by one) and every other case is kept, never run again; all results then equal the
  unfaulted runs of the same batching, bitwise.
* A case that kills its worker every time is reported as failed; every other case's result is kept.

Faults are injected from the test only: `analysis.simulate` is wrapped in the worker processes (the
pool forks, so they inherit the wrapper; Dask workers get it from a WorkerPlugin). A batch holding
the target case announces its pid and waits, and the test kills that process (SIGKILL) from a
watcher thread; or it kills its own process (mode 'always').
"""
import collections
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from distributed import Client, LocalCluster
from distributed.diagnostics.plugin import WorkerPlugin

from bridge_sim import sweep
from bridge_sim.config import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = f"""
name: Dask sweep test (test Warren, two cars)
bridge: {ROOT / 'config' / 'bridges' / 'test_warren.yaml'}
tracks: [{{name: main, offset: "0 ft"}}]
trains: [{{train: {ROOT / 'config' / 'trains' / 'test_two_cars.yaml'}, track: main}}]
speeds: ["50 mph", "60 mph", "70 mph"]
initial_conditions:
  - {{name: none}}
  - {{name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}}
outputs: {{members: report, joints: report, history: false, vehicle_history: false}}
"""
ENVELOPES = ("member_max", "member_min", "joint_max", "joint_min")
IMPACTS = ("member_pos", "member_neg", "member_gov", "joint_pos", "joint_neg", "joint_gov")
BATCH = 4        # 6 cases -> two batches of three, each mixing speeds and initial conditions


def name(ic, label):
    return f"{ic}@{label}"


def planned(sc, batch_size):
    """The plan's batches as tuples of case names."""
    ics = [c.name for c in sc.initial_conditions]
    return [tuple(name(ics[ic], sc.speed_labels[i]) for ic, i in b) for b in sweep.plan(sc, batch_size)]


# ---------------------------------------------------------------- fault injection
class Fault:
    """Wraps analysis.simulate: every run (a batch of cases) is logged; a run holding the target case
    either waits to be killed by the test (mode 'once': only until the test has killed one process)
    or kills its own process, on every run (mode 'always')."""

    def __init__(self, logdir, ic, label, mode, delay=0.0):
        self.logdir, self.ic, self.label, self.mode, self.delay = str(logdir), ic, label, mode, delay

    @property
    def target(self):
        return name(self.ic, self.label)

    def log(self, text):
        fd = os.open(os.path.join(self.logdir, "runs.log"), os.O_WRONLY | os.O_APPEND | os.O_CREAT)
        try:
            os.write(fd, (text + "\n").encode())
        finally:
            os.close(fd)

    def install(self):
        from bridge_sim import analysis
        real = getattr(analysis, "_unfaulted_simulate", analysis.simulate)
        analysis._unfaulted_simulate = real
        fault = self

        def simulate(scenario, speeds=None, labels=None, ic=None, **kw):
            # as analysis.simulate reads them: ic is one InitialCondition for every speed, or one per speed
            labs = list(scenario.speed_labels if labels is None else labels)
            one = scenario.initial_conditions[0] if ic is None else ic
            ics = list(one) if isinstance(one, (list, tuple)) else [one] * len(labs)
            assert len(ics) == len(labs)
            cases = [name(c.name, lab) for c, lab in zip(ics, labs)]
            key = "+".join(cases)
            fault.log(f"start\t{key}\t{os.getpid()}")
            if fault.target in cases:
                if fault.mode == "always":
                    time.sleep(fault.delay)
                    os.kill(os.getpid(), signal.SIGKILL)
                if not os.path.exists(os.path.join(fault.logdir, "killed")):
                    Path(fault.logdir, f"waiting_{os.getpid()}").write_text(key)
                    time.sleep(60)             # the watcher kills this process meanwhile
            out = real(scenario, speeds, labels, ic, **kw)
            assert [name(r.initial_condition, r.speed_label) for r in out] == cases
            fault.log(f"end\t{key}\t{os.getpid()}")
            return out

        analysis.simulate = simulate

    @staticmethod
    def uninstall():
        from bridge_sim import analysis
        if hasattr(analysis, "_unfaulted_simulate"):
            analysis.simulate = analysis._unfaulted_simulate

    def runs(self):
        p = Path(self.logdir, "runs.log")
        return [line.split("\t") for line in p.read_text().splitlines()] if p.exists() else []

    def started(self):
        """The batches started, as tuples of case names, in order."""
        return [tuple(r[1].split("+")) for r in self.runs() if r[0] == "start"]

    def case_starts(self):
        return collections.Counter(c for b in self.started() for c in b)


class FaultPlugin(WorkerPlugin):
    name = "bridge-sim-test-fault"

    def __init__(self, fault):
        self.fault = fault

    def setup(self, worker):
        self.fault.install()

    def teardown(self, worker):
        self.fault.uninstall()


class Recorded:
    """Counts the cases the sweep has recorded (sweep() reports each one to its tqdm bar)."""
    count = 0

    @classmethod
    def bar(cls):
        import tqdm

        class Bar(tqdm.tqdm):
            def update(self, n=1):
                Recorded.count += n
                return super().update(n)
        return Bar


class Watcher(threading.Thread):
    """Kills (SIGKILL) the process that announces it runs the target case, once the sweep has
    recorded `n_recorded` cases and `ready()` holds (or has not come to hold within SETTLE s: the
    kill then goes ahead and the test's checks show what was lost)."""
    SETTLE = 20.0

    def __init__(self, fault, n_recorded, ready=None):
        super().__init__(daemon=True)
        self.fault, self.n_recorded, self.ready = fault, n_recorded, ready or (lambda: True)
        self.stop, self.killed = threading.Event(), None

    def run(self):
        d = Path(self.fault.logdir)
        since = None
        while not self.stop.is_set():
            waiting = sorted(d.glob("waiting_*"))
            due = waiting and Recorded.count >= self.n_recorded
            since = (since or time.monotonic()) if due else None
            if due and (self.ready() or time.monotonic() - since > self.SETTLE):
                pid = int(waiting[0].name.split("_")[1])
                (d / "killed").write_text(str(pid))
                os.kill(pid, signal.SIGKILL)
                self.killed = pid
                return
            time.sleep(0.01)


# ---------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def scenario_path(tmp_path_factory):
    p = tmp_path_factory.mktemp("dask") / "scenario.yaml"
    p.write_text(SCENARIO)
    return str(p)


@pytest.fixture(scope="module")
def reference(scenario_path):
    """Serial, in process, one case per batch."""
    sc = load_scenario(scenario_path)
    return entries_by_case(sweep.sweep(sc, scenario_path, workers=1, batch_size=1, progress=False))


@pytest.fixture(scope="module")
def pool_batched(scenario_path):
    """The local pool, batches of BATCH cases (unfaulted); run before the cluster starts, so that the
    forked workers do not inherit its event loop and sockets."""
    sc = load_scenario(scenario_path)
    assert len(sweep.plan(sc, BATCH)) == 2
    return entries_by_case(sweep.sweep(sc, scenario_path, workers=2, batch_size=BATCH, progress=False))


@pytest.fixture(scope="module")
def cluster():
    import dask
    settings = {
        # no task queued on a worker beyond the one it runs, so that a death blames only the running batch
        "distributed.scheduler.worker-saturation": 1.0,
        # 15 s (the default) after any worker death, LocalCluster closes that worker's nanny for good if
        # no worker of its name is registered at that moment: with the many deaths here, a timer left by
        # an earlier death can fire while the nanny is restarting a worker that died again
        "distributed.deploy.lost-worker-timeout": "1h",
    }
    with dask.config.set(settings):             # read at each worker death, so held for the module
        lc = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None)
        client = Client(lc)
        try:
            yield lc, client
        finally:
            client.close()
            lc.close()


def entries_by_case(entries):
    return {(e["ic"], e["label"]): e for e in entries}


def assert_bitwise(a, b):
    assert a.static.keys() == b.static.keys()
    for k in ENVELOPES:
        assert np.array_equal(a.static[k], b.static[k]), k
        assert np.array_equal(a.dynamic[k], b.dynamic[k]), k
    for k in IMPACTS:
        assert np.array_equal(a.impact[k], b.impact[k], equal_nan=True), k
    assert (a.n_steps, a.dt, a.tensile_steps) == (b.n_steps, b.dt, b.tensile_steps)


def expected_results(reference, batched, alone):
    """What each case must equal bitwise: the one-case run for the cases last run alone, else the
    unfaulted run of the same batching."""
    return {key: (reference if name(*key) in alone else batched)[key]["result"] for key in reference}


def run_with_fault(fault, go, n_recorded=0, ready=None):
    """Run go() with the tqdm bar counted and, in mode 'once', a watcher; returns (entries by case, watcher)."""
    watcher = Watcher(fault, n_recorded, ready)
    mp = pytest.MonkeyPatch()
    import tqdm
    mp.setattr(tqdm, "tqdm", Recorded.bar())
    Recorded.count = 0
    if fault.mode == "once":
        watcher.start()
    try:
        entries = go()
    finally:
        watcher.stop.set()
        mp.undo()
    return entries_by_case(entries), watcher


def check_killed_once(fault, got, expected, watcher):
    """The killed process died running a batch that holds the target case, which then ran again;
    every case's result equals `expected` bitwise."""
    assert watcher.killed is not None, "the target case never ran"
    runs, pid = fault.runs(), str(watcher.killed)
    last = [r[1] for r in runs if r[0] == "start" and r[2] == pid][-1]
    assert fault.target in last.split("+")
    assert ["end", last, pid] not in runs                  # it died in that batch
    assert fault.case_starts()[fault.target] == 2          # killed once, run again
    assert set(got) == set(expected)
    for key, e in got.items():
        assert "error" not in e, (key, e.get("error"))
        assert_bitwise(e["result"], expected[key])


def check_always_dies(fault, got, expected):
    target = (fault.ic, fault.label)
    assert set(got) == set(expected)
    assert "result" not in got[target]
    err = got[target]["error"].lower()
    assert "died" in err or "killed" in err, err
    for key, e in got.items():
        if key != target:
            assert "error" not in e, (key, e.get("error"))
            assert_bitwise(e["result"], expected[key])


def lost_batch(sc, batch_size, target):
    return next(b for b in planned(sc, batch_size) if target in b)


# ---------------------------------------------------------------- the plan
def test_plan(scenario_path):
    sc = load_scenario(scenario_path)
    speed_major = [(ic, i) for i in range(3) for ic in range(2)]
    for size, shape in ((1, [1] * 6), (2, [2, 2, 2]), (4, [3, 3]), (5, [3, 3]), (6, [6]), (100, [6]), (None, [6])):
        batches = sweep.plan(sc, size)
        assert [len(b) for b in batches] == shape, size
        assert [c for b in batches for c in b] == speed_major, size          # every case once, speed order
    # batches of two: both initial conditions of one speed in one integration
    assert planned(sc, 2) == [("none@50 mph", "bounce_roll@50 mph"), ("none@60 mph", "bounce_roll@60 mph"),
                              ("none@70 mph", "bounce_roll@70 mph")]
    # the default: up to sweep.BATCH_SIZE (16) cases a batch, as even as possible: 40 cases -> 14, 14, 12
    big = load_scenario(scenario_path, speeds=[f"{v} mph" for v in range(30, 50)])
    assert [len(b) for b in sweep.plan(big)] == [14, 14, 12]
    for size in (16, 7, 3):
        batches = sweep.plan(big, size)
        assert len(batches) == -(-40 // size) and max(map(len, batches)) <= size, size   # fewest batches
        assert [c for b in batches for c in b] == [(ic, i) for i in range(20) for ic in range(2)], size


# ---------------------------------------------------------------- local pool, worker dies
def _pool(sc, path, batch_size):
    return lambda: sweep.sweep(sc, path, workers=2, batch_size=batch_size, progress=False)


def _dask(sc, path, lc, batch_size):
    return lambda: sweep.sweep(sc, path, workers=2, batch_size=batch_size, scheduler=lc.scheduler_address,
                               progress=False)


@pytest.mark.parametrize("batch_size", [1, BATCH])
@pytest.mark.parametrize("when", ["now", "last"])
def test_pool_worker_killed_mid_case(scenario_path, reference, pool_batched, tmp_path, when, batch_size):
    """'now': killed while the other worker runs a batch too (that one is kept); 'last': killed after
    every case of the other batches came back. Only the killed batch is lost: its cases are run again
    one by one; no other case runs twice."""
    sc = load_scenario(scenario_path)
    fault = Fault(tmp_path, "bounce_roll", "60 mph" if when == "now" else "70 mph", "once")
    lost = lost_batch(sc, batch_size, fault.target)
    fault.install()                                         # inherited by the forked workers
    try:
        got, watcher = run_with_fault(fault, _pool(sc, scenario_path, batch_size),
                                      0 if when == "now" else len(reference) - len(lost))
    finally:
        fault.uninstall()
    check_killed_once(fault, got, expected_results(reference, pool_batched if batch_size > 1 else reference, lost),
                      watcher)
    # every planned batch ran once; the lost one's cases once more, alone
    again = [lost] if len(lost) == 1 else [(c,) for c in lost]
    assert collections.Counter(fault.started()) == collections.Counter(planned(sc, batch_size) + again)


@pytest.mark.parametrize("batch_size", [1, BATCH])
def test_pool_case_that_always_kills_its_worker(scenario_path, reference, pool_batched, tmp_path, batch_size):
    sc = load_scenario(scenario_path)
    fault = Fault(tmp_path, "bounce_roll", "50 mph", "always")
    lost = lost_batch(sc, batch_size, fault.target)
    fault.install()
    try:
        got, _ = run_with_fault(fault, _pool(sc, scenario_path, batch_size))
    finally:
        fault.uninstall()
    check_always_dies(fault, got, expected_results(reference, pool_batched if batch_size > 1 else reference, lost))
    # the batch that died is split into its cases, each run alone; the target, dying alone too, runs
    # once more and is then reported: no case beside it is lost
    again = [(fault.target,)] if len(lost) == 1 else [(c,) for c in lost] + [(fault.target,)]
    assert collections.Counter(fault.started()) == collections.Counter(planned(sc, batch_size) + again)


# ---------------------------------------------------------------- identical results
def test_dask_matches_local_pool(scenario_path, pool_batched, cluster, reference):
    lc, _ = cluster
    sc = load_scenario(scenario_path)
    # each batch mixes speeds (different step counts) and initial conditions
    assert planned(sc, BATCH) == [("none@50 mph", "bounce_roll@50 mph", "none@60 mph"),
                                  ("bounce_roll@60 mph", "none@70 mph", "bounce_roll@70 mph")]
    pool = pool_batched
    dask = entries_by_case(sweep.sweep(sc, scenario_path, workers=2, batch_size=BATCH,
                                       scheduler=lc.scheduler_address, progress=False))
    assert set(pool) == set(dask) == set(reference) and len(pool) == 6
    for key in pool:
        assert "result" in pool[key] and "result" in dask[key]
        assert_bitwise(pool[key]["result"], dask[key]["result"])
        # batched integration equals the one-case run to rounding (not bitwise: vectorised sums)
        for k in ENVELOPES:
            np.testing.assert_allclose(pool[key]["result"].dynamic[k], reference[key]["result"].dynamic[k],
                                       rtol=1e-9, atol=1e-9 * np.abs(reference[key]["result"].dynamic[k]).max())


# ---------------------------------------------------------------- Dask, worker dies
def _dask_fault(lc, client, fault, allowed_failures):
    import cloudpickle
    cloudpickle.register_pickle_by_value(sys.modules[__name__])   # workers need not import this file
    # deaths a task may see before the scheduler gives up on it (KilledWorker); the default is 3,
    # fewer keeps the worker restarts (seconds each) down
    lc.scheduler.allowed_failures = allowed_failures
    client.register_plugin(FaultPlugin(fault))


def _dask_clear(lc, client):
    client.unregister_worker_plugin(FaultPlugin.name)
    lc.scheduler.allowed_failures = 3
    client.wait_for_workers(2, timeout=120)


def _no_results_held(lc):
    """The scheduler holds no finished result: the sweep has released every case it recorded, so a
    worker death now can make it recompute nothing."""
    return lambda: not any(ts.state == "memory" for ts in list(lc.scheduler.tasks.values()))


@pytest.mark.parametrize("batch_size", [1, BATCH])
def test_dask_worker_killed_mid_case(scenario_path, pool_batched, cluster, reference, tmp_path, batch_size):
    """The scheduler reruns the killed batch as it was (allowed_failures=1), so every case keeps its
    batching and equals the unfaulted run bitwise. (Other cases are not counted: one that finished on
    the dying worker but was not yet fetched is legitimately recomputed.)"""
    lc, client = cluster
    sc = load_scenario(scenario_path)
    fault = Fault(tmp_path, "bounce_roll", "60 mph", "once")
    lost = lost_batch(sc, batch_size, fault.target)
    _dask_fault(lc, client, fault, 1)          # rescheduled once by the scheduler
    try:
        got, watcher = run_with_fault(fault, _dask(sc, scenario_path, lc, batch_size))
    finally:
        _dask_clear(lc, client)
    check_killed_once(fault, got, expected_results(reference, pool_batched if batch_size > 1 else reference, ()),
                      watcher)
    assert [b for b in fault.started() if fault.target in b] == [lost, lost]


def test_dask_worker_killed_keeps_recorded_cases(scenario_path, cluster, reference, tmp_path):
    """Killed once every other case is recorded (and released): the sweep holds no result on the dead
    worker, so only the target runs again."""
    lc, client = cluster
    sc = load_scenario(scenario_path)
    fault = Fault(tmp_path, "bounce_roll", "70 mph", "once")
    _dask_fault(lc, client, fault, 1)
    try:
        got, watcher = run_with_fault(fault, _dask(sc, scenario_path, lc, 1), len(reference) - 1, _no_results_held(lc))
    finally:
        _dask_clear(lc, client)
    check_killed_once(fault, got, expected_results(reference, reference, ()), watcher)
    # the recorded cases are not run again
    assert collections.Counter(fault.started()) == collections.Counter(planned(sc, 1) + [(fault.target,)])


@pytest.mark.parametrize("batch_size", [1, BATCH])
def test_dask_case_that_always_kills_its_worker(scenario_path, pool_batched, cluster, reference, tmp_path, batch_size):
    lc, client = cluster
    sc = load_scenario(scenario_path)
    # the kill waits a second: a Dask worker that dies before its nanny has seen it start is never
    # restarted (distributed's Nanny.instantiate), and a new worker gets tasks within that window
    fault = Fault(tmp_path, "bounce_roll", "50 mph", "always", delay=1.0)
    lost = lost_batch(sc, batch_size, fault.target)
    _dask_fault(lc, client, fault, 0)          # the first death ends the task: KilledWorker
    try:
        got, _ = run_with_fault(fault, _dask(sc, scenario_path, lc, batch_size))
    finally:
        _dask_clear(lc, client)
    check_always_dies(fault, got, expected_results(reference, pool_batched if batch_size > 1 else reference, lost))
    # a failed batch is split into its cases; a case killed alone is run once more, then reported
    runs_with_target = [b for b in fault.started() if fault.target in b]
    assert runs_with_target == ([lost] if len(lost) > 1 else []) + [(fault.target,)] * 2
    for c in lost:
        if c != fault.target:        # run alone (once, unless its result was on a worker that then died)
            assert fault.started().count((c,)) >= 1
