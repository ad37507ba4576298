"""The node list of one bridge_sim system, written once: the launcher (separate processes or
composed) and launch/bridge_sim.launch.py both take it from :func:`node_specs`.

A system is the bridge node, one vehicle node per vehicle run as a node, the monitor and the
recorder, each with the parameters that make them find each other (docs/ros.md).
"""
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SimulationError
from .ament import config_dir, install_prefixes

PKG = "bridge_sim"
ROS_CONFIG = config_dir() / "ros"
COLLECTOR = "collector"
RECORDING = "recording"           # the recorder's bag directory under out_dir


class RosRunError(SimulationError):
    """The node system failed; the message is the bridge's (or names the process that failed)."""


# ---------------------------------------------------------------- what runs
@dataclass
class NodeSpec:
    name: str                      # process / node name (log file name)
    exe: str                       # executable in lib/bridge_sim
    cls: str                       # "module:Class" for the composed mode
    params: dict = field(default_factory=dict)
    params_file: str = None


@dataclass
class Options:
    namespace: str = ""
    clock_in_namespace: bool = True      # remap /clock to <ns>/clock (keeps systems apart)
    monitor: bool = True
    recorder: bool = True
    scene: bool = False                  # the scene node: markers and vehicle poses for 3-D tools
    step_timeout: float = 5.0
    match_timeout: float = 30.0
    vehicles: object = "all"             # vehicle indices run as nodes ("all" or a list)
    bridge_params: dict = field(default_factory=dict)
    vehicle_params: dict = field(default_factory=dict)
    monitor_params: dict = field(default_factory=dict)
    collect: bool = True


def node_specs(n_vehicles, scenario_path, speed, ic_name, out_dir, opt):
    """The nodes of one system with their parameters (n_vehicles: the scenario's vehicle count)."""
    common = {"scenario": str(Path(scenario_path).resolve()), "speed": str(speed), "initial_condition": ic_name}
    V = int(n_vehicles)
    remote = list(range(V)) if opt.vehicles == "all" else [int(v) for v in opt.vehicles]
    monitor, recorder = opt.monitor, opt.recorder
    listeners = ([COLLECTOR] if opt.collect else []) + (["scene"] if opt.scene else [])
    state_subs = len(listeners) + (1 if recorder else 0)
    out = str(Path(out_dir).resolve())
    specs = [NodeSpec("bridge", "bridge_node", "bridge_sim.ros.bridge_node:BridgeNode",
                      {**common, "expected_vehicles": [str(v) for v in remote] or ["none"],
                       "wait_for_monitor": monitor, "wait_for_recorder": recorder,
                       "wait_for_nodes": listeners or [""], "state_subscribers": state_subs,
                       "match_timeout": float(opt.match_timeout),
                       "step_timeout": float(opt.step_timeout), **opt.bridge_params},
                      str(ROS_CONFIG / "bridge_node.yaml"))]
    for v in remote:
        specs.append(NodeSpec(f"vehicle_{v}", "vehicle_node", "bridge_sim.ros.vehicle_node:VehicleNode",
                              {**common, "vehicle_index": v, "state_subscribers": state_subs,
                               "wait_for_recorder": recorder,
                               # longer than the bridge's, so that the bridge names a silent vehicle first
                               "match_timeout": float(opt.match_timeout), "step_timeout": float(opt.step_timeout) + 5.0,
                               **opt.vehicle_params},
                              str(ROS_CONFIG / "vehicle_node.yaml")))
    if monitor:
        specs.append(NodeSpec("monitor", "monitor_node", "bridge_sim.ros.monitor_node:MonitorNode",
                              {**common, "output_dir": out, **opt.monitor_params}, str(ROS_CONFIG / "monitor_node.yaml")))
    if recorder:
        specs.append(NodeSpec("recorder", "recorder_node", "bridge_sim.ros.recorder_node:RecorderNode",
                              {"output": str(Path(out) / RECORDING), "overwrite": True},
                              str(ROS_CONFIG / "recorder_node.yaml")))
    if opt.scene:
        specs.append(NodeSpec("scene", "scene_node", "bridge_sim.ros.scene_node:SceneNode",
                              {"wait_for_subscribers": 1 if recorder else 0}, str(ROS_CONFIG / "scene_node.yaml")))
    return specs


def remap_args(opt):
    args = []
    ns = opt.namespace.rstrip("/")
    if ns:
        args += ["-r", f"__ns:={ns}"]
        if opt.clock_in_namespace:
            args += ["-r", f"/clock:={ns}/clock"]
    return args




# Parameters the launcher sets from its Options, which a user's params_file may set instead under ros2 launch.
TUNING = ("match_timeout", "step_timeout")


def launch_specs(scenario_path, speed, ic_name, out_dir, namespace="", scene=False):
    """The node list for ``ros2 launch`` (launch/bridge_sim.launch.py): the same nodes and wiring as
    the launcher's, with no collector (nobody but the system listens) and without the launcher's
    tuning values (TUNING), so that the installed defaults and a params_file govern those."""
    from ..config import load_scenario
    from ..vehicles import build_fleet
    n = len(build_fleet(load_scenario(scenario_path))[0].ids)
    specs = node_specs(n, scenario_path, speed, ic_name, out_dir,
                       Options(namespace=namespace, collect=False, scene=scene))
    for spec in specs:
        spec.params = {k: v for k, v in spec.params.items() if k not in TUNING}
    return specs


def executable(exe, prefix=None):
    """<prefix>/lib/bridge_sim/<exe>, where `ros2 run` finds it: under `prefix`, else under the
    prefix this package is installed in (a colcon install), AMENT_PREFIX_PATH or the interpreter's."""
    prefixes = [Path(prefix)] if prefix else install_prefixes()
    for p in prefixes:
        path = p / "lib" / PKG / exe
        if os.access(path, os.X_OK):
            return str(path)
    raise RosRunError(f"{prefixes[0] / 'lib' / PKG / exe} not found: run scripts/install_ament_layout "
                      f"(or scripts/setup_env)")


def _ros_value(v):
    """A parameter value as `-p name:=value` needs it (YAML)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_ros_value(x) for x in v) + "]"
    if isinstance(v, str):
        return "'" + v.replace("'", "''") + "'"          # always a string, whatever it looks like
    return repr(v)


def command(spec, opt, prefix=None):
    argv = [executable(spec.exe, prefix), "--ros-args"]
    if spec.params_file and Path(spec.params_file).is_file():
        argv += ["--params-file", spec.params_file]
    argv += remap_args(opt)
    for k, v in spec.params.items():
        argv += ["-p", f"{k}:={_ros_value(v)}"]
    return argv


