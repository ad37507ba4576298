"""Figures measured on earlier versions of bridge_sim, which the document quotes (they cannot be
recomputed from this tree): each with where and how it was measured."""

# Main 03d72bb, where every car of a coupled train got its initial condition when the first of them
# entered (issue 20): Tables 4 and 6, median |bridge_sim - R-447|, stiff joint and a 1 N/m one.
ALL_AT_FIRST_ENTRY = {"commit": "03d72bb", "stiff": (4.23, 6.12), "soft": (5.63, 6.28)}
# Before issue 20, a reduced model kept its own statics: iterated IRS lost this share of the hangers'
# static force (%).
IRS_HANGER_STATIC_BEFORE = {"issue": 20, "change": -3.4}
