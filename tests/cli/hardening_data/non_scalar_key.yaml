name: non_scalar_key
clock: sim
duration_s: 1
[a, b]: 1
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 10
