"""bench/lockstep.py's composed row (3) of this tree beside another checkout, run together (not a test).

    .venv/bin/python bench/against.py OTHER_TREE [--python PY] [--pairs N] [--this TREE [--this-python PY]]
                                      [--apart]

OTHER_TREE is a checkout of bridge_sim that has bench/lockstep.py (a git worktree of an older
commit, say); PY runs it (default OTHER_TREE/.venv/bin/python if there is one, else this Python).
--this puts another checkout in this tree's place (to compare two older commits; bisecting).

Why a tool of its own. On this shared 2-core VM one run of a row moves by up to 2x from minute to
minute (a fixed numpy loop timed 0.40-0.86 us a call within minutes: the machine has a fast and a
slow phase), and a process keeps a speed of its own. So every pair here is two fresh processes,
one per tree, started together.

By default both runs of a pair share ONE core (pinned with sched_setaffinity; the core alternates
from pair to pair), and what is compared is the CPU time a step of the lockstep loop takes (the
row's cpu_per_step: process time over the loop, start-up and discovery excluded). Sharing the core
at the scheduler's granularity, both see the same phases of the machine; CPU time does not count
the time the other run holds the core. The control, main against an identical checkout: CPU
ratios 0.99-1.02 over 6 pairs (median 1.010; 17 December 2026).

--apart runs the two on cores of their own at the same moment and compares steps/s (the loop's
wall-clock rate): the control then gave 0.993x with quartiles 0.89-1.20 over 24 pairs, too wide to
see a 10 % change without dozens of pairs. With one core --apart runs them one after the other.

Only the composed row: the one process of the whole system fits on one core. The
separate-process rows start seven processes, which one core would distort. A first run of each
tree, not counted, fills its numba cache.
"""
import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# One composed run of the tree given as argv[1]: bench/lockstep.py's own bridge_sim_run, so both
# trees are measured by their own code; prints "ROW steps/s cpu_us_per_step" (the lockstep loop alone).
CHILD = """
import sys, tempfile
from pathlib import Path
tree = Path(sys.argv[1])
sys.path[:0] = [str(tree), str(tree / "bench")]
import lockstep as bench
with tempfile.TemporaryDirectory() as tmp:
    r = bench.bridge_sim_run(bench.SCENARIO, True, Path(tmp) / "out")
print("ROW", r[0], r[3], flush=True)
"""


def start(python, tree, cpu):
    """A fresh process running the composed row of `tree`, pinned to `cpu` (None: not pinned)."""
    # Each tree runs on its own code and its own venv's ROS libraries: no PYTHONPATH, and the ROS
    # wheels' bootstrapper of that venv must run again (this one marked itself done and set its
    # LD_LIBRARY_PATH, which would load this venv's message libraries into the other tree).
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")}
    env["LD_LIBRARY_PATH"] = os.pathsep.join(d for d in env.get("LD_LIBRARY_PATH", "").split(os.pathsep)
                                             if d and not d.startswith(sys.prefix + os.sep))
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    return subprocess.Popen([python, "-c", CHILD, str(tree)], cwd=tree, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=pin)


def result(proc, name):
    """(steps/s, CPU us a step) of the run's lockstep loop."""
    out, err = proc.communicate(timeout=900)
    for line in out.splitlines():
        if line.startswith("ROW "):
            return tuple(float(x) for x in line.split()[1:3])
    raise SystemExit(f"the composed row of {name} failed (exit {proc.returncode}):\n{err[-1500:]}")


def checkout(tree, python):
    """(interpreter, path) of a bridge_sim checkout: the given Python, else its own .venv's, else this one."""
    tree = tree.resolve()
    if not (tree / "bench" / "lockstep.py").is_file():
        raise SystemExit(f"{tree}: no bench/lockstep.py there (give a bridge_sim checkout)")
    venv = tree / ".venv" / "bin" / "python"
    # absolute, not resolved: a venv's python is a symlink that must keep its own path
    python = os.path.abspath(python) if python else (str(venv) if venv.exists() else sys.executable)
    if not os.access(python, os.X_OK):
        raise SystemExit(f"{python}: no such interpreter (the Python of {tree})")
    return python, tree


def run_pair(sides, order, cores):
    """One pair: {name: (steps/s, CPU us a step)}; cores[k] pins order[k] (None: one after the other)."""
    procs = {}
    try:
        if cores is not None:
            procs = {name: start(*sides[name], cores[k]) for k, name in enumerate(order)}
            return {name: result(procs[name], name) for name in order}
        got = {}
        for name in order:
            procs[name] = start(*sides[name], None)
            got[name] = result(procs[name], name)
        return got
    finally:                               # a failed or interrupted pair leaves no run behind
        for p in procs.values():
            if p.poll() is None:
                p.kill()


def summary(ratios, what):
    ratios = sorted(ratios)
    q = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
    return (f"{what}, paired: median {statistics.median(ratios):.3f}, quartiles {q[0]:.2f}-{q[2]:.2f}, "
            f"range {ratios[0]:.2f}-{ratios[-1]:.2f}; {sum(r >= 1 for r in ratios)} of {len(ratios)} at or above 1")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="another bridge_sim checkout (with bench/lockstep.py)")
    ap.add_argument("--python", help="the interpreter of the other checkout")
    ap.add_argument("--pairs", type=int, default=8, help="pairs of runs (default 8)")
    ap.add_argument("--this", type=Path, default=ROOT, help="the checkout in this tree's place (default: this one)")
    ap.add_argument("--this-python", help="its interpreter (default: its .venv's, else this Python)")
    ap.add_argument("--apart", action="store_true",
                    help="each run on a core of its own, comparing steps/s (default: one core, CPU a step)")
    a = ap.parse_args()
    sides = {"this": checkout(a.this, a.this_python), "other": checkout(a.other, a.python)}
    this, other = sides["this"][1], sides["other"][1]
    cpus = sorted(os.sched_getaffinity(0))
    apart = a.apart and len(cpus) >= 2
    how = ("on one core at once, CPU a step compared" if not a.apart else
           f"at the same moment on cores {cpus[0]} and {cpus[1]}" if apart else "one after the other")
    print(f"this {this} ({sides['this'][0]}); other {other} ({sides['other'][0]}); {a.pairs} pairs, {how}",
          flush=True)
    # One run of each tree first, not counted: it fills that source's numba cache (bridge_sim keeps
    # one per version of its source), which the first timed run would otherwise compile into.
    run_pair(sides, ("other", "this"), None)
    runs = {"this": [], "other": []}
    for i in range(a.pairs):
        order = ("other", "this") if i % 2 == 0 else ("this", "other")
        if not a.apart:
            cores = [cpus[i % len(cpus)]] * 2
        else:
            cores = cpus[:2] if apart else None
        got = run_pair(sides, order, cores)
        for name in runs:
            runs[name].append(got[name])
        (so, co), (st, ct) = got["other"], got["this"]
        print(f"pair {i + 1:2d}: other {so:6.0f} steps/s {co:5.0f} us CPU a step, this {st:6.0f} steps/s "
              f"{ct:5.0f} us; " + (f"steps/s this / other {st / so:.2f}" if a.apart else
                                  f"CPU other / this {co / ct:.3f}"), flush=True)
    med = {name: [statistics.median(x[k] for x in runs[name]) for k in (0, 1)] for name in runs}
    print(f"\nmedians: other {med['other'][0]:.0f} steps/s, {med['other'][1]:.0f} us CPU a step; "
          f"this {med['this'][0]:.0f} steps/s, {med['this'][1]:.0f} us")
    if a.apart:
        print(summary([t[0] / o[0] for t, o in zip(runs["this"], runs["other"])], "steps/s this / other"))
    else:
        print(summary([o[1] / t[1] for t, o in zip(runs["this"], runs["other"])],
                      "CPU a step other / this (above 1: this is faster)"))


if __name__ == "__main__":
    main()
