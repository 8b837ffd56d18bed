# `kestrel budget` test: a task that busy-waits 3 ms per job against a 2 ms deadline.
name: over_budget
clock: sim
duration_s: 0.2
tasks:
  - {name: slow, plugin: slow_task, rate_hz: 100, deadline_ms: 2, params: {busy_us: 3000}}
