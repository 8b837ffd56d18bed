name: s
clock: sim
duration_s: 1
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 1e-10
