# speed_mps twice: yaml-cpp kept the first; --speed 3 then made summary.json say 3 m/s
# while the vehicle flew the first value.
name: duplicate_speed
clock: sim
duration_s: 1
shared_params:
  speed_mps: 6.78
  seed: 1
  speed_mps: 3
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 10
