# Running envelopes and impact factors, per member and per joint, in BridgeModel order.
# SI units (REP-103). Impact factor I = max|dynamic| / max|static| - 1, for each sign;
# NaN where undefined (e.g. no static response of that sign).

std_msgs/Header header                # header.stamp = simulated time of this step (s)
uint64 step                           # step index n (dimensionless)

# Members: envelopes of axial force (N, tension positive).
float64[] member_static_max           # max quasi-static axial force (N)
float64[] member_static_min           # min quasi-static axial force (N)
float64[] member_dynamic_max          # max dynamic axial force so far (N)
float64[] member_dynamic_min          # min dynamic axial force so far (N)
float64[] member_impact_positive      # impact factor for tension (dimensionless, NaN if undefined)
float64[] member_impact_negative      # impact factor for compression (dimensionless, NaN if undefined)

# Joints: envelopes of vertical deflection (m, down positive).
float64[] joint_static_max            # max quasi-static deflection (m)
float64[] joint_static_min            # min quasi-static deflection (m)
float64[] joint_dynamic_max           # max dynamic deflection so far (m)
float64[] joint_dynamic_min           # min dynamic deflection so far (m)
float64[] joint_impact_positive       # impact factor for downward deflection (dimensionless, NaN if undefined)
float64[] joint_impact_negative       # impact factor for upward deflection (dimensionless, NaN if undefined)

float64[] member_arema_limit          # AREMA impact limit per member (dimensionless)
