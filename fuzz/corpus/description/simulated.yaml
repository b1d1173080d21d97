kinfuse_recording: 1
body: {height_m: 1.78, mass_kg: 74}
reference_world: optical
segments:
  l_foot: {imu: l_foot, insole: l_foot, q_si: [1, 0, 0, 0]}
  r_shank: {imu: r_shank}
