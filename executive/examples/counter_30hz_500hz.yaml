# The executive's example: a 500 Hz and a 30 Hz source feeding sinks over fifo and latest
# channels, 2 s of simulated time (lockstep, reproducible), with the test plugins. Try: kestrel run executive/examples/counter_30hz_500hz.yaml --clock real --workers 2
name: counter_30hz_500hz
clock: sim
duration_s: 2.0
workers: 2
shared_params:
  seed: 7
tasks:
  - name: fast_source          # 500 Hz: 1 random sample per job
    plugin: counter_source
    rate_hz: 500
    worker: 0
    params: {mode: random}
  - name: slow_source          # 30 Hz: counting, 3 samples per job
    plugin: counter_source
    rate_hz: 30
    worker: 1
    params: {per_job: 3}
  - name: relay                # 30 Hz, 3 ms after the frame start, 5 ms budget
    plugin: relay
    rate_hz: 30
    offset_ms: 3
    deadline_ms: 5
    worker: 1
  - name: frame_sink           # 30 Hz: every 500 Hz sample (about 17 per frame), in order
    plugin: checksum_sink
    rate_hz: 30
    offset_ms: 10
    priority: 1
    worker: 1
  - name: relay_sink           # 30 Hz: what the relay forwarded
    plugin: checksum_sink
    rate_hz: 30
    offset_ms: 10
    worker: 1
  - name: sampler              # 500 Hz: samples the newest 30 Hz value
    plugin: checksum_sink
    rate_hz: 500
    worker: 0
    params: {read: latest}
channels:
  - {from: fast_source.out, to: frame_sink.in, kind: fifo, capacity: 64}
  - {from: slow_source.out, to: relay.in, kind: fifo, capacity: 16}
  - {from: relay.out, to: relay_sink.in, kind: fifo, capacity: 16}
  - {from: slow_source.out, to: sampler.in, kind: latest}
