"""bench/lockstep.py's composed row (3) of this tree beside another checkout, at the same moments (not a test).

    .venv/bin/python bench/against.py OTHER_TREE [--python PY] [--pairs N] [--this TREE [--this-python PY]]

OTHER_TREE is a checkout of bridge_sim that has bench/lockstep.py (a git worktree of an older
commit, say); PY runs it (default OTHER_TREE/.venv/bin/python if there is one, else this Python).
--this puts another checkout in this tree's place (to compare two older commits; bisecting).

Why a tool of its own. On this shared 2-core VM one run of a row moves by up to 2x from minute to
minute (a fixed numpy loop timed 0.40-0.86 us a call within minutes), and a process keeps a speed of
its own: with two long-lived worker processes per tree, each running the row again and again, a
tree that fresh pairs put at 0.98x of main came out at 0.81x. So every pair here is two fresh
processes, one per tree, started together and each pinned to a core of its own, the cores swapped
from pair to pair: the ratio of a pair cancels the drift that both see at that moment. With one
core the two run one after the other, in alternating order. The control: main against an identical
checkout gave 0.993x (24 pairs, quartiles 0.89-1.20, 12 of 24 at or above 1; 17 December 2026).

Only the composed row: the one process of the whole system fits on one core, and the row's figure
is the lockstep loop alone (start-up and discovery excluded), as bench/lockstep.py reports it. The
separate-process rows start seven processes, which one core would distort.
"""
import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# One composed run of the tree given as argv[1]: bench/lockstep.py's own bridge_sim_run, so both
# trees are measured by their own code; prints "ROW steps/s" (the lockstep loop alone).
CHILD = """
import sys, tempfile
from pathlib import Path
tree = Path(sys.argv[1])
sys.path[:0] = [str(tree), str(tree / "bench")]
import lockstep as bench
with tempfile.TemporaryDirectory() as tmp:
    r = bench.bridge_sim_run(bench.SCENARIO, True, Path(tmp) / "out")
print("ROW", r[0], flush=True)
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
    out, err = proc.communicate(timeout=900)
    for line in out.splitlines():
        if line.startswith("ROW "):
            return float(line.split()[1])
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="another bridge_sim checkout (with bench/lockstep.py)")
    ap.add_argument("--python", help="the interpreter of the other checkout")
    ap.add_argument("--pairs", type=int, default=16, help="pairs of runs (default 16)")
    ap.add_argument("--this", type=Path, default=ROOT, help="the checkout in this tree's place (default: this one)")
    ap.add_argument("--this-python", help="its interpreter (default: its .venv's, else this Python)")
    a = ap.parse_args()
    sides = {"this": checkout(a.this, a.this_python), "other": checkout(a.other, a.python)}
    this, other = sides["this"][1], sides["other"][1]
    cpus = sorted(os.sched_getaffinity(0))
    together = len(cpus) >= 2
    print(f"this {this} ({sides['this'][0]}); other {other} ({sides['other'][0]}); {a.pairs} pairs, "
          + (f"at the same moment on cores {cpus[0]} and {cpus[1]}" if together else "one after the other"),
          flush=True)
    runs = {"this": [], "other": []}
    for i in range(a.pairs):
        order = ("other", "this") if i % 2 == 0 else ("this", "other")
        procs = {}
        try:
            if together:
                procs = {name: start(*sides[name], cpus[k]) for k, name in enumerate(order)}
                got = {name: result(procs[name], name) for name in order}
            else:
                got = {}
                for name in order:
                    procs[name] = start(*sides[name], None)
                    got[name] = result(procs[name], name)
        finally:                           # a failed or interrupted pair leaves no run behind
            for p in procs.values():
                if p.poll() is None:
                    p.kill()
        for name in runs:
            runs[name].append(got[name])
        print(f"pair {i + 1:2d}: other {got['other']:6.0f} steps/s, this {got['this']:6.0f}, "
              f"ratio {got['this'] / got['other']:.2f}", flush=True)
    ratios = sorted(t / o for t, o in zip(runs["this"], runs["other"]))
    q = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
    print(f"\nsteps/s, median: other {statistics.median(runs['other']):.0f}, this {statistics.median(runs['this']):.0f}")
    print(f"this / other, paired: median {statistics.median(ratios):.3f}, quartiles {q[0]:.2f}-{q[2]:.2f}, "
          f"range {ratios[0]:.2f}-{ratios[-1]:.2f}; {sum(r >= 1 for r in ratios)} of {len(ratios)} at or above 1")


if __name__ == "__main__":
    main()
