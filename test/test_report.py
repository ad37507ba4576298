"""The sweep report (bridge_sim.report): R-447 Tables 3-7 and the Appendix D plots.

One small sweep of config/scenarios/test_warren.yaml (2 speeds x 2 initial conditions) through the
CLI, on a copy of its bridge with a ballasted deck and field-test maxima (report.test_max_impact);
every number of tables.md, table_<ic>.csv and table7.* is checked against the CaseResults, converted
here with an independent pint registry and with areas read from the bridge YAML.
"""
import csv
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pint
import pytest
import yaml

from bridge_sim import arema, cli, report
from bridge_sim.bridge import BridgeModel
from bridge_sim.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "config" / "scenarios" / "test_warren.yaml"
BRIDGE = ROOT / "config" / "bridges" / "test_warren.yaml"
# a field-test maximum, given in the bridge file's report.test_max_impact: R-447 Table 7's Priest River
# bottom chord (13.8 %), from config/r447/report_data.yaml
FIELD = {"bottom_chord": yaml.safe_load((ROOT / "config" / "r447" / "report_data.yaml").read_text())
         ["table_7"]["priest_river"]["bottom_chord"]["max_test"]}

U = pint.UnitRegistry()


def conv(value, si, unit):
    return U.Quantity(value, si).to(unit).magnitude


def scenario_with_bridge(directory, edit):
    """config/scenarios/test_warren.yaml on a copy of its bridge file changed by edit(bridge dict)."""
    b = bridge_yaml()
    edit(b)
    bridge = directory / "bridge.yaml"
    bridge.write_text(yaml.safe_dump(b, sort_keys=False))
    sc = yaml.safe_load(SCENARIO.read_text())
    sc["bridge"] = str(bridge)
    path = directory / "scenario.yaml"
    path.write_text(yaml.safe_dump(sc, sort_keys=False))
    return path, bridge


def field_tested_ballasted(b):
    b["floor"]["deck"] = "ballasted"              # only the AREMA limits depend on it
    b["report"]["test_max_impact"] = dict(FIELD)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The CLI sweep; write_report is wrapped only to capture the entries (the field tests come from
    the bridge file)."""
    path, _ = scenario_with_bridge(tmp_path_factory.mktemp("scenario"), field_tested_ballasted)
    out = tmp_path_factory.mktemp("sweep")
    captured = {}
    original = report.write_report

    def wrapper(scenario, entries, out_dir, **kw):
        captured["entries"], captured["scenario"], captured["kw"] = entries, scenario, kw
        return original(scenario, entries, out_dir, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(report, "write_report", wrapper)
    try:
        assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    finally:
        mp.undo()
    assert "field_tests" not in captured["kw"]
    return out, captured["scenario"], captured["entries"]


# ---------------------------------------------------------------- independent expectations
def bridge_yaml():
    return yaml.safe_load(BRIDGE.read_text())


def designated():
    """(member id -> (area m^2, kind), joint ids) of the designated items, near then far plane."""
    b = bridge_yaml()
    off_m, off_j = b["numbering"]["far_member_offset"], b["numbering"]["far_joint_offset"]
    by_id = {str(m["id"]): m for m in b["members"]}
    near = [str(i) for i in b["report"]["members"]]
    members = {}
    for mid in near + [str(int(i) + off_m) for i in near]:
        m = by_id[mid] if mid in by_id else by_id[str(int(mid) - off_m)]
        members[mid] = (U.Quantity(m["area"]).to("m**2").magnitude, m["kind"])
    joints = [str(i) for i in b["report"]["joints"]]
    return members, joints + [str(int(j) + off_j) for j in joints]


def expected_item(r, what, iid, scale):
    """Static primary/opposite, governing dynamic value and impact (%) from the raw envelopes."""
    ids = r.member_ids if what == "member" else r.joint_ids
    i = ids.index(iid)
    smax, smin = r.static[f"{what}_max"][i], r.static[f"{what}_min"][i]
    dmax, dmin = r.dynamic[f"{what}_max"][i], r.dynamic[f"{what}_min"][i]
    pos = dmax / smax - 1 if smax > 1e-6 * max(abs(smax), abs(smin)) else math.nan
    neg = dmin / smin - 1 if smin < -1e-6 * max(abs(smax), abs(smin)) else math.nan
    tension = not math.isnan(pos) and (math.isnan(neg) or pos >= neg)
    primary, other = (smax, smin) if abs(smax) >= abs(smin) else (smin, smax)
    both = smax > 1e-6 * abs(primary) and smin < -1e-6 * abs(primary)
    return {"primary": scale(primary), "opposite": scale(other) if both else None,
            "dynamic": scale(dmax if tension else dmin), "impact": 100 * (pos if tension else neg),
            "sign": "+" if tension else "-"}


def scales(units):
    members, _ = designated()
    stress = {mid: (lambda v, a=a: conv(v / a, "Pa", units["stress"])) for mid, (a, _) in members.items()}
    return stress, (lambda v: conv(v, "m", units["deflection"]))


def speed_heads(entries, unit):
    heads = []
    for e in entries:
        v = conv(e["speed"], "m/s", unit)
        h = f"{float(f'{v:.4g}'):g} {unit}"          # headers give speeds to 4 significant figures
        if h not in heads:
            heads.append(h)
    return heads


def by_case(entries):
    return {(e["ic"], e["label"]): e["result"] for e in entries}


# ---------------------------------------------------------------- parsing
def parse_md_tables(text):
    """{(ic, 'MEMBER'|'NODE'): [dict(header -> cell)]} from tables.md."""
    tables, ic, lines = {}, None, text.splitlines()
    k = 0
    while k < len(lines):
        m = re.match(r"## Initial condition `(.+)`", lines[k])
        if m:
            ic = m.group(1)
        if lines[k].startswith("| MEMBER |") or lines[k].startswith("| NODE |"):
            head = [c.strip() for c in lines[k].strip("|").split("|")]
            assert set(lines[k + 1]) <= set("|-")
            rows, k = [], k + 2
            while k < len(lines) and lines[k].startswith("|"):
                rows.append(dict(zip(head, [c.strip() for c in lines[k].strip("|").split("|")])))
                k += 1
            tables[(ic, head[0])] = rows
            continue
        k += 1
    return tables


def half_ulp(text):
    """Half a unit of the last printed digit: the rounding error the printed number can carry."""
    frac = text.split(".")[1] if "." in text else ""
    return 0.5 * 10.0 ** -len(frac)


def close_printed(text, value):
    return abs(float(text) - value) <= half_ulp(text) * (1 + 1e-9)


def check_md_value(text, value):
    assert text not in ("", "failed"), text
    assert close_printed(text, value), (text, value)
    # printed as R-447 does: 4 significant figures, whole numbers from 100 up
    digits = text.lstrip("-").replace(".", "").lstrip("0")
    assert len(digits) >= 4 or (abs(value) >= 99.5 and "." not in text), (text, value)


def check_static_cell(text, exp):
    m = re.fullmatch(r"(-?[\d.]+)(?:\((-?[\d.]+)\))?", text)
    assert m, text
    check_md_value(m.group(1), exp["primary"])
    if exp["opposite"] is None:
        assert m.group(2) is None, text
    else:
        assert m.group(2) is not None, f"{text}: the '(-x)' form is missing"
        check_md_value(m.group(2), exp["opposite"])


def check_tables(out, entries, units):
    members, joints = designated()
    stress, defl = scales(units)
    results = by_case(entries)
    heads = speed_heads(entries, units["speed"])
    labels = list(dict.fromkeys(e["label"] for e in entries))
    ics = list(dict.fromkeys(e["ic"] for e in entries))
    md = parse_md_tables((out / "tables.md").read_text())
    counts = {"both_signs": 0, "dash": 0, "cells": 0}
    for ic in ics:
        rows = {r["MEMBER"]: r for r in md[(ic, "MEMBER")]}
        nodes = {r["NODE"]: r for r in md[(ic, "NODE")]}
        assert list(rows) == list(members) and list(nodes) == joints
        with open(out / f"table_{ic}.csv", newline="") as f:
            csv_rows = {(r["item"], r["id"]): r for r in csv.DictReader(f)}
        assert set(csv_rows) == {("member", m) for m in members} | {("node", j) for j in joints}
        for what, ids, table, qty, scale_of, col in (
                ("member", list(members), rows, "STRESS", lambda iid: stress[iid], "stress"),
                ("joint", joints, nodes, "DISPL.", lambda iid: defl, "displ")):
            unit = units["stress"] if what == "member" else units["deflection"]
            for iid in ids:
                row, crow = table[iid], csv_rows[("member" if what == "member" else "node", iid)]
                first = results[(ic, labels[0])]
                exp0 = expected_item(first, what, iid, scale_of(iid))
                check_static_cell(row[f"MAX. STATIC {qty} [{unit}]"], exp0)
                counts["both_signs"] += exp0["opposite"] is not None
                assert float(crow[f"max_static_{col} [{unit}]"]) == pytest.approx(exp0["primary"], rel=1e-9)
                if exp0["opposite"] is None:
                    assert crow[f"opposite_static_{col} [{unit}]"] == ""
                else:
                    assert float(crow[f"opposite_static_{col} [{unit}]"]) == pytest.approx(exp0["opposite"], rel=1e-9)
                for h, label in zip(heads, labels):
                    exp = expected_item(results[(ic, label)], what, iid, scale_of(iid))
                    check_md_value(row[f"{h}: DYNAMIC {qty} [{unit}]"], exp["dynamic"])
                    assert float(crow[f"dynamic_{col} @ {h} [{unit}]"]) == pytest.approx(exp["dynamic"], rel=1e-9)
                    assert float(crow[f"impact @ {h} [%]"]) == pytest.approx(exp["impact"], rel=1e-9, abs=1e-9)
                    assert crow[f"governing_sign @ {h}"] == exp["sign"]
                    cell = row[f"{h}: % IMPACT"]
                    if exp["impact"] < 0:
                        assert cell == "—", (ic, iid, h, cell, exp["impact"])
                        counts["dash"] += 1
                    else:
                        check_md_value(cell, exp["impact"])
                    counts["cells"] += 1
    return counts


# ---------------------------------------------------------------- tests
def test_tables_match_case_results(run):
    out, scenario, entries = run
    assert len(entries) == 4 and all("result" in e for e in entries)
    units = scenario.outputs.units
    assert (units["stress"], units["deflection"], units["speed"]) == ("psi", "in", "mph")
    counts = check_tables(out, entries, units)
    # the checks above are not vacuous: test_warren has diagonals with both signs and negative impacts
    assert counts["both_signs"] >= 2 * 2          # members 11 and 26, in both initial-condition tables
    assert counts["dash"] >= 1
    assert counts["cells"] == 2 * 2 * (6 + 2)


def test_governing_sign_of_a_compression_case(run):
    """Diagonal 11/26 (static +4329 / -1287 psi): where the compression impact is larger, the table
    prints the negative dynamic stress, as R-447 Table 3 prints -178 for member 22."""
    out, scenario, entries = run
    found = 0
    for e in entries:
        r = e["result"]
        for mid in ("11", "26"):
            i = r.member_ids.index(mid)
            pos = r.dynamic["member_max"][i] / r.static["member_max"][i] - 1
            neg = r.dynamic["member_min"][i] / r.static["member_min"][i] - 1
            if neg > pos:
                with open(out / f"table_{e['ic']}.csv", newline="") as f:
                    row = next(x for x in csv.DictReader(f) if x["id"] == mid)
                head = speed_heads([e], "mph")[0]
                area = designated()[0][mid][0]
                assert float(row[f"dynamic_stress @ {head} [psi]"]) == pytest.approx(
                    conv(r.dynamic["member_min"][i] / area, "Pa", "psi"), rel=1e-9)
                assert row[f"governing_sign @ {head}"] == "-"
                found += 1
    assert found >= 1


def test_other_units(run, tmp_path):
    """The same cases reported in SI-style units: the tables follow scenario.outputs.units."""
    _, scenario, entries = run
    units = dict(scenario.outputs.units, stress="MPa", deflection="mm", speed="km/h")
    sc = dataclasses.replace(scenario, outputs=dataclasses.replace(scenario.outputs, units=units))
    report.write_report(sc, entries, tmp_path)
    check_tables(tmp_path, entries, units)
    assert "[MPa]" in (tmp_path / "tables.md").read_text() and "psi" not in (tmp_path / "tables.md").read_text()


def arema_percent(span_ft, spacing_ft, reduced=False):
    """AREMA total impact for a truss member, diesel/electric (L >= 80 ft), by hand; `reduced`: 90 %
    of the vertical effect (ballasted deck)."""
    assert span_ft >= 80
    return (0.9 if reduced else 1.0) * (16 + 600 / (span_ft - 30)) + 100 / spacing_ft


def hand_limit(reduced=False):
    b = bridge_yaml()
    xs = [U.Quantity(j["x"]).to("ft").magnitude for j in b["joints"] if j["id"] in b["deck_joints"]]
    return arema_percent(max(xs) - min(xs), U.Quantity(b["plane_spacing"]).to("ft").magnitude, reduced)


def table7_cells(out):
    """{kind name (upper case): [cells]} of table7.md."""
    rows = {}
    for line in (out / "table7.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| ") and cells[0] not in ("MEMBER",) and not set(line) <= set("|-"):
            rows[cells[0]] = cells
    return rows


def test_table7(run):
    out, scenario, entries = run
    members, _ = designated()
    assert scenario.bridge.deck == "ballasted" and scenario.damping.model == "none"
    assert scenario.bridge.test_max_impact == FIELD                   # read from the bridge file
    # R-447 5.2: undamped results are compared with the full AREMA values, even for a ballasted deck
    limit = hand_limit(reduced=False)
    kinds = {}
    for e in entries:
        r = e["result"]
        for mid, (_, kind) in members.items():
            i = r.member_ids.index(mid)
            pos = r.dynamic["member_max"][i] / r.static["member_max"][i] - 1 if r.static["member_max"][i] > 0 else -np.inf
            neg = r.dynamic["member_min"][i] / r.static["member_min"][i] - 1 if r.static["member_min"][i] < 0 else -np.inf
            kinds.setdefault(kind, []).append(100 * max(pos, neg))
    with open(out / "table7.csv", newline="") as f:
        rows = {r["kind"]: r for r in csv.DictReader(f)}
    assert list(rows) == ["bottom_chord", "top_chord", "diagonal"]     # R-447 order
    md = (out / "table7.md").read_text()
    for kind, values in kinds.items():
        assert float(rows[kind]["max_analytical_impact [%]"]) == pytest.approx(max(values), rel=1e-9)
        assert float(rows[kind]["arema_limit [%]"]) == pytest.approx(limit, rel=1e-9)
        name = report.KIND_NAMES[kind].upper()
        line = next(l for l in md.splitlines() if l.startswith(f"| {name} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        check_md_value(cells[1], max(values))
        assert cells[2] == f"{limit:.1f}"
        assert cells[3] == ("13.8" if kind in FIELD else "—")            # as the bridge file gives it
    assert float(rows["bottom_chord"]["test_max_impact [%]"]) == 13.8 and rows["diagonal"]["test_max_impact [%]"] == ""
    assert rows["top_chord"]["test_max_impact [%]"] == ""
    # the CLI's impact.csv uses the same limits (every member of this truss is a span member)
    with open(out / "impact.csv", newline="") as f:
        lims = [r["arema_limit [%]"] for r in csv.DictReader(f) if r["item"] == "member"]
    assert len(lims) == 4 * 30
    assert all(close_printed(v, limit) for v in lims), (set(lims), limit)


def test_table7_ballast_reduction_only_with_damping(run, tmp_path):
    """The same cases as if the analysis modelled damping: the ballasted deck's 90 % vertical effect,
    in the report and in arema.scenario_limits (the limits the CLI writes to impact.csv)."""
    _, scenario, entries = run
    damped = dataclasses.replace(scenario, damping=dataclasses.replace(scenario.damping, model="proportional", ratio=0.02))
    report.write_report(damped, entries, tmp_path)
    limit = hand_limit(reduced=True)
    assert limit < hand_limit() - 2.4                                 # 10 % of 16 + 600/70
    with open(tmp_path / "table7.csv", newline="") as f:
        for r in csv.DictReader(f):
            assert float(r["arema_limit [%]"]) == pytest.approx(limit, rel=1e-9), r
    assert {c[2] for c in table7_cells(tmp_path).values()} == {f"{limit:.1f}"}
    model = BridgeModel(scenario.bridge)
    assert np.allclose(100 * arema.scenario_limits(model, damped), limit, rtol=1e-12)
    assert np.allclose(100 * arema.scenario_limits(model, scenario), hand_limit(), rtol=1e-12)


def test_field_tests_argument_overrides_bridge_file(run, tmp_path):
    _, scenario, entries = run
    report.write_report(scenario, entries, tmp_path, field_tests={"diagonal": 21.5})
    cells = table7_cells(tmp_path)
    assert [cells[report.KIND_NAMES[k].upper()][3] for k in ("bottom_chord", "top_chord", "diagonal")] == ["—", "—", "21.5"]
    with open(tmp_path / "table7.csv", newline="") as f:
        rows = {r["kind"]: r for r in csv.DictReader(f)}
    assert rows["bottom_chord"]["test_max_impact [%]"] == "" and float(rows["diagonal"]["test_max_impact [%]"]) == 21.5


@pytest.mark.parametrize("value, problem", [({"hangers": 14.9}, "unknown member kind"),
                                            ({"bottom_chord": "lots"}, "expected a number")])
def test_bad_test_max_impact_in_bridge_file(tmp_path, capsys, value, problem):
    path, bridge = scenario_with_bridge(tmp_path, lambda b: b["report"].update(test_max_impact=value))
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    kind = next(iter(value))
    assert err.startswith(f"error: {bridge}: report.test_max_impact.{kind}: {problem}") and "\n" not in err, err
    assert not (tmp_path / "out" / "table7.csv").exists()


def test_plots(run):
    out, _, entries = run
    from matplotlib.image import imread
    plots = out / "plots"
    names = {p.name for p in plots.glob("*.png")}
    for kind in ("bottom_chord", "top_chord", "diagonal"):
        assert f"impact_{kind}.png" in names
    assert "impact_nodes.png" in names
    # default history plots: the designated member and node with the largest impact, at that case
    best = {}
    for e in entries:
        r = e["result"]
        for what, ids in (("member", designated()[0]), ("joint", designated()[1])):
            all_ids = r.member_ids if what == "member" else r.joint_ids
            for iid in ids:
                g = r.impact[f"{what}_gov"][all_ids.index(iid)]
                if np.isfinite(g) and (what not in best or g > best[what][0]):
                    best[what] = (g, iid, e["label"].replace(" ", "_") + "_" + e["ic"])
    assert f"history_member_{best['member'][1]}_{best['member'][2]}.png" in names
    assert f"history_node_{best['joint'][1]}_{best['joint'][2]}.png" in names
    assert len(names) == 6
    for name in names:
        p = plots / name
        assert p.stat().st_size > 15_000, name
        img = imread(p)
        assert img.shape == (500, 800, 4), (name, img.shape)
        ink = np.any(img[:, :, :3] < 0.9, axis=2).mean()       # share of non-white pixels
        assert 0.02 < ink < 0.5, (name, ink)


def test_history_plot_of_a_named_member(run, tmp_path):
    out, scenario, entries = run
    for f in out.glob("history_*.npz"):
        (tmp_path / f.name).write_bytes(f.read_bytes())
    paths = report.write_report(scenario, entries, tmp_path, history_member="5", history_node="3")
    hist = sorted(p.name for p in paths if p.name.startswith("history_"))
    assert len(hist) == 2 and hist[0].startswith("history_member_5_") and hist[1].startswith("history_node_3_")
    with pytest.raises(InputError, match="no member '99'"):
        report.write_report(scenario, entries, tmp_path, history_member="99")


def test_bad_field_test_kind(run, tmp_path):
    _, scenario, entries = run
    with pytest.raises(InputError, match=r"report\.test_max_impact\.hangers: unknown member kind"):
        report.write_report(scenario, entries, tmp_path, field_tests={"hangers": 14.9})


def test_failed_case_is_shown(run, tmp_path):
    _, scenario, entries = run
    broken = [dict(e) for e in entries]
    del broken[1]["result"]
    broken[1]["error"] = "SimulationError: solver diverged at step 12"
    report.write_report(scenario, broken, tmp_path)
    text = (tmp_path / "tables.md").read_text()
    assert f"- {broken[1]['label']} / {broken[1]['ic']}: SimulationError: solver diverged at step 12" in text
    rows = parse_md_tables(text)[(broken[1]["ic"], "MEMBER")]
    head = speed_heads(entries, "mph")[[e["label"] for e in entries].index(broken[1]["label"]) % 2]
    assert all(r[f"{head}: % IMPACT"] == "failed" for r in rows)


def test_table7_csv_prints_speeds_in_the_scenarios_unit_rounded(tmp_path, capsys):
    """A speed range in mph (50 mph = 22.352 m/s, back to 50.00000000000001 mph by a float round
    trip) is printed as the scenario states it in table7.csv's speed column, and in full (SI, repr)
    in its machine column."""
    from test_bad_input import make_tree

    def ranged(d):
        d["speeds"] = {"from": "30 mph", "to": "50 mph", "step": "10 mph", "unit": "mph"}
        d.setdefault("outputs", {})["units"] = {"speed": "mph"}
    path = make_tree(tmp_path, scenario=ranged)["scenarios"]
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]) == 0
    with open(tmp_path / "out" / "table7.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and {r["speed [mph]"] for r in rows} <= {"30", "40", "50"}, rows
    for r in rows:
        assert float(r["speed_si [m/s]"]) == pytest.approx(float(r["speed [mph]"]) * 0.44704, rel=1e-12)
