"""ROS equals in-process (1e-9) with a track irregularity on: the bridge node owns the track, its
WheelKinematics carry the rail profile, its diagnostics (so the MCAP) name the realisation.

The test_warren crossing of test_ros_system.py (60 mph, dt = 5 ms) on an FRA class 4 track with a
20 m approach (604 steps); its helpers compare the runs. The band starts at 3 m: a wave needs 20
steps of travel (irregularity.STEPS_PER_WAVELENGTH), 2.69 m at 60 mph and 5 ms.
"""
import numpy as np
import pytest
import yaml

from bridge_sim.ros import launcher, mcap_io
from test_ros_system import (RUN_TIMEOUT, SCENARIO_TEXT, SPEED, assert_rel, no_leftover_nodes,  # noqa: F401
                             no_rejections, reference)

REALISATION = "main: FRA class 4, seed 29, band 3-100 m, approach 20 m, taper 10 m"
IRREGULARITY = {"model": "fra", "class": 4, "seed": 29, "band": ["3 m", "100 m"], "approach": "20 m", "taper": "10 m"}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """test_ros_system's scenario, its track made FRA class 4 and only its `none` initial condition kept."""
    data = yaml.safe_load(SCENARIO_TEXT)
    data["tracks"][0]["irregularity"] = IRREGULARITY
    data["initial_conditions"] = [{"name": "none"}]
    data["name"] += ", FRA class 4 track"
    out = tmp_path_factory.mktemp("ros_irregular") / "warren_fra4.yaml"
    out.write_text(yaml.safe_dump(data))
    return str(out)


def assert_matches_in_process(run, path):
    ref = reference(path, "none")
    res = run.result
    assert res.n_steps == ref["n"] == 604
    h = res.history
    for key, want in (("joint_deflection", "defl"), ("member_force", "force"), ("vehicle_state", "body"),
                      ("contact_force", "contact")):
        assert_rel(h[key], ref[want], key)
    for k in ("member_max", "member_min", "joint_max", "joint_min"):
        assert_rel(res.dynamic[k], ref["sim"].dynamic[k], f"dynamic envelope {k}")
    assert res.irregularity == ref["sim"].irregularity == REALISATION
    # the rail profile is really under the wheels: the bodies bounce on the approach, off the span
    on_approach = np.arange(ref["n"] + 1) * res.dt * 26.8224 < 15.0
    assert np.abs(h["vehicle_state"][on_approach, :, 0]).max() > 1e-4


def test_separate_processes_match_in_process_run_on_an_irregular_track(scenario, tmp_path):
    run = launcher.run_system(scenario, SPEED, "none", tmp_path, timeout=RUN_TIMEOUT)     # writes impact.md too
    assert all(c == 0 for c in run.returncodes.values()), run.returncodes
    assert_matches_in_process(run, scenario)
    no_rejections(run)
    assert f"Track irregularity: {REALISATION}" in (tmp_path / "impact.md").read_text()
    recorded = [kv.value for r in mcap_io.read_messages(tmp_path / launcher.RECORDING, ["/diagnostics"])
                for st in r.message.status for kv in st.values if kv.key == "track_irregularity"]
    assert recorded and set(recorded) == {REALISATION}


def test_composed_with_one_vehicle_inside_the_bridge_on_an_irregular_track(scenario, tmp_path):
    run = launcher.run_system(scenario, SPEED, "none", tmp_path, composed=True, timeout=RUN_TIMEOUT,
                              vehicles=[1], monitor=False, recorder=False)
    assert_matches_in_process(run, scenario)
    no_rejections(run)
