# `kestrel replay` in-process: the shipped replay schedule on the real TUM RGB-D and 7-Scenes
# sequences, commands within their limits and every plan checked against its frame's
# full-resolution point cloud by brute force.
set(KESTREL_REPLAY_TEST_PLUGINS kestrel_sequence_plugin kestrel_perception_plugin
    kestrel_mpc_plugin kestrel_logger_plugin)
kestrel_test(replay_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/replay_test.cpp
             DEPS ${KESTREL_REPLAY_TEST_PLUGINS} kestrel_sequence kestrel_messages
                  kestrel_opencv_imgcodecs TIMEOUT 120)
