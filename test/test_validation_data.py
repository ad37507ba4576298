"""The R-447 numbers transcribed in scripts/validation_report.py, checked against the report's text.

The report's text file is read independently here (its own small parser, not the script's). CI gets
a copy of shared/ beside the clone, at ../shared relative to the repository root.
"""
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SEED = ROOT.parent / "shared" / "seed" / "000_0f1da2c6eeb09b66.txt"


def _script():
    spec = importlib.util.spec_from_file_location("validation_report", ROOT / "scripts" / "validation_report.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


V = _script()


@pytest.fixture(scope="module")
def seed_lines():
    if not SEED.is_file():
        pytest.skip(f"R-447 text not found at {SEED} (CI copies shared/ beside the clone)")
    return SEED.read_text().splitlines()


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


@pytest.mark.parametrize("table, what, iid", [(n, what, str(r[0])) for n in (3, 4, 5, 6)
                                                for what in ("members", "nodes") for r in V.TABLES[n][what]])
def test_table_rows_match_the_text(seed_lines, table, what, iid):
    """Every transcribed row of Tables 3-6: static range and the five dynamic / impact cells."""
    text = _table_rows(seed_lines, table)[(what, iid)]
    t = V.TABLES[table]
    row = next(r for r in t[what] if str(r[0]) == iid)
    assert row[1] == text[0]
    assert row[2] == text[1]
    assert [(float(d), None if p is None else float(p)) for d, p in row[3]] == text[2]


def test_reversal_and_dash_cells_are_read(seed_lines):
    # "3970(-166)" is a static range of both signs; "--" in Table 6 is a negative impact
    t3 = _table_rows(seed_lines, 3)
    assert t3[("members", "22")][:2] == (3970.0, -166.0)
    t6 = _table_rows(seed_lines, 6)
    assert t6[("members", "21")][2][4] == (2560.0, None)
    assert V.report_rows("devils_river", "bounce_roll", "members")["21"][2][4] == (2560, None)


def test_every_row_count_matches(seed_lines):
    for n in (3, 4, 5, 6):
        text = _table_rows(seed_lines, n)
        for what in ("members", "nodes"):
            ids = sorted(int(i) for w, i in text if w == what)
            assert sorted(r[0] for r in V.TABLES[n][what]) == ids


def test_table7_matches_the_text(seed_lines):
    start = next(i for i, l in enumerate(seed_lines) if l.startswith("Table 7."))
    names = {"BOTTOM CHORD": "bottom_chord", "TOP CHORD": "top_chord", "HANGERS": "hanger", "DIAGONALS": "diagonal",
             "END POSTS": "end_post"}
    bridge, got = None, {}
    for line in seed_lines[start:start + 20]:
        if line.startswith("PRIEST RIVER"):
            bridge = "priest_river"
        elif line.startswith("DEVIL'S RIVER"):
            bridge = "devils_river"
        f = [x.strip() for x in line.split("\t")]
        if f[0] in names:
            got[(bridge, names[f[0]])] = tuple(float(x) for x in f[1:4])
    assert len(got) == 10
    for (b, k), v in got.items():
        assert V.TABLE7[b][k] == v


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


def test_member_ranges_match_section_5_1_1(seed_lines):
    text = _ranges(seed_lines, "5.1.1 Impact in Terms of Member Stresses", "5.1.2 Impacts")
    want = [V.RANGES[(b, ic)][k] for b in ("priest_river", "devils_river") for ic in ("none", "bounce_roll")
            for k in ("bottom_chord", "top_chord", "hanger", "diagonal", "end_post")]
    assert text == want


def test_node_ranges_match_section_5_1_2(seed_lines):
    text = _ranges(seed_lines, "5.1.2 Impacts", "5.2 Comparison")
    want = [V.NODE_RANGES[(b, ic)][g] for b, groups in (("priest_river", ("2", "4")), ("devils_river", ("2", "3", "5")))
            for g in groups for ic in ("none", "bounce_roll")]
    assert text == want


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
