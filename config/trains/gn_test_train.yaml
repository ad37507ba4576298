name: Great Northern test train, Priest River (R-447 Table 1)
description: >
  The test train of the AAR/AREA Committee 30 tests on GN Railway Bridge No. 244 (Priest River),
  R-447 Appendix B, Table 1: engine, four cars and caboose, 305 ft 6 in from first to last axle.
  Moving forces (the static axle loads).
notes: |
  Axle loads and spacings as Table 1 prints them: engine 4 x 65.0 kip at 9'-0 / 23'-0 / 9'-0;
  gap 10'-6; car 1 4 x 65.5 kip at 5'-10 / 39'-0 / 5'-10; gap 7'-0; car 2 4 x 54.5 kip at
  5'-10 / 39'-2 / 5'-11; gap 7'-0; car 3 4 x 64.0 kip at 5'-10 / 38'-11 / 5'-11; gap 6'-7;
  car 4 4 x 65.5 kip at 5'-11 / 38'-11 / 5'-11; gap 9'-3; caboose 5'-2 / 10'-10 / 5'-2.
  These add up to 3666 in = 305 ft 6 in, Table 1's total train length (test/test_r447_statics.py).
  Assumed: the caboose axle loads are not legible in Table 1; taken as 12.5 kip per axle, a
  50 kip four-wheel-truck steel caboose of the period. The table's column layout leaves each
  car's four loads in two columns; they are read as four equal axle loads per vehicle.
vehicle_types:
  engine:
    model: moving_force
    axles: ["0 ft", "9 ft", "32 ft", "41 ft"]
    axle_loads: ["65.0 kip", "65.0 kip", "65.0 kip", "65.0 kip"]
  car1:
    model: moving_force
    axles: ["0 ft", "5 ft 10 in", "44 ft 10 in", "50 ft 8 in"]
    axle_loads: ["65.5 kip", "65.5 kip", "65.5 kip", "65.5 kip"]
  car2:
    model: moving_force
    axles: ["0 ft", "5 ft 10 in", "45 ft 0 in", "50 ft 11 in"]
    axle_loads: ["54.5 kip", "54.5 kip", "54.5 kip", "54.5 kip"]
  car3:
    model: moving_force
    axles: ["0 ft", "5 ft 10 in", "44 ft 9 in", "50 ft 8 in"]
    axle_loads: ["64.0 kip", "64.0 kip", "64.0 kip", "64.0 kip"]
  car4:
    model: moving_force
    axles: ["0 ft", "5 ft 11 in", "44 ft 10 in", "50 ft 9 in"]
    axle_loads: ["65.5 kip", "65.5 kip", "65.5 kip", "65.5 kip"]
  caboose:
    model: moving_force
    axles: ["0 ft", "5 ft 2 in", "16 ft 0 in", "21 ft 2 in"]
    axle_loads: ["12.5 kip", "12.5 kip", "12.5 kip", "12.5 kip"]   # assumed (illegible)
consist:
  - {vehicle: engine, gap_after: "10 ft 6 in"}
  - {vehicle: car1, gap_after: "7 ft 0 in"}
  - {vehicle: car2, gap_after: "7 ft 0 in"}
  - {vehicle: car3, gap_after: "6 ft 7 in"}
  - {vehicle: car4, gap_after: "9 ft 3 in"}
  - {vehicle: caboose}
