name: Six test cars (lockstep benchmark)
description: >
  The car of test_two_cars.yaml, six of them: one vehicle node per car in bench/lockstep.py.
vehicle_types:
  car:
    model: rigid_body
    axles: ["0 ft", "6 ft", "40 ft", "46 ft"]
    body_mass: "100000 kg"
    pitch_inertia: "2.0e7 kg*m^2"
    roll_inertia: "1.5e5 kg*m^2"
    unsprung_mass: "1000 kg"
    stiffness: "11200 lbf/in"
    damping: "50 lbf*s/in"
consist:
  - {vehicle: car, count: 6, gap_after: "8 ft"}
