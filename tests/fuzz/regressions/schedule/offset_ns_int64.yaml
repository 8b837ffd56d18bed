name: s
clock: sim
duration_s: 1
tasks:
  - name: source
    plugin: counter_source
    rate_hz: 10
    offset_ns: 9223372036854775807
