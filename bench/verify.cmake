# kestrel verify / collision monitor: samples per second against a 200-tree forest.
kestrel_bench(bench_verify SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_verify.cpp DEPS kestrel_collision)
