"""R-447's numbers in config/r447/report_data.yaml (the one transcription the validation report, the
calibration and the tests read).

* One test checks the data file against the report's text, read independently here (its own
  small parser). The text is in the repository (config/r447/report_text.txt, a copy of the seed
  shared/seed/000_0f1da2c6eeb09b66.txt), so a bare clone runs it too; where the seed is beside the
  clone as well, the test also checks that the two are the same bytes.
* Every other test uses the data file alone: its layout (table, row, column), the report's own
  arithmetic that the file must reproduce (Table 1's length, Table 7 against Tables 3-6, the
  no-initial-condition tables equal for both trusses), and the script's recomputation of §5.1.
"""
import importlib.util
import math
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
# The report's text, kept in the repository; the seed it was copied from, where it is at hand: in
# shared/ beside the clone (CI), or beside the worktrees' folder (../../shared).
REPORT_TEXT = ROOT / "config" / "r447" / "report_text.txt"
TEXT = Path("shared") / "seed" / "000_0f1da2c6eeb09b66.txt"
SEED = next((p for p in (ROOT.parent / TEXT, ROOT.parent.parent / TEXT) if p.is_file()), None)
DATA = ROOT / "config" / "r447" / "report_data.yaml"


def _script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


V = _script("validation_report")
RAW = yaml.safe_load(DATA.read_text())


# ----------------------------------------------------------------------------- the report's text
def _table_rows(lines, n):
    """{(what, id): (static, opposite, [(dynamic, impact or None)])} of Table n (3-6), from the tab-separated rows."""
    start = next(i for i, l in enumerate(lines) if l.startswith(f"Table {n}. Analytical"))
    out, what = {}, None
    for line in lines[start + 1:]:
        if line.startswith("NOTE (a)"):
            break
        f = [x.strip() for x in line.split("\t")]
        if f[0].startswith("MEMBER"):
            what = "members"
        elif f[0].startswith("NODE"):
            what = "nodes"
        if len(f) == 12 and f[0].isdigit():
            m = re.fullmatch(r"(-?[\d.]+)(?:\((-?[\d.]+)\))?", f[1])
            cells = [(float(f[2 + 2 * k]), None if f[3 + 2 * k].startswith("--") else float(f[3 + 2 * k]))
                     for k in range(5)]
            out[(what, f[0])] = (float(m.group(1)), float(m.group(2)) if m.group(2) else None, cells)
    return out


def _table7(lines):
    start = next(i for i, l in enumerate(lines) if l.startswith("Table 7."))
    names = {"BOTTOM CHORD": "bottom_chord", "TOP CHORD": "top_chord", "HANGERS": "hanger", "DIAGONALS": "diagonal",
             "END POSTS": "end_post"}
    bridge, got = None, {}
    for line in lines[start:start + 20]:
        if line.startswith("PRIEST RIVER"):
            bridge = "priest_river"
        elif line.startswith("DEVIL'S RIVER"):
            bridge = "devils_river"
        f = [x.strip() for x in line.split("\t")]
        if f[0] in names:
            got[(bridge, names[f[0]])] = tuple(float(x) for x in f[1:4])
    return got


_RANGE = re.compile(r"Minimum impact of ([\d.]+)% at ([\d ]+?(?: and [\d]+)?) mph to maximum impact of ([\d.]+)% at "
                    r"(\d+) mph, with a median(?: \(average\))? value of ([\d.]+)%")


def _ranges(lines, first, last):
    a = next(i for i, l in enumerate(lines) if l.startswith(first))
    b = next(i for i, l in enumerate(lines) if l.startswith(last) and i > a)
    out = []
    for line in lines[a:b]:
        m = _RANGE.search(line)
        if m:
            lo_at = [int(x) for x in re.findall(r"\d+", m.group(2))]
            out.append(((float(m.group(1)), lo_at), (float(m.group(3)), [int(m.group(4))]), float(m.group(5))))
    return out


def _train_tables(lines):
    """Table 1 (loads, spacings, total length) and Table 2 (its three consists and totals), as printed."""
    a = next(i for i, l in enumerate(lines) if l.startswith("Table 1. Test Train"))
    t1 = lines[a:a + 9]
    loads = [float(x) for x in re.findall(r"\d+\.\d", next(l for l in t1 if "○" in l))]
    spacings = re.findall(r"\d+'-\d+", next(l for l in t1 if l.startswith("9'-0")))
    total = re.search(r"TOTAL TRAIN LENGTH (\d+'-\d+)", "\n".join(t1)).group(1)
    b = next(i for i, l in enumerate(lines) if l.startswith("Table 2. Test Train"))
    t2 = lines[b:b + 22]
    rows = [[x.strip() for x in l.split("\t")] for l in t2]
    consists = []
    for k, r in enumerate(rows):
        if r and re.fullmatch(r"\d+\.\d", r[0]):
            vehicles = [x for x in rows[k - 2] + rows[k - 1] if x and "SPAN" not in x]
            title = next(x for x in rows[k - 2] if "SPAN" in x)
            consists.append((title, sorted(vehicles), [float(x) for x in r], rows[k + 1]))
    text = "\n".join(t2)
    weight = float(re.search(r"Total Train Weight: ([\d.]+) Kips", text).group(1))
    length = tuple(int(x) for x in re.search(r"Total Train Length: (\d+) Feet, (\d+) Inches", text).groups())
    return loads, spacings, total, consists, weight, length


def test_data_file_matches_the_report_text():
    """Every value of the data file against the report's text (the only test that needs it)."""
    if SEED is not None:              # the repository's copy is the seed, byte for byte
        assert REPORT_TEXT.read_bytes() == SEED.read_bytes(), f"{REPORT_TEXT} differs from {SEED}"
    lines = REPORT_TEXT.read_text().splitlines()
    text = "\n".join(lines)
    # Tables 3-6: every row, static range and the five dynamic / impact cells, and no row more or less
    for n in (3, 4, 5, 6):
        rows = _table_rows(lines, n)
        t = V.TABLES[n]
        for what in ("members", "nodes"):
            assert sorted(r[0] for r in t[what]) == sorted(int(i) for w, i in rows if w == what)
            for row in t[what]:
                st, opp, cells = rows[(what, str(row[0]))]
                assert row[1] == st and row[2] == opp, (n, what, row[0])
                assert [(float(d), None if p is None else float(p)) for d, p in row[3]] == cells, (n, what, row[0])
    # "3970(-166)" is a static range of both signs; "--" in Table 6 is a negative impact
    assert _table_rows(lines, 3)[("members", "22")][:2] == (3970.0, -166.0)
    assert _table_rows(lines, 6)[("members", "21")][2][4] == (2560.0, None)
    # Table 7
    got = _table7(lines)
    assert len(got) == 10
    for (b, k), v in got.items():
        assert V.TABLE7[b][k] == v
    # §5.1.1 and §5.1.2 ranges, in the text's order
    want = [V.RANGES[(b, ic)][k] for b in V.BRIDGES for ic in V.ICS for k in V.KINDS]
    assert _ranges(lines, "5.1.1 Impact in Terms of Member Stresses", "5.1.2 Impacts") == want
    want = [V.NODE_RANGES[(b, ic)][g] for b, groups in (("priest_river", ("2", "4")), ("devils_river", ("2", "3", "5")))
            for g in groups for ic in V.ICS]
    assert _ranges(lines, "5.1.2 Impacts", "5.2 Comparison") == want
    # Tables 1 and 2
    loads, spacings, total, consists, weight, length = _train_tables(lines)
    t1 = RAW["table_1"]
    assert (t1["axle_loads_kip"], t1["axle_spacings"], t1["total_length"]) == (loads, spacings, total)
    t2 = RAW["table_2"]
    assert [c[0] for c in consists] == ["300' SPAN-RUNS 53 TO 86 INCLUSIVE", "300' SPAN-RUNS 88 TO 97 INCLUSIVE",
                                        "400' SPAN-ALL RUNS"]
    for key, (_, vehicles, row_loads, row_spacings) in zip(("300 ft span, runs 53 to 86", "300 ft span, runs 88 to 97",
                                                            "400 ft span, all runs"), consists):
        assert sorted(t2[key]["vehicles"]) == vehicles
        assert t2[key]["axle_loads_kip"] == row_loads and t2[key]["spacings"] == row_spacings
    assert t2["total_weight_kip"] == weight and (t2["total_length"]["ft"], t2["total_length"]["in"]) == length
    # conclusion 1's words, §5's model, §4.1's geometry and §5.2's percentages
    for (b, ic), (_, words) in V.CONCLUSION1.items():
        assert words in text, (b, ic)
    s5 = RAW["section_5"]
    assert (f"moving at speeds between {s5['speeds_mph'][0]}mph and {s5['speeds_mph'][-1]} mph") in text
    assert (f"{s5['suspension_stiffness_lbf_per_in']['locomotive']} lbs. per in. for locomotives, and "
            f"{s5['suspension_stiffness_lbf_per_in']['car']} lbs. per in. for cars") in text
    assert s5["initial_conditions"] == {"bounce_in": 0.5, "roll_rad": 0.04}
    assert "Initial bounce and roll conditions were assumed to be 1/2 in. and 0.04 radians" in text
    assert "two locomotives and two cars, and that for the 300ft. Devil's River Bridge span, two locomotives and four cars" in text
    s41 = RAW["section_4_1"]
    assert "composed of eight, 25 ft. panels. The trusses are spaced 19 ft., 4 in. on centers" in text
    assert s41["priest_river"]["truss_spacing"] == "19 ft, 4 in" and s41["priest_river"]["panels"] == 8
    assert "The trusses are spaced 22 ft. on centers" in text and "spaced 7 ft. center-to-center" in text
    for b, sec in (("priest_river", "5.2.1 Priest River Bridge"), ("devils_river", "5.2.2 Devil's River Bridge")):
        i = next(k for k, l in enumerate(lines) if l.startswith(sec))
        para = "\n".join(lines[i:i + 8])
        d = RAW["section_5_2"][b]
        assert f"only {d['model_of_limit']}% (or lower)" in para
        for v in d["test_of_model"].values():
            assert f"test value was {v}% of the model result" in para
        assert f"difference was {d['differences']['diagonal']}%" in para
    assert "these differences were 75%, 65% and 4% for the top chord, hangers and end posts" in text
    assert [RAW["section_5_2"]["priest_river"]["differences"][k] for k in ("top_chord", "hanger", "end_post")] == [75, 65, 4]
    assert "except in the cases of the bottom chord of the Priest River Bridge and the hangers of the Devil's River" in text


# ----------------------------------------------------------------------------- the data file alone
def test_every_value_has_its_table_row_and_column():
    for n in (3, 4, 5, 6):
        t = RAW[f"table_{n}"]
        assert t["title"].startswith(f"Table {n}. Analytical")
        assert t["bridge"] in V.BRIDGES and t["initial_conditions"] in V.ICS
        for what in ("members", "nodes"):
            for iid, row in t[what].items():
                assert set(row) == {"static", *V.SPEEDS}, (n, iid)
                assert len(row["static"]) == 2 and all(len(row[s]) == 2 for s in V.SPEEDS)
    assert {(t["bridge"], t["ic"]) for t in V.TABLES.values()} == {(b, ic) for b in V.BRIDGES for ic in V.ICS}
    assert set(RAW["table_7"]["priest_river"]) == set(V.KINDS) == set(RAW["table_7"]["devils_river"])
    # the designated items: both trusses of every kind, and the node groups
    for b in V.BRIDGES:
        n = V.TABLE_OF[(b, "none")]
        members = {r[0] for r in V.TABLES[n]["members"]}
        assert members == {i for ids in V.REPORT_MEMBERS[b].values() for i in ids}
        assert {i for g in V.NODE_GROUPS[b].values() for i in g} <= {r[0] for r in V.TABLES[n]["nodes"]}


def test_table1_adds_up_to_its_printed_length():
    t1 = RAW["table_1"]
    inches = sum(int(ft) * 12 + int(inch) for ft, inch in (s.split("'-") for s in t1["axle_spacings"]))
    ft, inch = (int(x) for x in t1["total_length"].split("'-"))
    assert inches == ft * 12 + inch == 305 * 12 + 6
    assert len(t1["axle_spacings"]) == len(t1["axle_loads_kip"]) + 3 == 23     # 24 axles: the caboose's loads are not printed


def test_no_initial_condition_tables_equal_for_both_trusses():
    """Track on the centreline: without initial conditions the far truss repeats the near one, in the
    report (Tables 3 and 5) as in the model — except Table 5's member 48 at 30 mph (−4151 for 11's
    −4157, the one misread digit, docs/validation.md)."""
    for n, b in ((3, "priest_river"), (5, "devils_river")):
        rows = {r[0]: r for r in V.TABLES[n]["members"]}
        for kind, (near, far) in V.REPORT_MEMBERS[b].items():
            a, c = rows[near], rows[far]
            assert a[1:3] == c[1:3]
            diff = [s for s, x, y in zip(V.SPEEDS, a[3], c[3]) if x != y]
            assert diff == ([30] if (n, far) == (5, 48) else []), (n, near, far)
        nodes = {r[0]: r for r in V.TABLES[n]["nodes"]}
        off = V.FAR_JOINT_OFFSET[b]
        for j in nodes:
            if j < off:
                assert nodes[j][1:] == nodes[j + off][1:]


def test_table7_maxima_are_those_of_tables_3_to_6():
    for b in V.BRIDGES:
        for kind, (best, _, _) in V.TABLE7[b].items():
            vals = [v for ic in V.ICS for row in V.report_impacts(b, ic, "members", V.REPORT_MEMBERS[b][kind])
                    for v in row if v is not None]
            assert V.close_as_printed(best, max(vals)), (b, kind)


def test_scripts_read_the_data_file():
    cal = _script("calibrate_r447")
    members, nodes = (RAW["table_3"]["members"], RAW["table_3"]["nodes"])
    assert cal.PRIEST["stress"] == {m: members[m]["static"][0] for m in cal.PRIEST["kinds"]}
    assert cal.PRIEST["reversal"] == {"22": members["22"]["static"][1]}
    assert cal.PRIEST["deflection"] == {j: nodes[j]["static"][0] for j in ("2", "4", "6")}
    assert cal.TABLE7["Devil's River"]["hanger"] == RAW["table_7"]["devils_river"]["hanger"]["area"] == 42.8
    assert V.TABLES[4]["members"][2] == (15, 4196, None, [(4554, 8.531), (4699, 11.99), (4450, 6.068), (4640, 10.58),
                                                          (4048, None)])


def test_ranges_are_recomputed_as_the_text_computes_them():
    # §5.1.1 A2 bottom chord: min 3.53 % at 70 mph (member 3), max 12.14 % at 30 mph, "median" 6.56 % =
    # the mean of both trusses' ten values (the median of them is 5.89; the mean of the per-speed maxima 7.72)
    r = V.series_range([list(x) for x in zip(*V.report_impacts("priest_river", "bounce_roll", "members", [3, 36]))],
                       V.SPEEDS)
    assert r["min_at"] == [70] and r["max_at"] == [30]
    assert r["min"] == pytest.approx(3.524) and r["max"] == pytest.approx(12.14)
    assert r["mean"] == pytest.approx(6.5631, abs=1e-4)
    assert r["median"] == pytest.approx((5.856 + 5.913) / 2)
    # node 2 of Priest River groups the symmetric node 6: the text's minimum 1.12 % at 30 mph is node 6's
    g = V.series_range([list(x) for x in zip(*V.report_impacts("priest_river", "none", "nodes", [2, 6, 20, 24]))], V.SPEEDS)
    assert g["min"] == pytest.approx(1.124) and g["min_at"] == [30] and g["mean"] == pytest.approx(2.4838, abs=1e-4)


def test_inconsistent_cells_are_those_whose_values_disagree():
    bad = V.inconsistent_cells()
    # Table 5, node 8, 70 mph: 0.7386 / 0.7367 - 1 = 0.258 %, printed 2.487
    assert bad[(5, "nodes", "8", 70)] == (2.487, pytest.approx((0.7386 / 0.7367 - 1) * 100))
    # Table 3, member 22, 30 mph: -178 / -166 - 1 = 7.23 %, printed 7.269: within the rounding of -178
    assert (3, "members", "22", 30) not in bad
    # and a correct "---": Table 4, member 15, 70 mph, 4048 < 4196
    assert (4, "members", "15", 70) not in bad


def test_the_text_compares_the_diagonals_on_the_tension_side():
    """§5.2.1's 68 % and 171 % follow from the Priest River diagonal's largest tension-side impact
    (member 55, 70 mph, 16.80 %), not from Table 7's 20.25 % (a compression-side value)."""
    best = V.tension_side_max("priest_river", "diagonal")
    assert best == (16.8, 55, 70)
    area, test = V.TABLE7["priest_river"]["diagonal"][1:]
    assert round(best[0] / area * 100) == RAW["section_5_2"]["priest_river"]["model_of_limit"] == 68
    assert round((best[0] - test) / test * 100) == RAW["section_5_2"]["priest_river"]["differences"]["diagonal"] == 171
    # Devil's River's 81 % and 108 % are its Table 7 diagonal value, a tension one already
    dbest = V.tension_side_max("devils_river", "diagonal")
    area, test = V.TABLE7["devils_river"]["diagonal"][1:]
    assert dbest[0] == V.TABLE7["devils_river"]["diagonal"][0]
    assert round(dbest[0] / area * 100) == 81 and round((dbest[0] - test) / test * 100) == 108
    assert math.isclose(RAW["section_5_2"]["devils_river"]["model_of_limit"], 81)
