# MPC: NLP derivatives, planner scenarios (solver core), plugin via hand-fed ports.
if(TARGET kestrel_mpc)
  # bench/multiple_shooting_nlp.cpp: the reference form of the NLP (test and bench only,
  # not part of the flight library kestrel_mpc).
  kestrel_test(mpc_nlp_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mpc_nlp_test.cpp
               ${KESTREL_ROOT}/bench/multiple_shooting_nlp.cpp DEPS kestrel_mpc)
  if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/mpc_planner_test.cpp)
    kestrel_test(mpc_planner_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mpc_planner_test.cpp DEPS kestrel_mpc)
  endif()
  kestrel_test(dense_ma27_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/dense_ma27_test.cpp DEPS kestrel_mpc)
  kestrel_test(stage_hessian_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/stage_hessian_test.cpp DEPS kestrel_mpc)
  if(TARGET kestrel_mpc_plugin AND EXISTS ${CMAKE_CURRENT_LIST_DIR}/mpc_plugin_test.cpp)
    kestrel_test(mpc_plugin_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mpc_plugin_test.cpp
                 DEPS kestrel_mpc_plugin kestrel_mpc kestrel_obstacle_map kestrel_quadrotor)
  endif()
endif()
if(TARGET kestrel_mpc)
  kestrel_test(mpc_escape_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mpc_escape_test.cpp DEPS kestrel_mpc)
endif()
