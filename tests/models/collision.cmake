kestrel_test(collision_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/collision_test.cpp DEPS kestrel_collision)
kestrel_test(collision_real_flights_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/collision_real_flights_test.cpp
             DEPS kestrel_collision kestrel_trajectory)
kestrel_test(track_placement_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/track_placement_test.cpp
             DEPS kestrel_collision)
