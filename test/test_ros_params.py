"""`ros2 param dump` gives files that run the same system again (issue 10, "Parameters and
lifecycle"): during a run every node's parameters are dumped as `ros2 param dump` dumps them
(ListParameters, then GetParameters of every name, written as `/<node>: ros__parameters: ...`,
ros2param's verb/dump.py), and the same system started again from those files alone
(`<exe> --ros-args --params-file <dump>`) gives a byte-identical impact.csv.
"""
import pytest
import yaml

from bridge_sim.ros import launcher
from test_ros_ops import _call, _client_node
from test_ros_system import RUN_TIMEOUT, SCENARIO_TEXT, SPEED, no_leftover_nodes  # noqa: F401

NODES = ("bridge", "vehicle_0", "vehicle_1", "monitor", "recorder")


@pytest.fixture(scope="module")
def long_scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("params") / "warren_05ms.yaml"
    path.write_text(SCENARIO_TEXT.replace('dt: "5 ms"', 'dt: "0.5 ms"'))       # 4,546 steps
    return str(path)


def dump(node, full_name):
    """The text `ros2 param dump <full_name>` prints (ros2param verb/dump.py: sorted names, dotted
    names nested, yaml.dump with default_flow_style=False)."""
    from rcl_interfaces.srv import GetParameters, ListParameters
    from rclpy.parameter import parameter_value_to_python
    names = sorted(_call(node, ListParameters, f"{full_name}/list_parameters", ListParameters.Request()).result.names)
    values = _call(node, GetParameters, f"{full_name}/get_parameters", GetParameters.Request(names=names)).values
    params = {}
    for name, value in zip(names, values):
        *outer, last = name.split(".")
        d = params
        for part in outer:
            d = d.setdefault(part, {})
        d[last] = parameter_value_to_python(value)
    return yaml.dump({full_name: {"ros__parameters": params}}, default_flow_style=False)


def test_param_dump_of_every_node_runs_the_same_system_again(long_scenario, tmp_path):
    out = tmp_path / "run"
    dumps = {}

    def take(system, codes):
        if dumps or len(system.collector.response) < 100:
            return
        ctx, node = _client_node(system.domain_id)
        try:
            for name in NODES:
                dumps[name] = dump(node, "/" + name)
            dumps["step"] = system.collector.last_step
        finally:
            node.destroy_node()
            ctx.shutdown()

    system = launcher.RosSystem(long_scenario, SPEED, "bounce_roll", out)
    try:
        first = system.run(RUN_TIMEOUT, on_poll=take)
    finally:
        system.close()
    N = first.case.n_steps
    assert dumps and dumps.pop("step") < N                 # dumped during the run
    reference = (out / "impact.csv").read_bytes()
    files = {}
    for name, text in dumps.items():
        doc = yaml.safe_load(text)
        assert list(doc) == [f"/{name}"] and "autostart" in doc[f"/{name}"]["ros__parameters"]
        files[name] = tmp_path / f"{name}.yaml"
        files[name].write_text(text)
    assert yaml.safe_load(dumps["vehicle_1"])["/vehicle_1"]["ros__parameters"]["vehicle_index"] == 1
    assert yaml.safe_load(dumps["bridge"])["/bridge"]["ros__parameters"]["speed"] == SPEED

    # The same system again, each node from its dump alone (same outputs: impact.csv is rewritten).
    (out / "impact.csv").unlink()
    again = launcher.RosSystem(long_scenario, SPEED, "bounce_roll", out)
    again.commands = {name: [system.commands[name][0], "--ros-args", "--params-file", str(files[name])]
                      for name in NODES}
    try:
        second = again.run(RUN_TIMEOUT)
    finally:
        again.close()
    assert all(c == 0 for c in second.returncodes.values()), second.returncodes
    assert sorted(second.collector.response) == list(range(N + 1))
    assert (out / "impact.csv").read_bytes() == reference
