"""Section 1: what is compared, and how."""
from .. import paths
from ..findings import median_example
from ..r447 import BRIDGE_NAMES, BRIDGES, KINDS, NODE_GROUPS, REPORT_MEMBERS, SPEEDS, TABLE_OF, report_rows, \
    reversal_governs
from ..runs import SCENARIOS, r447_ic


def reversal_example():
    """The first cell of Table 3 where the Priest River diagonal's compression side governs."""
    b, ic = BRIDGES[0], "none"
    iid = REPORT_MEMBERS[b]["diagonal"][0]
    st, opp, cells = report_rows(b, ic, "members")[str(iid)]
    sp, dyn = next((sp, dyn) for sp, (dyn, _) in zip(SPEEDS, cells) if reversal_governs(st, dyn))
    return {"member": iid, "dynamic": dyn, "speed": sp, "table": TABLE_OF[(b, ic)], "static": st, "opposite": opp}


def solver_kinds(ctx):
    """The distinct (coupling, integrator, dt, condensation, damping) of the primary scenarios."""
    parts = []
    for b in BRIDGES:
        for sc in (ctx.ours[b].sc, ctx.fine[b].sc):
            v = sc.solver
            parts.append((v.coupling, v.integrator, None if v.dt is None else v.dt * 1e3, v.condense, sc.damping.model))
    return sorted(set(parts), key=str)


def data(ctx):
    members = {BRIDGE_NAMES[b]: ["/".join(map(str, REPORT_MEMBERS[b][k])) for k in KINDS] for b in BRIDGES}
    groups = {BRIDGE_NAMES[b]: [(g, ", ".join(map(str, ids))) for g, ids in NODE_GROUPS[b].items()] for b in BRIDGES}
    ic = r447_ic(SCENARIOS[BRIDGES[0]][0], "bounce_roll")
    return {"reversal": reversal_example(), "members": members, "groups": groups, "median": median_example(),
            "ic": ic, "results": paths.RESULTS.as_posix(), "solvers": solver_kinds(ctx)}
