"""The composed run: every node of a bridge_sim system in this process, on one Loop (one executor).
The nodes' code runs as is; only the loop is shared."""
import time
from pathlib import Path

from .nodes import Options, RosRunError, node_specs, remap_args
from .collect import RunResult, make_collector
from .supervisor import DomainLease, _sigterm_as_interrupt, local_context


def _load_class(path):
    import importlib
    mod, cls = path.split(":")
    return getattr(importlib.import_module(mod), cls)


def run_composed(scenario_path, speed, ic_name, out_dir, timeout=600.0, domain_id=None, **options):
    """Every node of the system in this process, on one Loop (one executor)."""
    import rclpy
    from rclpy.parameter import Parameter

    from . import lockstep
    from ..case import Case
    from .bridge_node import LockstepError
    opt = Options(**options)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    case = Case(scenario_path, speed, ic_name)
    lease = DomainLease() if domain_id is None else None
    did = lease.domain_id if lease else int(domain_id)
    ctx = local_context(did)
    nodes = []
    loop = None
    t0 = time.monotonic()
    try:
        with _sigterm_as_interrupt():
            specs = node_specs(len(case.vehicle_ids), scenario_path, speed, ic_name, out_dir, opt)
            cli = ["--ros-args", *remap_args(opt)]
            ns = opt.namespace or None
            loop = lockstep.Loop(ctx)
            collector = make_collector(case, ctx, opt)
            if collector is not None:
                nodes.append(collector)
                loop.add(collector)
            built = {}
            for spec in specs:
                params = [Parameter(k, value=v) for k, v in spec.params.items()]
                kwargs = dict(context=ctx, namespace=ns, parameter_overrides=params,
                              cli_args=cli + (["--params-file", spec.params_file]
                                              if spec.params_file and Path(spec.params_file).is_file() else []))
                if spec.exe == "vehicle_node":
                    kwargs["vehicle_index"] = spec.params["vehicle_index"]
                node = _load_class(spec.cls)(**kwargs)
                built[spec.name] = node
                nodes.append(node)
                loop.add(node)
            bridge = built["bridge"]
            vehicles = [n for k, n in built.items() if k.startswith("vehicle_")]
            lockstep.wait_for_graph(ctx, bridge.needs(), opt.match_timeout)
            t_begin, c_begin = time.monotonic(), time.process_time()
            bridge.begin()
            ticks = [n.tick for n in [bridge, *vehicles]]

            def done():
                return bridge.done and all(v.done for v in vehicles) and (collector is None or collector.complete()
                                                                         or bridge.error is not None)

            def tick():
                for t in ticks:
                    t()
            if not loop.spin_until(done, timeout=timeout, tick=tick):
                if not ctx.ok():
                    raise RosRunError("shut down")
                raise RosRunError(f"the composed node system did not finish within {timeout:g} s")
            lockstep_time = (bridge.step, time.monotonic() - t_begin)
            cpu = 1e6 * (time.process_time() - c_begin) / max(bridge.step, 1)
            # Others (monitor, recorder) may still have messages queued: serve them a little.
            for _ in range(5):
                loop.spin_once(0.02)
            bridge.finish()
            if bridge.error:
                # the recorder ends on the bridge's ERROR once the bridge has gone, which here is
                # only after this run: it writes what it holds now
                recorder = built.get("recorder")
                if recorder is not None:
                    recorder.finish()
                raise RosRunError(bridge.error)
            for v in vehicles:
                if v.error:
                    raise RosRunError(v.error)
            _finish_peers(built)
            return RunResult({}, collector, case, out_dir, did, time.monotonic() - t0, lockstep=lockstep_time,
                             cpu_per_step=cpu)
    except LockstepError as e:
        raise RosRunError(str(e)) from None
    except (lockstep.MatchTimeout, lockstep.PublishError) as e:
        raise RosRunError(str(e)) from None
    finally:
        if loop is not None:
            loop.close()
        for n in nodes:
            try:
                n.destroy_node()
            except Exception:
                pass
        if ctx.ok():
            ctx.shutdown()
        if lease:
            lease.close()


def _finish_peers(built):
    """Let the monitor and recorder write their outputs (whatever close/finish they offer)."""
    for name in ("monitor", "recorder"):
        node = built.get(name)
        for meth in ("finish", "close"):
            fn = getattr(node, meth, None)
            if callable(fn):
                fn()
                break


