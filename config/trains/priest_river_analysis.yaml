name: R-447 analysis train, Priest River (2 locomotives + 2 cars)
description: >
  The model train of R-447 §5 for the 200 ft Priest River span: two locomotives and two cars,
  four-axle sprung rigid bodies (bounce, pitch, roll; eqs. 2-5) with a wheel suspension stiffness
  of 7,000 lbf/in (locomotives) and 11,200 lbf/in (cars), Tables 3 and 4.
notes: |
  The report gives only the stiffnesses; every other value here is chosen and documented.
  * Axle spacings and gaps are those of the Great Northern test train (Table 1): the locomotive is
    the test engine (9'-0 / 23'-0 / 9'-0), the car is car 1 (5'-10 / 39'-0 / 5'-10). The
    engine-to-car gap 10'-6 and the car-to-car gap 7'-0 are Table 1's; the locomotive-to-locomotive
    gap (not in Table 1) is taken as the engine-to-car gap, 10'-6.
  * Weights: locomotive 4 x 65.0 kip = 260 kip (the GN test engine, a four-axle diesel). Car
    4 x 60.0 kip = 240 kip, derived: in the parallel-chord truss the force in diagonal 22 (U1-L2)
    is the panel shear over sin(theta), so its reversal ratio (-166 / +3970 psi, Table 3) depends
    on the train alone, and with this locomotive it is met by 60.0 kip car axles
    (scripts/calibrate_r447.py --fit); 65.5 kip cars (GN car 1, 262 kip) would give -158 psi.
    60.0 kip is also the mean axle load of GN test cars 1 and 2 (65.5 and 54.5 kip).
    Static axle load = Mb g / 4 + 2 Mu g.
  * Unsprung mass Mu (half a wheel-axle set, §2.5): locomotive wheelset 6,000 lb (40 in wheels,
    axle, gear; the nose-suspended traction motor is counted as sprung), so Mu = 3,000 lb;
    freight-car wheelset 2,800 lb (36 in wheels), so Mu = 1,400 lb.
  * Sprung mass Mb (carbody and trucks, §2.2) = total - 4 wheelsets: locomotive
    260,000 - 24,000 = 236,000 lb; car 240,000 - 11,200 = 228,800 lb.
  * Pitch inertia Ib = Mb r^2: locomotive r = 4.5 m (body mass concentrated between the trucks,
    truck centres 32 ft = +-4.88 m); car r = 5.0 m (lading spread over a ~55 ft body, truck
    centres 44'-10). Roll inertia Jb = Mb r^2 with r = 1.2 m for both (car bodies about 10 ft wide,
    centre of gravity 6-8 ft above the rail).
  * b (half the lateral distance between the wheel contact points, eqs. 2-5) = 29.5 in: standard
    gauge 56.5 in plus a rail head, contact points ~59 in apart. The scenarios put the rails
    59 in apart too, so the lever rule (eqs. 7-12) and b agree.
  * Centroid at mid-wheelbase (symmetric bodies, equal axle loads). No suspension damping: the
    report gives none (and no bridge damping either, §5).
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
  - {vehicle: car, count: 2, gap_after: "7 ft"}   # car-to-car gap (Table 1); the last gap_after is not used
