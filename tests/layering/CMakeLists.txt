# The dependency rules of docs/CONTRIBUTING.md as tests: the tree follows them, and the
# check refuses each broken rule.
add_test(NAME layering COMMAND ${KESTREL_ROOT}/tools/check_layering.sh ${KESTREL_ROOT})
add_test(NAME layering_refuses_broken_rules
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/broken_tree.sh ${KESTREL_ROOT}/tools/check_layering.sh)
