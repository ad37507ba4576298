"""Launch one bridge_sim system: bridge, one vehicle node per vehicle, monitor, recorder.

    ros2 launch bridge_sim bridge_sim.launch.py scenario:=/path/to/scenario.yaml \
        speed:='40 mph' initial_condition:=none namespace:=/line_4/bridge_17 output_dir:=/tmp/run

Parameters come from share/bridge_sim/config/ros/<node>.yaml, then these arguments. With a
namespace, /clock is remapped into it (<namespace>/clock) so several systems can share a graph.
The number of vehicle nodes is read from the scenario (bridge_sim must be importable).
Needs ROS 2's launch and launch_ros (not on PyPI): on this project's PyPI-only machines use
`bridge-sim run SCENARIO --mode ros` instead, which starts the same executables the same way.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _nodes(context):
    from bridge_sim.config import load_scenario
    from bridge_sim.vehicles import build_fleet

    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    scenario = os.path.abspath(arg("scenario"))
    ns = arg("namespace").rstrip("/")
    out = arg("output_dir")
    config = os.path.join(get_package_share_directory("bridge_sim"), "config", "ros")
    common = {"scenario": scenario, "speed": arg("speed"), "initial_condition": arg("initial_condition")}
    remap = [("/clock", f"{ns}/clock")] if ns else []
    n_vehicles = len(build_fleet(load_scenario(scenario))[0].ids)

    def node(exe, name, params):
        return Node(package="bridge_sim", executable=exe, name=name, namespace=ns or None, output="screen",
                    parameters=[os.path.join(config, f"{exe}.yaml"), params], remappings=remap)

    nodes = [node("bridge_node", "bridge", dict(common))]
    nodes += [node("vehicle_node", f"vehicle_{i}", {**common, "vehicle_index": i}) for i in range(n_vehicles)]
    nodes.append(node("monitor_node", "monitor", {**common, "output_dir": out}))
    nodes.append(node("recorder_node", "recorder", {"output": os.path.join(out, "recording")}))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", description="Scenario YAML file"),
        DeclareLaunchArgument("speed", default_value="", description="Speed, e.g. '40 mph' (default: the scenario's first)"),
        DeclareLaunchArgument("initial_condition", default_value="", description="Initial condition name (default: the first)"),
        DeclareLaunchArgument("namespace", default_value="", description="Namespace of the whole system, e.g. /line_4/bridge_17"),
        DeclareLaunchArgument("output_dir", default_value=".", description="Where impact.csv and the recording go"),
        OpaqueFunction(function=_nodes),
    ])
