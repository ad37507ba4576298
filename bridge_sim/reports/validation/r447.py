"""R-447's numbers, read from config/r447/report_data.yaml (the one transcription of the report),
and the report's tables indexed the way the validation report compares them.

test/test_validation_data.py checks the data file against the report's text. The designated
members and node groups below are the report's (Figures 1 and 2 are not legible; kinds from
§5.1.1 and Table 7, see the bridge notes).
"""
from functools import lru_cache

import yaml

from ...report import KIND_NAMES  # noqa: F401  (re-exported: the kinds' names in the report's words)
from . import paths

DATA = paths.REPORT_DATA
BRIDGES = ("priest_river", "devils_river")
ICS = ("none", "bounce_roll")
KINDS = ("bottom_chord", "top_chord", "hanger", "diagonal", "end_post")
BRIDGE_NAMES = {"priest_river": "Priest River", "devils_river": "Devil's River"}


@lru_cache(maxsize=None)
def raw():
    """The data file as read."""
    return yaml.safe_load(DATA.read_text())


def speeds():
    return tuple(raw()["section_5"]["speeds_mph"])


def tables():
    """Tables 3-6: {n: {"bridge", "ic", "members": [(id, static, opposite, [(dynamic, impact|None)])],
    "nodes": [...]}}, rows in the report's order."""
    out = {}
    for n in (3, 4, 5, 6):
        t = raw()[f"table_{n}"]
        out[n] = {"bridge": t["bridge"], "ic": t["initial_conditions"]}
        for what in ("members", "nodes"):
            out[n][what] = [(int(i), r["static"][0], r["static"][1], [tuple(r[s]) for s in speeds()])
                            for i, r in t[what].items()]
    return out


def table7():
    """{bridge: {kind: (max analytical %, AREA %, max test %)}}."""
    return {b: {k: (r["max_analytical"], r["area"], r["max_test"]) for k, r in rows.items()}
            for b, rows in raw()["table_7"].items() if b in BRIDGES}


def _ranges(section):
    return {(b, ic): {str(k) if section == "section_5_1_2" else k:
                      ((r["min"][0], list(r["min"][1])), (r["max"][0], list(r["max"][1])), r["median"])
                      for k, r in rows.items()}
            for b, by_ic in raw()[section].items() for ic, rows in by_ic.items()}


def ranges():
    """§5.1.1: {(bridge, ic): {kind: ((min, [speeds]), (max, [speeds]), median)}}."""
    return _ranges("section_5_1_1")


def node_ranges():
    """§5.1.2: {(bridge, ic): {node group: ((min, [speeds]), (max, [speeds]), median)}}."""
    return _ranges("section_5_1_2")


def conclusion1():
    """{(bridge, ic): ({kind: [speeds]}, words)}."""
    return {(b, ic): (dict(c["speeds"]), c["text"]) for b, by_ic in raw()["conclusion_1"].items()
            for ic, c in by_ic.items()}


def sec52():
    return raw()["section_5_2"]


def conclusion3_exceptions():
    return {(b, k) for b, kinds in raw()["conclusion_3"]["exceptions"].items() for k in kinds}


def statics(bridge):
    """Tables 3 and 5 (static column, near truss, designated items): ({member: (max, opposite|None)},
    {node: deflection in})."""
    n = 3 if bridge == "priest_river" else 5
    t = raw()[f"table_{n}"]
    return ({str(i): tuple(r["static"]) for i, r in t["members"].items()},
            {str(i): r["static"][0] for i, r in t["nodes"].items()})


SPEEDS = speeds()            # mph, Tables 3-6
# Tables 3-6: rows (id, MAX. STATIC, the opposite static extreme printed in parentheses or None,
# [(DYNAMIC, % IMPACT) per speed]); % IMPACT None where the report prints '---' (dynamic below static).
# Stresses in psi (tension +), deflections in inches (down +). "3970(-166)" -> 3970, -166.
TABLES = tables()
TABLE_OF = {(t["bridge"], t["ic"]): n for n, t in TABLES.items()}
# Table 7: kind -> (maximum analytical impact %, total A.R.E.A. impact %, maximum test impact %).
TABLE7 = table7()
# §5.1.1 (members) and §5.1.2 (nodes): (minimum %, [its speeds]), (maximum %, [its speeds]), "median" %,
# as printed (the "median" is the mean of the values, see docs/validation.md).
RANGES = ranges()
NODE_RANGES = node_ranges()
# Where conclusion 1 puts the maximum impact of each kind (speeds, mph), with its words.
CONCLUSION1 = conclusion1()
# §5.2.1 / §5.2.2: the largest model impact as a share of the AREA limit (%); test values above the
# model (test as % of model); "differences" between model and test (%, read as (model - test) / test).
SEC52 = sec52()
# Conclusion 3: kinds whose test maximum exceeds the model's with-initial-condition maximum; the
# test maxima are otherwise "intermediate between the model's without- and with-initial-conditions".
CONCLUSION3_EXCEPTIONS = conclusion3_exceptions()
# §4.3: the measured hanger stresses (with their bending) above the calculated ones, % (low, high).
HANGERS_MEASURED = tuple(raw()["section_4_3"]["hangers_measured_above_calculated_pct"])

# The designated members with their far-truss counterparts (+33 and +37 in the tables).
REPORT_MEMBERS = {
    "priest_river": {"bottom_chord": (3, 36), "top_chord": (11, 44), "hanger": (15, 48), "diagonal": (22, 55),
                     "end_post": (29, 62)},
    "devils_river": {"bottom_chord": (5, 42), "top_chord": (14, 51), "hanger": (21, 58), "diagonal": (30, 67),
                     "end_post": (11, 48)},
}
# §5.1: "the impact extremums were picked up, for a particular node, from all of the nodal impact
# results at the nodes which were symmetrically located with respect to the center line": node k
# and its mirror, in both trusses (+18 and +20).
FAR_JOINT_OFFSET = {"priest_river": 18, "devils_river": 20}
FAR_MEMBER_OFFSET = {"priest_river": 33, "devils_river": 37}
NODE_GROUPS = {
    "priest_river": {"2": (2, 6, 20, 24), "4": (4, 22)},
    "devils_river": {"2": (2, 8, 22, 28), "3": (3, 7, 23, 27), "5": (5, 25)},
}


def report_rows(bridge, ic, what):
    """{id: (static, opposite, [(dynamic, impact|None)])} of Table 3/4/5/6 ('members' or 'nodes')."""
    t = TABLES[TABLE_OF[(bridge, ic)]]
    return {str(r[0]): (r[1], r[2], r[3]) for r in t[what]}


def report_impacts(bridge, ic, what, ids):
    """[[impact or None per speed] per id]."""
    rows = report_rows(bridge, ic, what)
    return [[c[1] for c in rows[str(i)][2]] for i in ids]


def by_speed(impacts):
    """[[value per id] per speed] from [[value per speed] per id]."""
    return [list(x) for x in zip(*impacts)]


def rep_kind_vals(b, ic, kind):
    """The report's impacts of a kind's designated members, [[per member] per speed]."""
    return by_speed(report_impacts(b, ic, "members", REPORT_MEMBERS[b][kind]))


def rep_node_vals(b, ic, g):
    return by_speed(report_impacts(b, ic, "nodes", NODE_GROUPS[b][g]))


def rep_max(b, ic, kind):
    """The report's largest impact of a kind in one table."""
    return max(v for vals in rep_kind_vals(b, ic, kind) for v in vals if v is not None)


def reversal_governs(static, dynamic):
    """The governing dynamic value has the sign opposite to the larger static extreme."""
    return (dynamic > 0) != (static > 0)


def rep_main_max(b, ic, kind):
    """The report's largest main-sign (tension for a diagonal) impact of a kind in one table."""
    rows = report_rows(b, ic, "members")
    return max(imp for i in REPORT_MEMBERS[b][kind] for dyn, imp in rows[str(i)][2]
               if imp is not None and not reversal_governs(rows[str(i)][0], dyn))


def tension_side_max(b, kind):
    """The report's largest impact of a kind on the main (tension for a diagonal) side: (%, member,
    speed) over Tables 3-6, the cells where the reversal side governs left out."""
    best = None
    for ic in ICS:
        rows = report_rows(b, ic, "members")
        for i in REPORT_MEMBERS[b][kind]:
            st, _, cells = rows[str(i)]
            for sp, (dyn, imp) in zip(SPEEDS, cells):
                if imp is not None and not reversal_governs(st, dyn) and (best is None or imp > best[0]):
                    best = (imp, i, sp)
    return best


def reversal_cells():
    """[(table, id, static, opposite, speed, dynamic, impact)] of the members whose reversal side
    governs, over Tables 3-6."""
    return [(n, iid, st, opp, sp, dyn, imp) for n, t in TABLES.items() for iid, st, opp, cells in t["members"]
            if opp is not None for sp, (dyn, imp) in zip(SPEEDS, cells) if imp is not None and reversal_governs(st, dyn)]


def decimals(x):
    s = repr(float(x)) if not isinstance(x, str) else x
    return len(s.split(".")[1]) if "." in s else 0


def printed_decimals(x):
    """Decimals as the report printed a number (the data keep them: 2.6 -> 1, 12.0 -> 1, 4.30 -> 1)."""
    return decimals(f"{x}")


def close_as_printed(printed, value, dec=None):
    """printed (a number the report rounded or truncated to `dec` decimals) agrees with value."""
    dec = printed_decimals(printed) if dec is None else dec
    return abs(printed - value) <= 10.0 ** -dec * 1.0001
