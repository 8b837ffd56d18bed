kestrel_test(point_mass_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/point_mass_test.cpp DEPS kestrel_point_mass)
