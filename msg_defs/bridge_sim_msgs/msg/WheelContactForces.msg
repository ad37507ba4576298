# Contact forces of one vehicle's wheels, sent by that vehicle to the bridge.
# SI units (REP-103).

std_msgs/Header header   # header.stamp = simulated time of step `step` (s)
uint64 step              # step index n (dimensionless); the forces act from step n to n+1

string vehicle_id        # id of the sending vehicle
uint32 vehicle_index     # index of the vehicle in BridgeModel.vehicle_ids (dimensionless)

float64[] force          # contact force at each wheel of this vehicle (N, compressive positive);
                         # the force the bridge applies over its step from `step` to `step+1`
uint32 tensile_count     # number of steps so far with a tensile (negative) contact force (count)
