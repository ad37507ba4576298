# AAR report R-447 (1981), "Impact in Railway Bridges": every number of its Tables 1-7 and the
# values of its text that docs/validation.md quotes, transcribed once (from the report's text file,
# shared/seed/000_0f1da2c6eeb09b66.txt, kept beside this file as report_text.txt). scripts/validation_report.py,
# scripts/calibrate_r447.py and the tests read this file; test/test_validation_data.py checks it against
# report_text.txt. Numbers as printed (trailing zeros dropped by YAML: 10.660 -> 10.66), nothing
# corrected: docs/validation.md lists the misprints and what they come from.
#
# Layout: every value sits under its table (table_1 .. table_7) or text section (section_5_1_1 ...),
# its row (a member, node, member kind or vehicle, by the report's own id) and its column (named in
# the table's `columns`).
source: {report: "AAR R-447 (1981)", text: "shared/seed/000_0f1da2c6eeb09b66.txt (copy: config/r447/report_text.txt)"}

table_1:
  title: "Table 1. Test Train Data for Great Northern Railway Bridge No. 244"
  columns: {vehicles: "header row, in train order", axle_loads_kip: "AXLE LOAD IN KIPS, every printed value in order",
            axle_spacings: "AXLE SPACING IN FEET-IN., every printed value in order (feet'-inches)",
            total_length: "TOTAL TRAIN LENGTH"}
  vehicles: ["ENG.", "CAR1", "CAR2", "CAR3", "CAR4", "CAB."]
  axle_loads_kip: [65.0, 65.0, 65.0, 65.0, 65.5, 65.5, 65.5, 65.5, 54.5, 54.5, 54.5, 54.5, 64.0, 64.0, 64.0, 64.0, 65.5, 65.5, 65.5, 65.5]
  axle_spacings: ["9'-0", "23'-0", "9'-0", "10'-6", "5'-10", "39'-0", "5'-10", "7'-0", "5'-10", "39'-2", "5'-11", "7'-0", "5'-10", "38'-11", "5'-11", "6'-7", "5'-11", "38'-11", "5'-11", "9'-3", "5'-2", "10'-10", "5'-2"]
  total_length: "305'-6"

table_2:
  title: "Table 2. Test Train Data for Southern Pacific Bridge No. 393.14"
  note: >
    The text file's layout of this table is garbled (headers split over two lines, fewer values than
    vehicles x axles); the rows are kept exactly as printed. Its totals fit no reading of the train
    (config/trains/sp_test_train_300ft_runs53_86.yaml).
  columns: {vehicles: "header rows, in printed order", axle_loads_kip: "axle-load row, every printed value",
            spacings: "spacing row, every printed value (feet'-inches\")"}
  "300 ft span, runs 53 to 86":
    vehicles: ["Eng. 7415", "Eng. 7737", "Car 1", "Car 2", "Car 3", "Car 4", "Car 5", "Car 6", "Car 7", "Car 8", "Car 9", "Car 10", "Cab."]
    axle_loads_kip: [66.0, 66.0, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8, 65.8]
    spacings: ["9'-0\"", "23'-0\"", "14'-3\"", "9'-0\"", "23'-0\"", "9'-0\"", "11'-11\"", "16'-6\"", "5'-9\"", "6'-11\"", "5'-8\"", "16'-10\"", "5'-8\"", "5'-8\""]
  "300 ft span, runs 88 to 97":
    vehicles: ["Cab", "Car 1", "Car 2", "Car 3", "Car 4", "Car 5", "Car 6", "Car 7", "Car 8", "Car 9", "Car 10", "Eng. 7415", "Eng. 7737"]
    axle_loads_kip: [65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6]
    spacings: ["5'-9\"", "16'-6\"", "6'-11\"", "8'-1\"", "0'-11\"", "5'-8\"", "5'-8\"", "11'-9\"", "5'-8\"", "5'-8\"", "11'-7\"", "9'-0\"", "23'-0\""]
  "400 ft span, all runs":
    vehicles: ["Cab", "Car 1", "Car 2", "Car 3", "Car 4", "Car 5", "Car 6", "Car 7", "Car 8", "Car 9", "Car 10", "Eng. 7706", "Eng. 771"]
    axle_loads_kip: [65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6, 65.6]
    spacings: ["5'-9\"", "16'-6\"", "5'-9\"", "6'-11\"", "8'-1\"", "0'-11\"", "5'-8\"", "5'-8\"", "11'-9\"", "5'-8\"", "5'-8\"", "11'-7\"", "9'-0\""]
  total_weight_kip: 2764.8
  total_length: {ft: 449, in: 11}

table_3:
  title: "Table 3. Analytical Impact Percentages for Member Stresses and Nodal Deflections in the Great Northern Bridge, for a Train of Four-Axle Vehicles (Two Locomotives and Two Cars) With a Wheel Suspension Stiffness of 7,000 Lb./In. for the Locomotives and 11,200 Lb./In. for the Cars. No Initial Vehicle Bounce and Roll Conditions."
  bridge: priest_river
  initial_conditions: none
  units: {members: psi, nodes: in}
  columns: {static: "MAX. STATIC: [larger extreme, the opposite extreme printed in parentheses or null]",
            30 .. 70: "SPEED (mph): [DYNAMIC STRESS or deflection, % IMPACT (null where printed ---)]"}
  signs: {members: tension +, nodes: deflection down +}
  members:
    "3": {static: [3711, null], 30: [3740, 0.7768], 40: [3772, 1.65], 50: [3794, 2.233], 60: [3730, 0.5214], 70: [3749, 1.027]}
    "11": {static: [-3884, null], 30: [-3932, 1.255], 40: [-3971, 2.241], 50: [-4011, 3.292], 60: [-3978, 2.428], 70: [-3974, 2.334]}
    "15": {static: [4196, null], 30: [4438, 5.772], 40: [4613, 9.934], 50: [4484, 6.859], 60: [4700, 12.02], 70: [4616, 10.01]}
    "22": {static: [3970, -166], 30: [-178, 7.269], 40: [-180, 8.248], 50: [-172, 3.804], 60: [4059, 2.26], 70: [4131, 4.051]}
    "29": {static: [-3687, null], 30: [-3801, 3.067], 40: [-3828, 3.822], 50: [-3876, 5.113], 60: [-3836, 4.023], 70: [-3804, 3.155]}
    "36": {static: [3711, null], 30: [3740, 0.7768], 40: [3772, 1.65], 50: [3794, 2.233], 60: [3730, 0.5214], 70: [3749, 1.027]}
    "44": {static: [-3884, null], 30: [-3932, 1.255], 40: [-3971, 2.241], 50: [-4011, 3.292], 60: [-3978, 2.428], 70: [-3974, 2.334]}
    "48": {static: [4196, null], 30: [4438, 5.772], 40: [4613, 9.934], 50: [4484, 6.859], 60: [4700, 12.02], 70: [4616, 10.01]}
    "55": {static: [3970, -166], 30: [-178, 7.269], 40: [-180, 8.248], 50: [-172, 3.804], 60: [4059, 2.26], 70: [4131, 4.051]}
    "62": {static: [-3687, null], 30: [-3801, 3.067], 40: [-3828, 3.822], 50: [-3876, 5.113], 60: [-3836, 4.023], 70: [-3804, 3.155]}
  nodes:
    "2": {static: [0.4447, null], 30: [0.4521, 1.652], 40: [0.4541, 2.107], 50: [0.46, 3.433], 60: [0.4574, 2.852], 70: [0.4621, 3.899]}
    "4": {static: [0.6443, null], 30: [0.6521, 1.209], 40: [0.6558, 1.775], 50: [0.6645, 3.126], 60: [0.657, 1.973], 70: [0.654, 1.497]}
    "6": {static: [0.4638, null], 30: [0.469, 1.124], 40: [0.4734, 2.069], 50: [0.4799, 3.469], 60: [0.4748, 2.373], 70: [0.4725, 1.86]}
    "20": {static: [0.4447, null], 30: [0.4521, 1.652], 40: [0.4541, 2.107], 50: [0.46, 3.433], 60: [0.4574, 2.852], 70: [0.4621, 3.899]}
    "22": {static: [0.6443, null], 30: [0.6521, 1.209], 40: [0.6558, 1.775], 50: [0.6645, 3.126], 60: [0.657, 1.973], 70: [0.654, 1.497]}
    "24": {static: [0.4638, null], 30: [0.469, 1.124], 40: [0.4734, 2.069], 50: [0.4799, 3.469], 60: [0.4748, 2.373], 70: [0.4725, 1.86]}
table_4:
  title: "Table 4. Analytical Impact Percentages for Member Stresses and Nodal Deflections in the Great Northern Bridge, for a Train of Four Axle Vehicles (Two Locomotives and Two Cars) With a Wheel Suspension Stiffness of 7,000 Lb./In. for the Locomotives and 11,200 Lb./In. for the Cars. With Initial Vehicle Bounce and Roll Conditions."
  bridge: priest_river
  initial_conditions: bounce_roll
  units: {members: psi, nodes: in}
  columns: {static: "MAX. STATIC: [larger extreme, the opposite extreme printed in parentheses or null]",
            30 .. 70: "SPEED (mph): [DYNAMIC STRESS or deflection, % IMPACT (null where printed ---)]"}
  signs: {members: tension +, nodes: deflection down +}
  members:
    "3": {static: [3711, null], 30: [4162, 12.14], 40: [4063, 9.488], 50: [3956, 6.604], 60: [3930, 5.913], 70: [3842, 3.524]}
    "11": {static: [-3884, null], 30: [-4251, 9.468], 40: [-4172, 7.425], 50: [-4121, 6.121], 60: [-4031, 3.802], 70: [-4182, 7.693]}
    "15": {static: [4196, null], 30: [4554, 8.531], 40: [4699, 11.99], 50: [4450, 6.068], 60: [4640, 10.58], 70: [4048, null]}
    "22": {static: [3970, -166], 30: [-184, 10.84], 40: [4371, 10.11], 50: [4376, 10.25], 60: [4140, 4.3], 70: [4403, 10.91]}
    "29": {static: [-3687, null], 30: [-3891, 5.511], 40: [-4117, 11.65], 50: [-3770, 2.231], 60: [-3875, 5.081], 70: [-3754, 1.811]}
    "36": {static: [3711, null], 30: [4009, 8.025], 40: [3903, 5.176], 50: [3928, 5.856], 60: [3877, 4.472], 70: [3875, 4.433]}
    "44": {static: [-3884, null], 30: [-4235, 9.052], 40: [-4171, 7.387], 50: [-4149, 6.837], 60: [-4118, 6.038], 70: [-4222, 8.717]}
    "48": {static: [4196, null], 30: [4904, 16.89], 40: [5228, 24.59], 50: [4721, 12.51], 60: [4395, 4.756], 70: [4094, null]}
    "55": {static: [3970, -166], 30: [-200, 20.25], 40: [-179, 8.026], 50: [4316, 8.735], 60: [4063, 2.34], 70: [4636, 16.8]}
    "62": {static: [-3687, null], 30: [-3898, 5.705], 40: [-4130, 12.0], 50: [-4040, 9.561], 60: [-3985, 8.074], 70: [-3827, 3.783]}
  nodes:
    "2": {static: [0.4447, null], 30: [0.4967, 11.7], 40: [0.4895, 10.08], 50: [0.4874, 9.594], 60: [0.4654, 4.654], 70: [0.4888, 9.919]}
    "4": {static: [0.6443, null], 30: [0.7096, 10.13], 40: [0.6887, 6.879], 50: [0.6737, 4.555], 60: [0.6702, 4.01], 70: [0.6884, 6.835]}
    "6": {static: [0.4638, null], 30: [0.5046, 8.782], 40: [0.4846, 4.481], 50: [0.484, 4.355], 60: [0.4892, 5.462], 70: [0.5003, 7.857]}
    "20": {static: [0.4447, null], 30: [0.4874, 9.606], 40: [0.4869, 9.476], 50: [0.4778, 7.438], 60: [0.4821, 8.399], 70: [0.4981, 12.01]}
    "22": {static: [0.6443, null], 30: [0.6985, 8.41], 40: [0.6896, 7.023], 50: [0.6876, 6.713], 60: [0.6795, 5.465], 70: [0.697, 8.174]}
    "24": {static: [0.4638, null], 30: [0.5025, 8.332], 40: [0.4962, 6.973], 50: [0.5013, 8.081], 60: [0.4838, 4.307], 70: [0.5045, 8.775]}
table_5:
  title: "Table 5. Analytical Impact Percentages for Member Stresses and Nodal Deflections in the Southern Pacific Bridge, for a Train of Four-Axle Vehicles (Two Locomotives and Four Cars) With a Wheel Suspension Stiffness of 7,000 Lb./In. for the Locomotives and 11,200 Lb./In. for the Cars. No Initial Vehicle Bounce and Roll Conditions."
  bridge: devils_river
  initial_conditions: none
  units: {members: psi, nodes: in}
  columns: {static: "MAX. STATIC: [larger extreme, the opposite extreme printed in parentheses or null]",
            30 .. 70: "SPEED (mph): [DYNAMIC STRESS or deflection, % IMPACT (null where printed ---)]"}
  signs: {members: tension +, nodes: deflection down +}
  members:
    "5": {static: [5470, null], 30: [5527, 1.05], 40: [5517, 0.8708], 50: [5564, 1.718], 60: [5568, 1.801], 70: [5612, 2.599]}
    "11": {static: [-4070, null], 30: [-4157, 2.119], 40: [-4136, 1.61], 50: [-4200, 3.196], 60: [-4286, 5.303], 70: [-4199, 3.157]}
    "14": {static: [-4853, null], 30: [-4893, 0.8143], 40: [-4908, 1.129], 50: [-4898, 0.9245], 60: [-4939, 1.77], 70: [-4948, 1.953]}
    "21": {static: [2613, null], 30: [2812, 7.629], 40: [2892, 10.66], 50: [3087, 18.12], 60: [3114, 19.16], 70: [2886, 10.45]}
    "30": {static: [4811, -323], 30: [-333, 3.067], 40: [-334, 3.439], 50: [4998, 3.893], 60: [4952, 2.947], 70: [5014, 4.216]}
    "42": {static: [5470, null], 30: [5527, 1.05], 40: [5517, 0.8708], 50: [5564, 1.718], 60: [5568, 1.801], 70: [5612, 2.599]}
    "48": {static: [-4070, null], 30: [-4151, 2.119], 40: [-4136, 1.61], 50: [-4200, 3.196], 60: [-4286, 5.303], 70: [-4199, 3.157]}
    "51": {static: [-4853, null], 30: [-4893, 0.8143], 40: [-4908, 1.129], 50: [-4898, 0.9245], 60: [-4939, 1.77], 70: [-4948, 1.953]}
    "58": {static: [2613, null], 30: [2812, 7.629], 40: [2892, 10.66], 50: [3087, 18.12], 60: [3114, 19.16], 70: [2886, 10.45]}
    "67": {static: [4811, -323], 30: [-333, 3.067], 40: [-334, 3.439], 50: [4998, 3.893], 60: [4952, 2.947], 70: [5014, 4.216]}
  nodes:
    "2": {static: [0.7085, null], 30: [0.7144, 0.8243], 40: [0.7172, 1.223], 50: [0.7212, 1.785], 60: [0.7195, 1.557], 70: [0.7346, 3.674]}
    "3": {static: [1.009, null], 30: [1.022, 1.229], 40: [1.016, 0.6844], 50: [1.032, 2.272], 60: [1.022, 1.291], 70: [1.036, 2.599]}
    "5": {static: [1.257, null], 30: [1.269, 0.9327], 40: [1.269, 0.9257], 50: [1.285, 2.172], 60: [1.272, 1.149], 70: [1.288, 2.416]}
    "7": {static: [1.023, null], 30: [1.03, 0.7224], 40: [1.032, 0.9183], 50: [1.048, 2.487], 60: [1.058, 3.481], 70: [1.044, 2.08]}
    "8": {static: [0.7367, null], 30: [0.7426, 0.8047], 40: [0.7456, 1.209], 50: [0.7463, 1.303], 60: [0.7482, 1.556], 70: [0.7386, 2.487]}
    "22": {static: [0.7085, null], 30: [0.7144, 0.8243], 40: [0.7172, 1.223], 50: [0.7212, 1.785], 60: [0.7195, 1.557], 70: [0.7346, 3.674]}
    "23": {static: [1.009, null], 30: [1.022, 1.229], 40: [1.016, 0.6844], 50: [1.032, 2.272], 60: [1.022, 1.291], 70: [1.036, 2.599]}
    "25": {static: [1.257, null], 30: [1.269, 0.9327], 40: [1.269, 0.9257], 50: [1.285, 2.172], 60: [1.272, 1.149], 70: [1.288, 2.416]}
    "27": {static: [1.023, null], 30: [1.03, 0.7224], 40: [1.032, 0.9183], 50: [1.048, 2.487], 60: [1.058, 3.481], 70: [1.044, 2.08]}
    "28": {static: [0.7367, null], 30: [0.7426, 0.8047], 40: [0.7456, 1.209], 50: [0.7463, 1.303], 60: [0.7482, 1.556], 70: [0.7386, 2.487]}
table_6:
  title: "Table 6. Analytical Impact Percentages for Member Stresses and Nodal Deflections in the Southern Pacific Bridge, for a Train of Four-Axle Vehicles (Two Locomotives and Four Cars) With a Wheel Suspension Stiffness of 7,000 Lb./In. for the Locomotives and 11,200 Lb./In. for the Cars. With Initial Vehicle Bounce and Roll Conditions."
  bridge: devils_river
  initial_conditions: bounce_roll
  units: {members: psi, nodes: in}
  columns: {static: "MAX. STATIC: [larger extreme, the opposite extreme printed in parentheses or null]",
            30 .. 70: "SPEED (mph): [DYNAMIC STRESS or deflection, % IMPACT (null where printed ---)]"}
  signs: {members: tension +, nodes: deflection down +}
  members:
    "5": {static: [5470, null], 30: [5757, 5.249], 40: [6325, 15.63], 50: [5974, 9.223], 60: [6167, 12.75], 70: [6333, 15.78]}
    "11": {static: [-4070, null], 30: [-4272, 4.945], 40: [-4780, 17.43], 50: [-4363, 7.196], 60: [-4790, 17.67], 70: [-4552, 11.82]}
    "14": {static: [-4853, null], 30: [-5029, 3.624], 40: [-5636, 16.12], 50: [-5395, 11.17], 60: [-5461, 12.53], 70: [-5673, 16.89]}
    "21": {static: [2613, null], 30: [2866, 9.694], 40: [3321, 27.09], 50: [2883, 10.35], 60: [3201, 22.49], 70: [2560, null]}
    "30": {static: [4811, -323], 30: [-351, 8.529], 40: [5382, 11.87], 50: [5417, 12.61], 60: [4819, 0.17], 70: [5703, 18.55]}
    "42": {static: [5470, null], 30: [5736, 4.876], 40: [6217, 13.67], 50: [6474, 18.35], 60: [5847, 6.908], 70: [6103, 11.58]}
    "48": {static: [-4070, null], 30: [-4276, 5.042], 40: [-4602, 13.06], 50: [-4718, 15.92], 60: [-4386, 7.759], 70: [-4443, 9.142]}
    "51": {static: [-4853, null], 30: [-5038, 3.812], 40: [-5642, 16.26], 50: [-5622, 15.85], 60: [-5184, 6.816], 70: [-5532, 13.99]}
    "58": {static: [2613, null], 30: [3076, 17.73], 40: [3394, 29.87], 50: [3302, 26.36], 60: [3342, 27.89], 70: [2635, 0.8523]}
    "67": {static: [4811, -323], 30: [-361, 11.56], 40: [5523, 14.8], 50: [-356, 10.03], 60: [5027, 4.508], 70: [5662, 17.69]}
  nodes:
    "2": {static: [0.7085, null], 30: [0.7499, 5.839], 40: [0.8102, 14.36], 50: [0.785, 10.79], 60: [0.8033, 13.38], 70: [0.8312, 17.32]}
    "3": {static: [1.009, null], 30: [1.069, 5.882], 40: [1.166, 15.53], 50: [1.072, 6.23], 60: [1.163, 15.18], 70: [1.159, 14.81]}
    "5": {static: [1.257, null], 30: [1.33, 5.787], 40: [1.436, 14.17], 50: [1.357, 7.909], 60: [1.417, 12.68], 70: [1.443, 14.75]}
    "7": {static: [1.023, null], 30: [1.075, 5.129], 40: [1.188, 16.16], 50: [1.092, 6.746], 60: [1.124, 9.905], 70: [1.174, 14.77]}
    "8": {static: [0.7367, null], 30: [0.7586, 2.977], 40: [0.8559, 15.17], 50: [0.7927, 7.599], 60: [0.8021, 8.879], 70: [0.8269, 12.24]}
    "22": {static: [0.7085, null], 30: [0.7348, 3.703], 40: [0.8223, 16.06], 50: [0.8202, 15.77], 60: [0.7455, 5.221], 70: [0.822, 16.01]}
    "23": {static: [1.009, null], 30: [1.044, 3.38], 40: [1.128, 11.76], 50: [1.187, 17.56], 60: [1.068, 5.796], 70: [1.114, 10.34]}
    "25": {static: [1.257, null], 30: [1.314, 4.5], 40: [1.427, 13.47], 50: [1.49, 18.53], 60: [1.332, 5.916], 70: [1.393, 10.79]}
    "27": {static: [1.023, null], 30: [1.054, 3.084], 40: [1.172, 14.57], 50: [1.185, 15.89], 60: [1.096, 7.151], 70: [1.118, 9.372]}
    "28": {static: [0.7367, null], 30: [0.7605, 3.228], 40: [0.8364, 13.53], 50: [0.8448, 14.67], 60: [0.7886, 7.042], 70: [0.8101, 9.962]}
table_7:
  title: "Table 7. Impact Percentages - A Comparison Between Analytical Results, Test Values and A.R.E.A. - Specified Limits."
  columns: {max_analytical: "MAXIMUM ANALYTICAL IMPACT -PERCENT", area: "TOTAL A.R.E.A. SPECIFICATION IMPACT -PERCENT",
            max_test: "MAXIMUM TEST (RECORDED) IMPACT -PERCENT"}
  priest_river:
    bottom_chord: {max_analytical: 12.14, area: 24.7, max_test: 13.8}   # BOTTOM CHORD
    top_chord: {max_analytical: 9.47, area: 24.7, max_test: 5.4}   # TOP CHORD
    hanger: {max_analytical: 24.59, area: 44.0, max_test: 14.9}   # HANGERS
    diagonal: {max_analytical: 20.25, area: 24.7, max_test: 6.2}   # DIAGONALS
    end_post: {max_analytical: 12.0, area: 24.7, max_test: 11.5}   # END POSTS
  devils_river:
    bottom_chord: {max_analytical: 18.35, area: 22.8, max_test: 16.8}   # BOTTOM CHORD
    top_chord: {max_analytical: 16.9, area: 22.8, max_test: 9.0}   # TOP CHORD
    hanger: {max_analytical: 29.87, area: 42.8, max_test: 33.2}   # HANGERS
    diagonal: {max_analytical: 18.55, area: 22.8, max_test: 8.9}   # DIAGONALS
    end_post: {max_analytical: 17.67, area: 22.8, max_test: 10.1}   # END POSTS
section_5:
  speeds_mph: [30, 40, 50, 60, 70]
  suspension_stiffness_lbf_per_in: {locomotive: 7000, car: 11200}
  initial_conditions: {bounce_in: 0.5, roll_rad: 0.04}
  model_trains: {priest_river: {locomotives: 2, cars: 2}, devils_river: {locomotives: 2, cars: 4}}
section_4_1:
  priest_river: {span_ft: 200, panels: 8, panel_ft: 25, truss_spacing: "19 ft, 4 in", stringer_spacing: "7 ft, 6 in"}
  devils_river: {span_ft: 300, truss_spacing_ft: 22, stringer_spacing_ft: 7, transverse_beams: "2 ft, 6 in"}
section_4_3:
  # "Measured values for hangers, which included bending, were about 40 to 50% higher than the calculated values."
  hangers_measured_above_calculated_pct: [40, 50]
# §5.1.1 (members) and §5.1.2 (nodes): "Minimum impact of A% at S mph to maximum impact of B% at T mph,
# with a median value of C%", per bridge, initial conditions and member kind (node group).
# columns: min [value %, [speeds mph]], max [value %, [speeds mph]], median %.
section_5_1_1:
  priest_river:
    none:
      bottom_chord: {min: [0.78, [30]], max: [2.23, [50]], median: 1.24}
      top_chord: {min: [1.26, [30]], max: [3.29, [50]], median: 2.31}
      hanger: {min: [5.77, [30]], max: [12.02, [60]], median: 8.92}
      diagonal: {min: [2.26, [60]], max: [8.25, [40]], median: 5.13}
      end_post: {min: [3.07, [30]], max: [5.11, [50]], median: 3.84}
    bounce_roll:
      bottom_chord: {min: [3.53, [70]], max: [12.14, [30]], median: 6.56}
      top_chord: {min: [3.8, [60]], max: [9.47, [30]], median: 7.25}
      hanger: {min: [4.76, [50]], max: [24.59, [40]], median: 11.99}
      diagonal: {min: [2.34, [60]], max: [20.25, [30]], median: 10.25}
      end_post: {min: [1.81, [70]], max: [12.0, [40]], median: 6.54}
  devils_river:
    none:
      bottom_chord: {min: [0.87, [40]], max: [2.6, [70]], median: 1.61}
      top_chord: {min: [1.61, [40]], max: [5.3, [60]], median: 3.1}
      hanger: {min: [7.63, [30]], max: [19.16, [60]], median: 13.2}
      diagonal: {min: [2.95, [60]], max: [7.25, [50]], median: 4.18}
      end_post: {min: [1.61, [40]], max: [5.3, [60]], median: 3.1}
    bounce_roll:
      bottom_chord: {min: [4.87, [30]], max: [18.35, [50]], median: 11.4}
      top_chord: {min: [3.62, [30]], max: [16.9, [70]], median: 11.7}
      hanger: {min: [0.85, [70]], max: [29.87, [40]], median: 19.1}
      diagonal: {min: [0.17, [60]], max: [18.55, [70]], median: 11.0}
      end_post: {min: [4.9, [30]], max: [17.67, [60]], median: 11.0}
section_5_1_2:
  priest_river:
    none:
      "2": {min: [1.12, [30]], max: [3.9, [70]], median: 2.48}
      "4": {min: [1.21, [30]], max: [3.13, [50]], median: 1.92}
    bounce_roll:
      "2": {min: [4.3, [60]], max: [12.01, [70]], median: 8.0}
      "4": {min: [4.0, [60]], max: [10.13, [30]], median: 6.82}
  devils_river:
    none:
      "2": {min: [0.25, [70]], max: [3.67, [70]], median: 1.42}
      "3": {min: [0.68, [40]], max: [3.48, [60]], median: 1.78}
      "5": {min: [0.93, [30, 40]], max: [2.42, [70]], median: 1.52}
    bounce_roll:
      "2": {min: [2.98, [30]], max: [17.32, [70]], median: 10.74}
      "3": {min: [3.1, [30]], max: [17.56, [50]], median: 10.5}
      "5": {min: [4.5, [30]], max: [18.53, [50]], median: 10.9}
# Conclusion 1 (§6): where the maximum impact of each kind occurred (mph), and its words.
conclusion_1:
  priest_river:
    none:
      speeds: {bottom_chord: [50], top_chord: [50], end_post: [50], hanger: [60], diagonal: [40]}
      text: "The maximum impact value for the bottom chord, top chord and end posts occurred at 50 mph. For hangers and diagonals this value occurred at 60 mph and 40 mph, respectively."
    bounce_roll:
      speeds: {bottom_chord: [30], top_chord: [30, 70], hanger: [40], diagonal: [30], end_post: [40]}
      text: "Maximum impact values occurred at 30 mph (gradually decreasing with an increase in speed) for the bottom chord, at 30 and 70 mph for the top chord, at 40 mph for the hangers, at 30 mph (with comparable value at 70 mph) for the diagonals and at 40 mph (gradually decreasing with increase in speed) for the end posts."
  devils_river:
    none:
      speeds: {bottom_chord: [70], top_chord: [70], hanger: [60], diagonal: [50], end_post: [60]}
      text: "Impact seemed to gradually increase to a maximum value at 70 mph, for both the bottom chord and top chord. For hangers, the maximum value occurred at 60 mph; however at 50 mph the value of impact was quite comparable with the maximum value. For diagonals and end posts, maximum values occurred at 50 mph and 60 mph, respectively."
    bounce_roll:
      speeds: {bottom_chord: [50], top_chord: [40], hanger: [40], diagonal: [40], end_post: [40, 60]}
      text: "Maximum impact values occurred at 50 mph for the bottom chord, at 40 mph (with comparable value at 50 mph) for the top chord, at 40 mph for the hangers, at 40 mph (impact value at 70 mph being greater) for the diagonals and at 40 and 60 mph (with comparable value at 50 mph) for the end posts."
# §5.2.1 / §5.2.2: the model values' share of the AREA limits (%), test values above the model (test as
# % of model), and the "differences" between model and test (%).
section_5_2:
  priest_river: {model_of_limit: 68, test_of_model: {bottom_chord: 114}, differences: {top_chord: 75, hanger: 65, end_post: 4, diagonal: 171}}
  devils_river: {model_of_limit: 81, test_of_model: {hanger: 111}, differences: {diagonal: 108}}
# Conclusion 3: the kinds whose test maximum exceeded the model's maxima.
conclusion_3: {exceptions: {priest_river: [bottom_chord], devils_river: [hanger]}}
