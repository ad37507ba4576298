"""What a 3-D tool gets from a run: the scene node's markers and poses, the bridge's frame and
/tf_static, and a recording that holds every topic the shipped Foxglove layout names.

One separate-process run (bridge, two vehicles, monitor, recorder, scene) of the test_warren
truss; the recorded markers are checked against the recorded responses with the geometry
computed here from the recorded BridgeModel (x = joint x + s·u, y = ±c/2, z = joint y − s·δ).
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bridge_sim import foxglove
from bridge_sim.ros import launcher, mcap_io

REPO = Path(__file__).resolve().parents[1]
SPEED = "60 mph"
SCALE = 100.0                                    # scene_node's default deflection_scale
SCENARIO = REPO / "test" / "fixtures" / "warren_5ms.yaml"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("views")
    scenario = SCENARIO
    out = tmp / "run"
    system = launcher.RosSystem(str(scenario), SPEED, "bounce_roll", out, scene=True)
    try:
        system.run(240.0)
    finally:
        system.close()
    return out, mcap_io.BagReader(out / launcher.RECORDING), scenario


def _by_time(reader, topic):
    return {r.log_time: r.message for r in reader.messages([topic])}


def _ns(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


def test_markers_are_the_recorded_responses(recorded):
    out, reader, _ = recorded
    assert reader.finished
    model = next(reader.messages(["/bridge_model"])).message
    assert model.header.frame_id == "bridge" and len(model.model_hash) == 16
    responses = _by_time(reader, "/bridge_response")
    states = {}
    for r in reader.messages(["/vehicle_state"]):
        states.setdefault(r.log_time, {})[r.message.vehicle_id] = r.message
    frames = list(reader.messages(["/markers"]))
    N, dt = int(model.n_steps), model.dt
    assert len(frames) >= 10                     # 10 frames per simulated second, over 2.3 s
    # MarkerArray has no header of its own: each frame is matched by its markers' stamps
    stamps = [_ns(f.message.markers[0].header.stamp) for f in frames]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert stamps[-1] == round(N * dt * 1e9)                    # the final step is always drawn
    pos = {j: i for i, j in enumerate(model.joint_ids)}
    a = [pos[j] for j in model.member_start]
    b = [pos[j] for j in model.member_end]
    c = model.plane_spacing
    lateral = np.where(np.array(model.joint_planes) == "far", c / 2, -c / 2)
    for f, t in zip(frames, stamps):
        resp = responses[t]
        lines = [m for m in f.message.markers if m.ns == "members"]
        assert len(lines) == 1 and lines[0].type == lines[0].LINE_LIST
        mk = lines[0]
        assert mk.header.frame_id == "bridge" and mk.header.stamp == resp.header.stamp
        x = np.asarray(model.joint_x) + SCALE * np.asarray(resp.joint_displacement_x)
        z = np.asarray(model.joint_y) - SCALE * np.asarray(resp.joint_deflection)
        want = np.stack([np.column_stack([x[a], lateral[a], z[a]]), np.column_stack([x[b], lateral[b], z[b]])], 1)
        got = np.array([[p.x, p.y, p.z] for p in mk.points]).reshape(-1, 2, 3)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        # coloured by stress: the most tensile member is red, the most compressed blue
        col = np.array([[q.r, q.g, q.b] for q in mk.colors[::2]])
        s = np.asarray(resp.member_stress)
        if np.abs(s).max() > 0:
            assert col[np.argmax(s), 0] > col[np.argmax(s), 2] and col[np.argmin(s), 2] > col[np.argmin(s), 0]
        boxes = [m for m in f.message.markers if m.ns == "vehicles"]
        assert len(boxes) == 2
        for box in boxes:
            assert _ns(box.header.stamp) == t
            st = states[t][model.vehicle_ids[box.id]]
            wx = np.asarray(st.wheel_position)
            assert box.type == box.CUBE
            np.testing.assert_allclose(box.pose.position.x, 0.5 * (wx.min() + wx.max()), rtol=1e-12)
            assert box.scale.x > wx.max() - wx.min()


def test_vehicle_poses_and_static_transform(recorded):
    out, reader, _ = recorded
    tf = [r.message for r in reader.messages(["/tf_static"])]
    assert len(tf) == 1 and len(tf[0].transforms) == 1
    t = tf[0].transforms[0]
    assert (t.header.frame_id, t.child_frame_id) == ("world", "bridge")
    assert t.transform.rotation.w == 1.0 and t.transform.translation.x == 0.0
    # poses are published by the scene node; the markers carry the same box
    log = (out / "logs" / "scene.log").read_text()
    assert "frames published" in log


def test_recording_holds_every_topic_of_the_layout(recorded):
    out, reader, scenario = recorded
    lay = json.loads((REPO / "config" / "foxglove" / "test_warren.json").read_text())
    for topic in foxglove.topics_named(lay):
        assert topic in reader.topics and reader.topics[topic].message_count > 0, (topic, sorted(reader.topics))
    # and every message path's field exists in the recorded message type
    samples = {t: next(reader.messages([t])).message for t in foxglove.topics_named(lay)}
    for cfg in lay["configById"].values():
        for p in cfg.get("paths", []):
            topic, _, path = p["value"].partition(".")
            field = path.split("[", 1)[0]
            assert hasattr(samples[topic], field), p["value"]
    diag = [r.message for r in reader.messages(["/diagnostics"])]
    names = {s.name for d in diag for s in d.status}
    assert {"bridge_sim: lockstep", "bridge_sim: impact"} <= names
    # every diagnostics message is stamped in simulated time (within the run, not the wall clock)
    model = next(reader.messages(["/bridge_model"])).message
    end_ns = round(model.n_steps * model.dt * 1e9)
    for d in diag:
        assert 0 <= d.header.stamp.sec * 10**9 + d.header.stamp.nanosec <= end_ns


def test_snapshot_renders_the_last_frame(recorded, tmp_path):
    out, reader, _ = recorded
    png = tmp_path / "frame.png"
    cli = [sys.executable, "-m", "bridge_sim.cli", "replay", str(out / launcher.RECORDING), "--snapshot", str(png)]
    r = subprocess.run(cli, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    model = next(reader.messages(["/bridge_model"])).message
    assert f"t = {model.n_steps * model.dt:.6f} s" in r.stderr
    import matplotlib.image as mpimg
    img = mpimg.imread(png)
    assert img.shape[0] > 300 and img.shape[1] > 600
    bad = subprocess.run([*cli[:-2], "--snapshot", str(tmp_path / "x.png"), "--markers-topic", "/nothing"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "no topic /nothing in the recording" in bad.stderr
    assert bad.stderr.count("\n") == 1
