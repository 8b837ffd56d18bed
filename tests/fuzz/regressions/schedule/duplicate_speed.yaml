name: s
clock: sim
duration_s: 1
shared_params:
  speed_mps: 6.78
  speed_mps: 3
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 10
