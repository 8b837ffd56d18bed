# What a logged flight can be (models/trajectory/plausibility.hpp): `kestrel verify` refuses
# a trajectory outside these bounds before any verdict, since it was almost surely read with
# the wrong units or columns. Not from the paper: bounds no quadrotor flight log reaches.
max_speed_mps: 100.0          # speed implied by two consecutive samples (racing quads ~50 m/s)
max_sample_rate_hz: 5000.0    # median sample rate (IMU-rate logs reach 1 kHz)
min_sample_rate_hz: 0.01      # median sample rate (one sample per 100 s)
max_duration_s: 86400.0       # first to last sample: one day
