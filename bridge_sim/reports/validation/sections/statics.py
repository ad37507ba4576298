"""Section 3: static stresses and deflections (column 2 of Tables 3-6)."""
from ..fmt import f1, f2, f4
from ..r447 import BRIDGE_NAMES, BRIDGES, FAR_JOINT_OFFSET, NODE_GROUPS, REPORT_MEMBERS, SPEEDS, TABLE_OF, report_rows

# The two trusses' static results agree to floating-point noise (the track is on the centreline):
# the document states this bound, and the check refuses to write it if a difference exceeds it.
TRUSS_BOUND = 1e-12


def _row(o, what, iid, st, opp):
    c = o.cell("none", SPEEDS[0], what, iid)
    dv = (c["primary"] / st - 1) * 100
    kind = o.kind_of(iid).replace("_", " ") if what == "member" else "node"
    unit = "psi" if what == "member" else "in"
    ostr = f4(c["primary"]) + (f"({f4(c['opposite'])})" if c["opposite"] is not None else "")
    rstr = f"{st:g}" + (f"({opp:g})" if opp is not None else "")
    diff = f2(dv, True)
    if opp is not None and c["opposite"] is not None:
        diff += f" ({f1((c['opposite'] / opp - 1) * 100, True)})"
    return [("member " if what == "member" else "node ") + iid, kind, unit, rstr, ostr, diff], abs(dv)


def _relative(a, c):
    return abs(a - c) / max(abs(a), abs(c))


def far_static_check(o, b):
    """The largest relative difference between the trusses' static extremes of the designated items,
    and the far-truss ids."""
    r = o.result("none", SPEEDS[0])
    dev = 0.0
    for near, far in REPORT_MEMBERS[b].values():
        i, j = o.index("member", near), o.index("member", far)
        for key in ("member_max", "member_min"):
            a, c = float(r.static[key][i]), float(r.static[key][j])
            if max(abs(a), abs(c)) > 1e-6 * abs(float(r.static["member_max"][i])):
                dev = max(dev, _relative(a, c))
    off = FAR_JOINT_OFFSET[b]
    for ids in NODE_GROUPS[b].values():
        for n in (n for n in ids if n < off):
            i, j = o.index("joint", n), o.index("joint", n + off)
            dev = max(dev, _relative(float(r.static["joint_max"][i]), float(r.static["joint_max"][j])))
    nodes = sorted({n for g in NODE_GROUPS[b].values() for n in g if n > off})
    return dev, [x[1] for x in REPORT_MEMBERS[b].values()], nodes


def data(ctx):
    bridges = []
    for b in BRIDGES:
        near_members = {str(ids[0]) for ids in REPORT_MEMBERS[b].values()}
        rows, devs = [], {"member": [], "joint": []}
        for what, key in (("member", "members"), ("joint", "nodes")):
            for iid, (st, opp, _) in report_rows(b, "none", key).items():
                if (what == "member" and iid not in near_members) or (what == "joint" and int(iid) > FAR_JOINT_OFFSET[b]):
                    continue
                row, dev = _row(ctx.ours[b], what, iid, st, opp)
                rows.append(row)
                devs[what].append(float(row[5].split()[0]))
        ctx.S[("static", b)] = max(abs(x) for x in devs["joint"])
        ctx.S[("static_m", b)] = max(abs(x) for x in devs["member"])
        dev, far_members, far_nodes = far_static_check(ctx.ours[b], b)
        if dev > TRUSS_BOUND:
            raise SystemExit(f"{b}: the trusses' static results differ by {dev:.1e} (relative), above {TRUSS_BOUND:g}")
        bridges.append({"name": BRIDGE_NAMES[b], "tables": (TABLE_OF[(b, "none")], TABLE_OF[(b, "bounce_roll")]),
                        "rows": rows, "far_members": far_members, "far_nodes": far_nodes})
    return {"bridges": bridges, "bound": TRUSS_BOUND}
