"""The Foxglove layout of a run (config/foxglove/<scenario>.json), made from the bridge model.

Panels: the 3-D view of ``/markers`` (trusses coloured by stress, vehicles as boxes) in the
bridge frame; plots of the midspan deflection, of a hanger's axial force (a girder element's
midpoint moment) against its static envelope, and of the impact envelope of every member against
its index, with the AREMA limits; the diagnostics summary and detail panels. Array elements are addressed by index in the
BridgeModel's order (Foxglove message paths cannot look an id up in a plain array), so the
layout is made per bridge: ``python -m bridge_sim.foxglove SCENARIO OUT.json`` writes one, and
the test checks the committed ones are what this module gives.
"""
import json
import sys

import numpy as np

PANELS = ("3D!bridge", "Plot!deflection", "Plot!hanger", "Plot!impact", "DiagnosticSummary!bridge_sim",
          "DiagnosticStatusPanel!bridge_sim")


def midspan_joint(model):
    """Index of the near-plane deck joint closest to midspan."""
    near = [i for i, p in enumerate(model.joint_planes) if p == "near"]
    deck = [i for i in near if np.isclose(model.joint_y[i], model.deck_y)]
    mid = 0.5 * (float(np.min(model.joint_x)) + float(np.max(model.joint_x)))
    return min(deck or near, key=lambda i: (abs(model.joint_x[i] - mid), i))


def shown_member(model):
    """Index of the near-plane hanger nearest midspan (else the near vertical or member nearest it)."""
    near = [i for i, p in enumerate(model.member_planes) if p == "near"]
    for kind in ("hanger", "vertical"):
        pick = [i for i in near if model.member_kinds[i] == kind]
        if pick:
            break
    else:
        pick = near
    pos = {j: k for k, j in enumerate(model.joint_ids)}
    mid = 0.5 * (float(np.min(model.joint_x)) + float(np.max(model.joint_x)))
    x = lambda i: 0.5 * (model.joint_x[pos[model.member_start[i]]] + model.joint_x[pos[model.member_end[i]]])  # noqa: E731
    return min(pick, key=lambda i: (abs(x(i) - mid), i))


def _path(value, label, color=None):
    p = {"value": value, "enabled": True, "timestampMethod": "headerStamp", "label": label}
    if color:
        p["color"] = color
    return p


def _plot(title, paths, x_axis="timestamp"):
    return {"foxglovePanelTitle": title, "paths": paths, "showXAxisLabels": True, "showYAxisLabels": True,
            "showLegend": True, "legendDisplay": "floating", "isSynced": True, "xAxisVal": x_axis}


def layout(model, frame_id="bridge", namespace=""):
    """The layout (a JSON-ready dict) for a run of ``model`` in ``namespace``."""
    ns = namespace.rstrip("/")
    t = lambda name: f"{ns}/{name}"  # noqa: E731
    j, m = midspan_joint(model), shown_member(model)
    jid, mid = model.joint_ids[j], model.member_ids[m]
    # BridgeResponse.member_force: a truss member's axial force, a girder element's midpoint moment
    quantity, unit = ("midpoint moment", "N m") if model.kind == "girder" else ("axial force", "N")
    span = float(np.max(model.joint_x) - np.min(model.joint_x))
    config = {
        "3D!bridge": {
            "foxglovePanelTitle": f"{model.spec.name}: members by stress, vehicles",
            "followMode": "follow-none", "followTf": frame_id,
            "scene": {"transforms": {"visible": True}, "backgroundColor": "#1e1e24"},
            "cameraState": {"distance": 1.3 * span, "perspective": True, "phi": 60.0, "thetaOffset": 30.0,
                            "target": [0.5 * span, 0.0, 0.0], "targetOffset": [0.0, 0.0, 0.0],
                            "targetOrientation": [0.0, 0.0, 0.0, 1.0], "fovy": 45.0, "near": 0.5, "far": 5000.0},
            "transforms": {}, "layers": {},
            "topics": {t("markers"): {"visible": True}},
        },
        "Plot!deflection": _plot(f"Midspan deflection, joint {jid} (m, down +)", [
            _path(f"{t('bridge_response')}.joint_deflection[{j}]", f"joint {jid} deflection"),
            _path(f"{t('impact_envelope')}.joint_static_max[{j}]", f"joint {jid} static max", "#888888")]),
        "Plot!hanger": _plot(f"{model.member_kinds[m]} {mid}: {quantity} against its static envelope ({unit})", [
            _path(f"{t('bridge_response')}.member_force[{m}]", f"member {mid} {quantity.split()[-1]}"),
            _path(f"{t('impact_envelope')}.member_static_max[{m}]", f"member {mid} static max", "#888888"),
            _path(f"{t('impact_envelope')}.member_dynamic_max[{m}]", f"member {mid} dynamic max", "#d62728")]),
        "Plot!impact": _plot("Impact envelope per member (fraction) and AREMA limit, by member index", [
            _path(f"{t('impact_envelope')}.member_impact_positive[:]", "impact, tension"),
            _path(f"{t('impact_envelope')}.member_impact_negative[:]", "impact, compression"),
            _path(f"{t('impact_envelope')}.member_arema_limit[:]", "AREMA limit", "#888888")], x_axis="index"),
        "DiagnosticSummary!bridge_sim": {"minLevel": 0, "pinnedIds": [], "hardwareIdFilter": "",
                                         "topicToRender": t("diagnostics"), "sortByLevel": True},
        "DiagnosticStatusPanel!bridge_sim": {"topicToRender": t("diagnostics"), "collapsedSections": [],
                                             "selectedHardwareId": "", "splitFraction": 0.5},
    }
    return {
        "configById": config,
        "globalVariables": {}, "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {
            "direction": "row", "splitPercentage": 62,
            "first": {"direction": "column", "splitPercentage": 60, "first": "3D!bridge",
                      "second": {"direction": "row", "first": "Plot!deflection", "second": "Plot!hanger"}},
            "second": {"direction": "column", "splitPercentage": 40, "first": "Plot!impact",
                       "second": {"direction": "column", "first": "DiagnosticSummary!bridge_sim",
                                  "second": "DiagnosticStatusPanel!bridge_sim"}},
        },
    }


def topics_named(lay):
    """Every topic a layout reads (the part of each message path before the first '.')."""
    out = set()
    for cfg in lay["configById"].values():
        for p in cfg.get("paths", []):
            out.add(p["value"].split(".", 1)[0])
        out.update(cfg.get("topics", {}))
        if "topicToRender" in cfg:
            out.add(cfg["topicToRender"])
    return sorted(out)


def dumps(lay):
    return json.dumps(lay, indent=2, sort_keys=True) + "\n"


def main(argv=None):
    from .coupling import setup
    from .config import load_scenario
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m bridge_sim.foxglove SCENARIO OUT.json", file=sys.stderr)
        return 2
    sc = load_scenario(argv[0])
    model = setup(sc, float(sc.speeds[0])).model
    with open(argv[1], "w") as f:
        f.write(dumps(layout(model)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
