name: duration_1e10
clock: sim
duration_s: 1e10
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 10
