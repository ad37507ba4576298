name: Southern Pacific test train, 300 ft span, runs 53 to 86 (R-447 Table 2)
description: >
  The test train of the AAR/AREA Committee 30 tests on SP Bridge No. 393.14 (Devil's River),
  300 ft span, runs 53 to 86 inclusive (R-447 Appendix B, Table 2): engines 7415 and 7737
  leading, ten cars, caboose. Moving forces (the static axle loads).
notes: |
  Table 2 survives only as a linearised row of one load per vehicle column and fourteen
  spacings; it is read here as far as it goes, and the rest is assumed:
  * Read: axle loads 66.0 kip (both engines) and 65.8 kip (cars); engine axle spacings
    9'-0 / 23'-0 / 9'-0; 14'-3 between the engines; 11'-11 from the second engine to car 1;
    car axle spacings 5'-8 / 16'-10 / 5'-8; caboose spacings 5'-9 / 16'-6 / 5'-9 (as the
    runs 88-97 and 400 ft rows print them, the caboose leading there); 6'-11, printed after the
    caboose in those rows, as the coupled gap.
  * Assumed: every car alike (the table groups cars 2 to 7); 6'-11 between cars and from car 10
    to the caboose; the caboose 4 x 12.5 kip (the column's 65.8 is the cars' load repeated by
    the layout; a caboose of the period weighed about 50 kip).
  * Not reproduced: the totals under the table (2764.8 kip, 449 ft 11 in) do not fit this or
    any ten-car reading (this file: 3210 kip, 487 ft 0 in); they may belong to the 400 ft train
    printed just above them, whose row is as incomplete.
vehicle_types:
  engine:
    model: moving_force
    axles: ["0 ft", "9 ft", "32 ft", "41 ft"]
    axle_loads: ["66.0 kip", "66.0 kip", "66.0 kip", "66.0 kip"]
  car:
    model: moving_force
    axles: ["0 ft", "5 ft 8 in", "22 ft 6 in", "28 ft 2 in"]
    axle_loads: ["65.8 kip", "65.8 kip", "65.8 kip", "65.8 kip"]
  caboose:
    model: moving_force
    axles: ["0 ft", "5 ft 9 in", "22 ft 3 in", "28 ft 0 in"]
    axle_loads: ["12.5 kip", "12.5 kip", "12.5 kip", "12.5 kip"]   # assumed
consist:
  - {vehicle: engine, gap_after: "14 ft 3 in"}     # engine 7415
  - {vehicle: engine, gap_after: "11 ft 11 in"}    # engine 7737
  - {vehicle: car, count: 10, gap_after: "6 ft 11 in"}
  - {vehicle: caboose}
