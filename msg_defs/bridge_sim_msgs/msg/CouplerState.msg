# Free displacements of one vehicle's coupler points at one step, sent by that vehicle to every
# other vehicle of its coupled train(s) (R-447 §2.2: universal joints between adjacent car bodies,
# bridge_sim/couplers.py). SI units (REP-103). Vertical quantities are positive UP.
# Every vehicle node solves the same coupler system from these (the compliance terms are
# constants of the scenario, which every node loads), then finishes its step and sends its
# WheelContactForces of the same step.

std_msgs/Header header   # header.stamp = simulated time of step `step` (s)
uint64 step              # step index n (dimensionless): the displacements are those at n+1 of the
                         # vehicle's step n -> n+1 before the coupler forces of n+1 act on it

string vehicle_id        # id of the sending vehicle
uint32 vehicle_index     # index of the vehicle in BridgeModel.vehicle_ids (dimensionless)

uint32[] couplers        # the couplers this vehicle takes part in (indices, dimensionless): the scenario's
                         # couplers are numbered in the vehicle order of BridgeModel.vehicle_ids, each joining
                         # one vehicle's rear to the next vehicle's front within a train
float64[] displacement   # vertical displacement at n+1 of this vehicle's coupler point at each of
                         # `couplers` (m, up positive): bounce + lever x pitch, its roll does not move it
