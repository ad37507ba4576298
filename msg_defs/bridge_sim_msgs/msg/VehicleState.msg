# State of one vehicle's car body at one step. SI units (REP-103).
# The degree-of-freedom arrays are [bounce, pitch, roll]; a vehicle model that has fewer
# degrees of freedom sends only the leading ones.

std_msgs/Header header      # header.stamp = simulated time of this step (s)
uint64 step                 # step index n (dimensionless)

string vehicle_id           # id of the vehicle

float64[] displacement      # [bounce (m, up positive), pitch (rad), roll (rad)]
float64[] velocity          # [bounce rate (m/s), pitch rate (rad/s), roll rate (rad/s)]
float64[] acceleration      # [bounce (m/s^2), pitch (rad/s^2), roll (rad/s^2)]
float64[] contact_force     # contact force at each wheel of this vehicle (N, compressive positive)
float64[] wheel_position    # position of each wheel along the track (m)
