kestrel_test(dynamics_plugin_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/dynamics_test.cpp DEPS kestrel_plugin_dynamics)
