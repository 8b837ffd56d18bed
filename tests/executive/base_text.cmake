# Text a user reads, from the base layer: times shown the same way everywhere
# (executive/base/time_format.hpp) and messages without raw bytes (printable.hpp).
kestrel_test(executive_time_format_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/time_format_test.cpp
             DEPS kestrel_base)
kestrel_test(executive_printable_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/printable_test.cpp
             DEPS kestrel_base)
