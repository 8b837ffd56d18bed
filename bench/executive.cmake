# bench_executive: channel throughput/latency across two threads (vs a mutex + deque) and
# the scheduler's overhead per job. Numbers and the command: docs/executive.md.
kestrel_bench(bench_executive
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_executive.cpp
  DEPS kestrel_executive Threads::Threads)
