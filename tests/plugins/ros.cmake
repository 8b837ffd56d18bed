# The `ros` plugin (plugins/ros): built only with ROS 1 installed (plugins/ros/CMakeLists.txt).
if(KESTREL_HAVE_ROS)
  kestrel_test(ros_test SOURCES ros_test.cpp ${KESTREL_ROOT}/plugins/ros/ros_types.cpp
                               ${KESTREL_ROOT}/plugins/ros/ros_link.cpp
               DEPS kestrel_messages kestrel_ros_msgs_cpp)
  # ROS 1 message headers need C++17 (plugins/ros/CMakeLists.txt).
  set_target_properties(ros_test PROPERTIES CXX_STANDARD 17)
  # kestrel_base asks for C++20 (a PUBLIC compile feature); a source's own -std comes last
  # on the command line and wins.
  set_source_files_properties(ros_test.cpp ${KESTREL_ROOT}/plugins/ros/ros_types.cpp
                              ${KESTREL_ROOT}/plugins/ros/ros_link.cpp
                              PROPERTIES COMPILE_OPTIONS "-std=c++17")
  # Real ROS on loopback: a master, `rosbag play`, Kestrel's vehicle_ros.yaml, a rospy checker.
  foreach(scenario tum 7scenes mismatch)
    add_test(NAME ros_loopback_${scenario}
             COMMAND ${KESTREL_ROOT}/tests/plugins/ros/loopback_test.sh ${CMAKE_BINARY_DIR}
                     ${KESTREL_ROOT} ${KESTREL_DATA_DIR} ${scenario})
    set_tests_properties(ros_loopback_${scenario} PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77
                         LABELS ros RUN_SERIAL TRUE)
  endforeach()
  # `kestrel verify FLIGHT.bag --topic T` (models/rosbag_trajectory).
  add_test(NAME ros_verify_bag
           COMMAND ${KESTREL_ROOT}/tests/plugins/ros/verify_bag_test.sh ${CMAKE_BINARY_DIR}
                   ${KESTREL_DATA_DIR})
  set_tests_properties(ros_verify_bag PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77 LABELS ros)
  # `kestrel replay FLIGHT.bag --depth T --pose T` against the direct replay (docs/replay.md).
  add_test(NAME ros_replay_bag
           COMMAND ${KESTREL_ROOT}/tests/plugins/ros/replay_bag_test.sh ${CMAKE_BINARY_DIR}
                   ${KESTREL_DATA_DIR})
  set_tests_properties(ros_replay_bag PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77 LABELS ros)
endif()
