name: rate_1e-10
clock: sim
duration_s: 1
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 1e-10
