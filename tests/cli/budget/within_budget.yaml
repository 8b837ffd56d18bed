# `kestrel budget` test: a task that busy-waits 0.1 ms per job against a 100 ms deadline
# (a margin no load on a shared machine eats).
name: within_budget
clock: sim
duration_s: 0.5
tasks:
  - {name: quick, plugin: slow_task, rate_hz: 10, deadline_ms: 100, params: {busy_us: 100}}
