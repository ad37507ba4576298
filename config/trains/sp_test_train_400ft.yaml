name: Southern Pacific test train, 400 ft spans, all runs (R-447 Table 2)
description: >
  The SP test train on the 400 ft spans of Bridge No. 393.14, all runs (R-447 Table 2): caboose
  leading, ten cars, engines 7706 and 771x (last digit cut off) at the rear. Moving forces.
notes: |
  Table 2's 400 ft row prints the same loads and spacings as the runs 88-97 row (plus the
  caboose's third spacing, 5'-9), so this is that consist with the other two engines. The
  bridge models here are of the 300 ft span only. As far as Table 2 goes
  (see sp_test_train_300ft_runs53_86.yaml for the reading):
  * Read: axle loads 65.6 kip for every column of this row (cars and engines); caboose 5'-9 /
    16'-6 / 5'-9; 6'-11 from the caboose to car 1; 11'-7 from car 10 to engine 7706; engine
    spacings 9'-0 / 23'-0 (/ 9'-0).
  * Assumed: cars as in runs 53-86 (5'-8 / 16'-10 / 5'-8), 6'-11 between cars; 14'-3 between
    the engines (runs 53-86); the caboose 4 x 12.5 kip.
vehicle_types:
  caboose:
    model: moving_force
    axles: ["0 ft", "5 ft 9 in", "22 ft 3 in", "28 ft 0 in"]
    axle_loads: ["12.5 kip", "12.5 kip", "12.5 kip", "12.5 kip"]   # assumed
  car: &car
    model: moving_force
    axles: ["0 ft", "5 ft 8 in", "22 ft 6 in", "28 ft 2 in"]
    axle_loads: ["65.6 kip", "65.6 kip", "65.6 kip", "65.6 kip"]
  car_10: *car                # the same car; its own name only because a longer gap follows it
  engine:
    model: moving_force
    axles: ["0 ft", "9 ft", "32 ft", "41 ft"]
    axle_loads: ["65.6 kip", "65.6 kip", "65.6 kip", "65.6 kip"]
consist:
  - {vehicle: caboose, gap_after: "6 ft 11 in"}
  - {vehicle: car, count: 9, gap_after: "6 ft 11 in"}
  - {vehicle: car_10, gap_after: "11 ft 7 in"}
  - {vehicle: engine, gap_after: "14 ft 3 in"}            # engine 7706
  - {vehicle: engine}                                     # engine 771x
