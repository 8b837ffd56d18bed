# The flight helpers of the `kestrel` program: run-folder readers and pictures.
if(TARGET kestrel_eval)
  kestrel_test(test_flight_pictures SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_pictures_test.cpp
               DEPS kestrel_eval kestrel_opencv)
endif()
if(TARGET kestrel_eval)
  kestrel_test(test_flight_summary SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_summary_test.cpp DEPS kestrel_eval)
endif()
