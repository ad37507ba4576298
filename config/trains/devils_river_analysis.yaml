name: R-447 analysis train, Devil's River (2 locomotives + 4 cars)
description: >
  The model train of R-447 §5 for the 300 ft Devil's River span: two locomotives and four cars,
  four-axle sprung rigid bodies (bounce, pitch, roll; eqs. 2-5) with a wheel suspension stiffness
  of 7,000 lbf/in (locomotives) and 11,200 lbf/in (cars), Tables 5 and 6.
notes: |
  The same two vehicle types as config/trains/priest_river_analysis.yaml (see its notes for every
  mass, inertia and b), with two more cars. The report describes both model trains alike (same
  vehicle kinds, same stiffnesses), and the static deflections of Table 5 bear it out: with
  these vehicles the asymmetry of the designated deflections (node 8 / node 2 = 1.040, node 7 /
  node 3 = 1.012) comes out as in the report (1.040, 1.014), whereas the Southern Pacific
  test-train vehicles as far as Table 2 can be read (66.0 kip engines, 65.8 kip cars on
  5'-8 / 16'-10 / 5'-8) turn it round (0.94, 0.95) on the same bridge.
  Axle spacings: Great Northern test engine and car 1 (Table 1); gaps 10'-6 (locomotive to
  locomotive and locomotive to car) and 7'-0 (car to car), as for Priest River.
  Car weight 240 kip (60.0 kip per axle): chosen on Priest River, where member 22's stress
  reversal (-166 against +3970 psi, Table 3) depends on the train alone (scripts/calibrate_r447.py).
vehicle_types:
  locomotive:
    model: rigid_body
    axles: ["0 ft", "9 ft", "32 ft", "41 ft"]
    body_mass: "236000 lb"
    pitch_inertia: "2.1677e6 kg*m^2"     # 107,048 kg x (4.5 m)^2
    roll_inertia: "1.5415e5 kg*m^2"      # 107,048 kg x (1.2 m)^2
    unsprung_mass: "3000 lb"
    stiffness: "7000 lbf/in"
    half_gauge: "29.5 in"
  car:
    model: rigid_body
    axles: ["0 ft", "5 ft 10 in", "44 ft 10 in", "50 ft 8 in"]
    body_mass: "228800 lb"
    pitch_inertia: "2.5943e6 kg*m^2"     # 103,782 kg x (5.0 m)^2
    roll_inertia: "1.4945e5 kg*m^2"      # 103,782 kg x (1.2 m)^2
    unsprung_mass: "1400 lb"
    stiffness: "11200 lbf/in"
    half_gauge: "29.5 in"
consist:
  - {vehicle: locomotive, count: 2, gap_after: "10 ft 6 in"}
  - {vehicle: car, count: 4, gap_after: "7 ft"}   # car-to-car gap; the last gap_after is not used
