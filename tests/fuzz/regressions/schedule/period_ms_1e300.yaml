name: s
clock: sim
duration_s: 1
tasks:
  - name: source
    plugin: counter_source
    period_ms: 1e300
