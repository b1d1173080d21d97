defaults: &d {filter: mekf, filter_params: {acc_noise: 0.5}}
segments:
  body: {imu: stick, model: rigid, <<: *d}
