name: seed
clock: sim
duration_s: 2
workers: 2
realtime: {fifo_priority: 0, mlockall: false, cpu_affinity: [0, 1], dispatcher_cpu: -1}
shared_params: {seed: 7}
tasks:
  - {name: a, plugin: counter_source, rate_hz: 500, worker: 0, params: {mode: random}}
  - {name: b, plugin: checksum_sink, period_ms: 33.3, offset_ns: 1000, deadline_ms: 5, priority: 2, worker: 1}
channels:
  - {from: a.out, to: b.in, kind: fifo, capacity: 64}
