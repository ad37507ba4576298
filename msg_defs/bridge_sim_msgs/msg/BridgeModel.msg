# Description of the bridge model and the train, published once (latched: transient_local
# durability). It fixes the order of every joint / member / vehicle array in the other messages.
# SI units (REP-103).

std_msgs/Header header       # header.stamp = simulated time at publication (s)
uint64 step                  # step index at publication (dimensionless), normally 0

string name                  # bridge name

string[] joint_ids           # joint ids, in model order
string[] joint_planes        # plane of each joint: "near" or "far"
float64[] joint_x            # joint x coordinate, along the track (m)
float64[] joint_y            # joint y coordinate, vertical (m, up positive)

string[] member_ids          # member ids, in model order
string[] member_kinds        # member kind of each member (e.g. chord, diagonal, vertical)
string[] member_planes       # plane of each member: "near" or "far"
string[] member_start        # joint id at the start of each member
string[] member_end          # joint id at the end of each member
float64[] member_area        # cross-section area of each member (m^2)

string[] vehicle_ids         # vehicle ids, in vehicle order
uint32[] wheel_counts        # wheels per vehicle, in vehicle order (count)

float64 dt                   # time step (s)
uint64 n_steps               # number of steps in the run (count)
