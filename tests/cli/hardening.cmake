# Bounded inputs end to end: every case of the hardening issue (huge numbers, spans,
# flags, duplicate keys, deep YAML, meshes assimp cannot take, deep or long URDF) is
# refused with exit 2 and a message naming file, line and key (tests/cli/hardening.sh).
if(TARGET kestrel AND TARGET kestrel_scene)
  add_test(NAME cli_hardening
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/hardening.sh $<TARGET_FILE:kestrel> ${KESTREL_ROOT})
  set_tests_properties(cli_hardening PROPERTIES TIMEOUT 120 LABELS cli)
endif()
