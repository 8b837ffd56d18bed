# The base layer's JSON (executive/base/json.hpp): write, read back, errors.
kestrel_test(executive_json_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/json_test.cpp DEPS kestrel_base)
