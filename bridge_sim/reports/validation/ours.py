"""bridge_sim's results for one bridge, indexed like the report's tables."""
import math

from ... import arema, report
from ...bridge import BridgeModel
from .r447 import NODE_GROUPS, REPORT_MEMBERS, SPEEDS
from .stats import first_max

MPH = 0.44704        # m/s
PSI = 6894.757293168361
# A static extreme below this share of the other is no reversal: the smallest real one in the
# report's tables is member 22's, -166 against 3970 psi (4.2 %).
REVERSAL_FLOOR = 0.025


class Ours:
    """Our results for one bridge (entries of a sweep of `scenario`), indexed like the report's tables."""

    def __init__(self, bridge, entries, scenario):
        self.bridge = bridge
        self.sc = scenario
        self.model = BridgeModel(self.sc.bridge, condense=self.sc.solver.condense)
        self.limits = arema.scenario_limits(self.model, self.sc)
        self.grid = report.Grid.of(entries)
        msel, _ = report.designated(self.model, self.sc)
        self.q = report.Quantities(self.grid.any(), msel, self.sc.outputs.units, False)
        self.speeds = [round(float(v) / MPH, 6) for v in self.grid.speeds]      # mph

    def result(self, ic, mph):
        k = min(range(len(self.speeds)), key=lambda i: abs(self.speeds[i] - mph))
        if abs(self.speeds[k] - mph) > 1e-6:
            raise KeyError(mph)
        return self.grid.results[(ic, k)]

    def index(self, what, iid):
        ids = self.model.member_ids if what == "member" else self.model.joint_ids
        return ids.index(str(iid))

    def cell(self, ic, mph, what, iid):
        r = self.result(ic, mph)
        i = self.index(what, iid)
        return report.cell(r, what, i, self.q.member if what == "member" else self.q.joint)

    def impact(self, ic, mph, what, iid):
        return self.cell(ic, mph, what, iid)["impact"]

    def main_sign_impact(self, ic, mph, iid):
        """Member impact against the larger static extreme only (tension for a diagonal)."""
        r = self.result(ic, mph)
        i = self.index("member", iid)
        smax, smin = float(r.static["member_max"][i]), float(r.static["member_min"][i])
        key = "member_pos" if abs(smax) >= abs(smin) else "member_neg"
        return float(r.impact[key][i]) * 100.0

    def robust_impact(self, ic, mph, what, iid, rel=REVERSAL_FLOOR):
        """The governing impact, but a static extreme below `rel` of the other counts as no reversal
        (the percentage of so small a static value measures nothing; until issue 20 a reduced model's
        static error left such spurious reversals: IRS gave the hangers -0.7 % (Priest River) and
        -1.6 % (Devil's River) of their static force)."""
        r = self.result(ic, mph)
        i = self.index(what, iid)
        smax, smin = float(r.static[f"{what}_max"][i]), float(r.static[f"{what}_min"][i])
        big = max(abs(smax), abs(smin))
        vals = [float(r.impact[f"{what}_{k}"][i]) for k, st in (("pos", smax), ("neg", smin)) if abs(st) >= rel * big]
        vals = [v for v in vals if math.isfinite(v)]
        return 100.0 * max(vals) if vals else float("nan")

    def values(self, ic, what, ids, speeds=SPEEDS, main_sign=False):
        if main_sign:
            return [[self.main_sign_impact(ic, s, i) for i in ids] for s in speeds]
        return [[self.impact(ic, s, what, i) for i in ids] for s in speeds]

    def limit(self, iid):
        return float(self.limits[self.index("member", iid)]) * 100.0

    def kind_of(self, iid):
        return self.model.member_kinds[self.index("member", iid)]

    def stress_psi(self, ic, mph, iid, key):
        """A member's static or dynamic extreme (key: static/dynamic, member_min/member_max), psi."""
        r = self.result(ic, mph)
        i = self.index("member", iid)
        return float(getattr(r, key[0])[key[1]][i]) / float(r.member_divisor[i]) / PSI

    def largest_reversal(self, members, ics):
        """(impact, mph, ic, member) of the largest governing impact of `members` over the speeds of
        the sweep and `ics`; ties (the two trusses, equal in the model) go to the first ic, speed and
        member in order."""
        return first_max(((self.impact(ic, sp, "member", i), sp, ic, i) for ic in ics for sp in self.speeds
                          for i in members), key=lambda x: x[0])


def kind_vals(src, b, ic, kind, speeds=SPEEDS, main_sign=False):
    return src.values(ic, "member", REPORT_MEMBERS[b][kind], speeds, main_sign)


def node_vals(src, b, ic, g, speeds=SPEEDS):
    return src.values(ic, "joint", NODE_GROUPS[b][g], speeds)
