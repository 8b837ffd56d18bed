# The example modules under the installed `kestrel`: 1 s of simulated time, a 100 Hz source
# feeding a 10 Hz sum. Run from the build folder (module paths are relative to the current
# directory): cd build && kestrel run ../ticks.yaml
# The sum's last job (905 ms) sees source jobs 0..89 (job k's value is visible at its
# deadline, 10 (k + 1) ms): items 90, sum 3 * (0 + 1 + ... + 89) = 12015.
name: ticks
clock: sim
duration_s: 1.0
modules: [./tick_source.so, ./tick_sum.so]
tasks:
  - {name: source, plugin: tick_source, rate_hz: 100, params: {step: 3}}
  - {name: sum, plugin: tick_sum, rate_hz: 10, offset_ms: 5}
channels:
  - {from: source.out, to: sum.in, kind: fifo, capacity: 16}
