# Wheel kinematics of every vehicle at one step, broadcast by the bridge to all vehicles.
# SI units (REP-103). Vertical quantities are positive UP.
# The per-wheel arrays are the wheels of vehicle_ids[0], then vehicle_ids[1], ...,
# concatenated; wheel_counts[i] wheels belong to vehicle_ids[i], so every per-wheel
# array has sum(wheel_counts) elements.

std_msgs/Header header   # header.stamp = simulated time of this step (s)
uint64 step              # step index n (dimensionless), time = step * dt

string[] vehicle_ids     # vehicle ids, in vehicle order
uint32[] wheel_counts    # wheels per vehicle, in vehicle order (count)

float64[] position       # wheel position along the track (m)
float64[] displacement   # bridge vertical displacement under the wheel (m, up positive)
float64[] velocity       # bridge vertical velocity under the wheel (m/s, up positive)
float64[] acceleration   # bridge vertical acceleration under the wheel (m/s^2, up positive)
