# The simulated depth camera: renderer vs analytic and FCL distances, plugin ports, noise.
kestrel_test(camera_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/camera_test.cpp
             DEPS kestrel_camera_plugin kestrel_scene kestrel_messages fcl TIMEOUT 120)
