"""`bridge-sim`: run, sweep, modes, replay, bag.

Bad input prints one line naming the file, the key and the problem, and exits with code 2.
"""
import argparse
import sys
import warnings
from pathlib import Path

from .errors import InputError, InputWarning, SimulationError


def _parser():
    p = argparse.ArgumentParser(prog="bridge-sim", description="Coupled train/bridge dynamics and impact factors (AAR R-447).")
    sub = p.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("scenario", help="scenario YAML (config/scenarios/...)")
    common.add_argument("--coupling", choices=("partitioned", "monolithic"), help="override solver.coupling")
    common.add_argument("--integrator", choices=("newmark", "central_difference"), help="override solver.integrator")
    common.add_argument("--dt", help="override solver.dt, e.g. '0.5 ms'")
    limits = argparse.ArgumentParser(add_help=False)
    limits.add_argument("--max-steps", help="refuse a run of more integration steps (summed over its cases) "
                        "than this (default 1e8)")
    limits.add_argument("--max-memory", help="refuse a run estimated to need more memory than this, e.g. '8 GB' "
                        "(default: half the RAM)")
    r = sub.add_parser("run", parents=[common, limits], help="one run (one speed, one initial condition)")
    r.add_argument("--speed", help="speed with units, e.g. '50 mph' (default: the scenario's first)")
    r.add_argument("--case", help="initial-condition name (default: the scenario's first)")
    r.add_argument("--out", default="results/run", help="output directory")
    r.add_argument("--format", help="time-history format, npz or csv (default: the scenario's)")
    r.add_argument("--mode", choices=("inprocess", "ros"), default="inprocess",
                   help="inprocess (default) or ros: the ROS 2 node system")
    r.add_argument("--composed", action="store_true", help="with --mode ros: all nodes in one process")
    r.add_argument("--scene", action="store_true",
                   help="with --mode ros: also run the scene node (markers for Foxglove / RViz, recorded)")
    s = sub.add_parser("sweep", parents=[common, limits], help="every speed × initial-condition case, in parallel")
    s.add_argument("--out", default="results/sweep", help="output directory")
    s.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    s.add_argument("--scheduler", help="Dask scheduler address tcp://HOST:PORT (default: local process pool)")
    s.add_argument("--batch", type=int, help="speeds per integration batch")
    s.add_argument("--format", help="time-history format, npz or csv")
    s.add_argument("--no-history", action="store_true", help="do not write time histories")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--realisations", type=int, help="override realisations.count (a scenario with realisations:)")
    m = sub.add_parser("modes", parents=[common], help="natural frequencies of the bridge")
    m.add_argument("--count", type=int, default=12, help="how many modes to print")
    from .ros import replay      # its options only: no ROS is imported before the command runs
    rp = sub.add_parser("replay", help="republish an MCAP recording with /clock (like ros2 bag play)",
                        description=replay.DESCRIPTION)
    replay.add_arguments(rp)
    b = sub.add_parser("bag", help="inspect or finish an MCAP recording (like ros2 bag info / reindex)")
    bsub = b.add_subparsers(dest="bag_command", required=True)
    bi = bsub.add_parser("info", help="files, duration, message counts and each topic's type, as ros2 bag info prints them")
    bi.add_argument("path", help="a bag directory (<dir>/<dir>_0.mcap + metadata.yaml) or an .mcap file")
    br = bsub.add_parser("recover", help="finish an MCAP file a killed writer left (summary, indexes, "
                         "metadata.yaml), keeping every complete chunk")
    br.add_argument("path", help="a bag directory or an .mcap file")
    br.add_argument("--output", "-o", help="write the finished recording here (default: in place)")
    return p


def _overrides(args):
    from .units import quantity
    o = {}
    if args.coupling:
        o["coupling"] = args.coupling
    if args.integrator:
        o["integrator"] = args.integrator
    if args.dt:
        o["dt"] = quantity(args.dt, "time", ("--dt", "dt"), positive=True)
    if getattr(args, "max_steps", None):
        o["max_steps"] = _count(args.max_steps, "--max-steps")
    if getattr(args, "max_memory", None):
        o["max_memory"] = _bytes(args.max_memory, "--max-memory")
    return o


_BYTES = {"": 1, "b": 1, "kb": 1e3, "mb": 1e6, "gb": 1e9, "tb": 1e12, "kib": 2**10, "mib": 2**20, "gib": 2**30,
          "tib": 2**40}


def _count(text, flag):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value >= 1 and value < 1e300):
        raise InputError(flag, flag.lstrip("-"), f"expected a number of steps of at least 1, got {str(text)[:40]!r}")
    return value


def _bytes(text, flag):
    import re
    m = re.fullmatch(r"\s*([0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z]{0,3})\s*", str(text)[:40])
    unit = m.group(2).lower() if m else None
    if not m or unit not in _BYTES:
        raise InputError(flag, flag.lstrip("-"), f"expected a memory size such as '8 GB' or '512 MiB', got {str(text)[:40]!r}")
    try:
        value = float(m.group(1)) * _BYTES[unit]
    except ValueError:
        value = float("nan")
    if not (value > 0 and value < 1e300):
        raise InputError(flag, flag.lstrip("-"), f"must be a positive size, got {str(text)[:40]!r}")
    return value


def _format(args, scenario):
    fmt = args.format or scenario.outputs.history_format
    if fmt not in ("npz", "csv"):
        raise InputError("--format", "format", f"must be npz or csv, got {str(fmt)[:40]!r}")
    return fmt


def _positive(value, flag):
    """A count given on the command line (argparse has made it an int) must be above zero."""
    if value is not None and value <= 0:
        raise InputError(flag, flag.lstrip("-"), f"must be greater than zero, got {value}")
    return value


def _out_dir(path):
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError("--out", "out", f"cannot create the output directory {str(out)!r}: {e.strerror}") from None
    return out


def _load(args, speeds=None):
    """Load the scenario, apply the command line's overrides, and say which files its names resolved to."""
    from .config import load_scenario, resolved_files
    from .sweep import apply_overrides
    sc = load_scenario(args.scenario, speeds=speeds)
    apply_overrides(sc, _overrides(args))
    print(resolved_files(sc), flush=True)
    return sc


def _lock_out(out):
    """Hold an exclusive lock on --out for the rest of the process: two runs or sweeps never write
    into one directory at once (the second is refused)."""
    import fcntl
    import os
    path = out / ".bridge_sim.lock"
    f = open(path, "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        holder = f.read().strip() or "?"
        f.close()
        raise InputError("--out", "out", f"another bridge-sim run or sweep (pid {holder}) is writing into {str(out)!r}; "
                         "wait for it to end or choose another --out") from None
    f.seek(0)
    f.truncate()
    f.write(str(os.getpid()))
    f.flush()
    _LOCKS.append(f)
    return f


_LOCKS = []


def _signals_raise():
    """SIGTERM (and SIGINT) raise sweep.Interrupted in the main thread, so a sweep can stop its
    workers and write what finished before it exits (143 / 130)."""
    import signal
    from .sweep import Interrupted

    def handler(signum, frame):
        raise Interrupted(signum)
    signal.signal(signal.SIGTERM, handler)


def cmd_run(args):
    from . import analysis, results
    from .bridge import BridgeModel
    sc = _load(args, [args.speed] if args.speed else None)
    fmt = _format(args, sc)
    ic = sc.initial_conditions[0]
    if args.case:
        names = [c.name for c in sc.initial_conditions]
        if args.case not in names:
            raise InputError(args.scenario, "initial_conditions", f"no initial condition named {args.case!r} (have: {', '.join(names)})")
        ic = sc.initial_conditions[names.index(args.case)]
    out = _out_dir(args.out)
    if args.mode == "ros":
        # The nodes read the scenario file themselves: an override here would silently not reach them.
        for flag, value in (("--dt", args.dt), ("--integrator", args.integrator), ("--coupling", args.coupling)):
            if value:
                raise InputError(flag, flag.lstrip("-"), "is not passed to the ROS nodes (they read the scenario file, "
                                 "and couple partitioned); set solver." + flag.lstrip("-") + " in the scenario instead")
        from .ros.launcher import run_ros
        return run_ros(args.scenario, args.speed or sc.speed_labels[0], ic.name, out, composed=args.composed,
                       scene=args.scene)
    for flag, value in (("--scene", args.scene), ("--composed", args.composed)):
        if value:
            raise InputError(flag, flag.lstrip("-"), "needs --mode ros (it is a ROS node system option)")
    _lock_out(out)
    speeds, labels = sc.speeds[:1], sc.speed_labels[:1]
    res = analysis.simulate(sc, speeds, labels, ic)[0]
    model = BridgeModel(sc.bridge, condense=sc.solver.condense)
    md = results.write_tables(out, sc, model, [res])
    path = results.write_history(out, res, sc.outputs.units, fmt)
    print(md)
    if res.tensile_steps:
        print(f"warning: {res.tensile_wheels} wheel(s) had a tensile contact force on {res.tensile_steps} wheel-steps; "
              f"{results.TENSILE_ASSUMPTION}", file=sys.stderr)
    print(f"wrote {out / 'impact.csv'}" + (f" and {path}" if path else ""))
    return 0


def _say_tensile(cases, sc, prefix=""):
    """The CLI's summary of contact in tension: the share per speed (stdout) and the warning (stderr)."""
    from . import results
    shares = results.tensile_shares(cases, sc.speeds)
    if not shares:
        return
    print(prefix + results.tensile_line(shares, results.speed_label(sc.outputs.units)))
    warning = results.tensile_warning(shares)
    if warning:
        print(f"warning: {prefix}{warning}", file=sys.stderr)


def cmd_sweep(args):
    import os
    from . import analysis, coupling, report, results
    from . import sweep as sweep_mod
    from .bridge import BridgeModel
    _positive(args.workers, "--workers")
    _positive(args.batch, "--batch")
    _positive(args.realisations, "--realisations")
    sc = _load(args)
    if args.realisations is not None:
        if sc.realisations is None:
            raise InputError(args.scenario, "realisations", "missing key (--realisations overrides realisations.count)")
        sc.realisations.count = args.realisations
        sc.realisations.round = min(sc.realisations.round, args.realisations)
    fmt = _format(args, sc)
    model = BridgeModel(sc.bridge, condense=sc.solver.condense, damping=sc.damping)
    # Input errors common to every case (dt, speeds, outputs, size) are refused before any case runs.
    groups = coupling.setups(sc, model=model)
    selected = analysis.selection(model, sc)
    batches = sweep_mod.plan(sc, args.batch, model=model)
    workers = args.workers or (os.cpu_count() or 1)
    history = not args.no_history and sc.outputs.history
    sc.outputs.history = history          # the estimate counts only the histories that are written
    realisations = {}
    if sc.realisations is not None:       # every speed × initial condition × realisation × model, no histories
        realisations = {"realisations": True, "batch_size": args.batch,
                        "count_where": ("--realisations", "realisations") if args.realisations else None}
        sc.outputs.history = False
    # (a realisations sweep runs up to `workers` of a round's batches side by side: budget.check counts them)
    analysis.check_budget(sc, groups, selected, [[i for _, i in b] for b in batches],
                          parallel=1 if args.scheduler else (workers if realisations else min(workers, len(batches))),
                          what="sweep", **realisations)
    sc.outputs.history = history
    out = _out_dir(args.out)
    _lock_out(out)
    if sc.realisations is not None:
        return _sweep_realisations(args, sc, model, out)
    _signals_raise()
    tables = results.Progressive(out, sc, model)
    try:
        entries = sweep_mod.sweep(sc, str(Path(args.scenario).resolve()), workers=workers, scheduler=args.scheduler,
                                  batch_size=args.batch, overrides=_overrides(args),
                                  history_dir=str(out) if history else None, history_format=fmt,
                                  progress=not args.quiet, on_entry=tables.add, batches=batches)
    except sweep_mod.Interrupted as exc:
        tables.close()
        for tmp in out.glob(".*.tmp"):          # a killed worker's unfinished history
            tmp.unlink(missing_ok=True)
        entries = exc.entries or []
        ok = [e["result"] for e in entries if "result" in e]
        note = f"interrupted by {exc} after {len(ok)} of {len(entries)} cases; cases.csv lists those not run"
        results.write_tables(out, sc, model, ok, entries, partial=note)
        print(f"{note}; wrote the tables of the finished cases in {out}", file=sys.stderr)
        return 128 + int(exc.signum)
    tables.close()
    ok = [e["result"] for e in entries if "result" in e]
    results.write_tables(out, sc, model, ok, entries)
    report.write_report(sc, entries, out)
    failed = [e for e in entries if "error" in e]
    _say_tensile(ok, sc)
    print(f"{len(ok)} of {len(entries)} cases done; wrote {out / 'impact.csv'}, {out / 'impact.md'}, {out / 'cases.csv'}")
    for e in failed:
        print(f"failed: {e['label']} / {e['ic']}: {e['error']}", file=sys.stderr)
    return 1 if failed else 0


def _sweep_realisations(args, sc, model, out):
    """Every speed × initial condition × realisation, in rounds until the 95th percentile converges
    (montecarlo.run); writes the probabilistic report (probreport)."""
    from . import montecarlo, probreport, report
    msel, jsel = report.designated(model, sc)
    entries, used = montecarlo.run(sc, str(Path(args.scenario).resolve()), msel, jsel, progress=not args.quiet,
                                   workers=args.workers, scheduler=args.scheduler, batch_size=args.batch,
                                   overrides=_overrides(args))
    probreport.write(sc, entries, used, out, deterministic=_level_track(sc, model))
    failed = [e for e in entries if "error" in e]
    for m, (n, conv) in sorted(used.items()):
        name = sc.realisations.models[m].name
        print(f"{name}: {n} realisations" + (" (converged)" if conv else ""))
        _say_tensile([e["result"] for e in entries if e["realisation"][0] == m and "result" in e], sc, f"{name}: ")
    print(f"{len(entries) - len(failed)} of {len(entries)} cases done; wrote {out / 'probabilistic_impact.md'}, "
          f"{out / 'table7_probabilistic.md'}, {out / 'realisations.csv'}")
    for e in failed:
        print(f"failed: {e['label']} / {e['ic']} / realisation {e['realisation'][1]}: {e['error']}", file=sys.stderr)
    return 1 if failed else 0


def _level_track(sc, model):
    """probreport.level_track, the band plots' deterministic line; None (with a warning) if it fails."""
    from . import probreport
    try:
        return probreport.level_track(sc, model)
    except (SimulationError, InputError) as e:        # diverged, or refused by the budget: the report goes on
        print(f"warning: the level-track run failed, the band plots have no deterministic line: {e}", file=sys.stderr)
        return None


def cmd_modes(args):
    from .bridge import BridgeModel
    _positive(args.count, "--count")
    sc = _load(args)
    model = BridgeModel(sc.bridge, condense=sc.solver.condense, damping=sc.damping)
    f = model.modes(args.count).frequencies
    print(f"{sc.bridge.name}: {model.n} DOFs ({'condensed to vertical' if model.condensed else 'full'})")
    print("mode  frequency [Hz]  period [s]")
    for i, fi in enumerate(f, 1):
        print(f"{i:4d}  {fi:14.4f}  {1 / fi if fi > 0 else float('inf'):10.5f}")
    return 0


def cmd_replay(args):
    from .ros import replay
    return replay.run_args(args)


def cmd_bag(args):
    import yaml

    from .ros import bag_reader
    path = Path(args.path)
    if not path.exists():
        raise InputError(str(path), "bag", "no such file or bag directory")
    try:
        if args.bag_command == "info":
            print(bag_reader.info(path), end="")
            return 0
        if args.output and Path(args.output).exists():
            raise InputError(args.output, "--output", "exists; choose a new path")
        kept = bag_reader.recover(path, args.output)
    except InputError:
        raise
    except (OSError, ValueError, LookupError, TypeError, yaml.YAMLError) as e:   # missing, not MCAP, bad metadata.yaml
        raise InputError(str(path), "bag", f"not a readable MCAP recording ({type(e).__name__}: {' '.join(str(e).split())})") from None
    print(f"recovered {args.output or path}: {kept} messages kept")
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Input accepted on request (solver.allow_extreme) is one line on stderr; other warnings as Python shows them."""
    if issubclass(category, InputWarning):
        print(f"warning: {message}", file=sys.stderr)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


_python_showwarning = warnings.showwarning


def main(argv=None):
    args = _parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("always", InputWarning)
        warnings.showwarning = _show_warning
        return _main(args)


def _main(args):
    try:
        return {"run": cmd_run, "sweep": cmd_sweep, "modes": cmd_modes, "replay": cmd_replay,
                "bag": cmd_bag}[args.command](args) or 0
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BaseException as e:                 # sweep.Interrupted outside a sweep's own handling
        if type(e).__name__ == "Interrupted":
            print("interrupted", file=sys.stderr)
            return 128 + int(e.signum)
        raise


if __name__ == "__main__":
    sys.exit(main())
