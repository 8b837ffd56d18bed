# One style: every C++ file as .clang-format says (make format fixes it).
add_test(NAME format COMMAND ${KESTREL_ROOT}/tools/format.sh --check ${KESTREL_ROOT})
