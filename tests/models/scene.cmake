kestrel_test(scene_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/scene_test.cpp ${CMAKE_CURRENT_LIST_DIR}/scene_procedural_test.cpp
             ${CMAKE_CURRENT_LIST_DIR}/scene_import_test.cpp ${CMAKE_CURRENT_LIST_DIR}/scene_tessellate_test.cpp
             DEPS kestrel_scene TIMEOUT 120)
