# Fuzz targets for every reader that takes a file (docs/fuzzing.md). Each target source
# builds two ways:
# - always: fuzz_<reader>_replay (replay_main.cpp, any compiler), which ctest runs on the
#   reader's corpus (small files in the repo, the real data under KESTREL_DATA_DIR read in
#   place) and every crash reproducer in regressions/<reader>/, plus a fixed number of
#   deterministic mutations of each (label fuzz);
# - with KESTREL_FUZZ=ON (clang): fuzz_<reader>, a libFuzzer binary (`make fuzz`).
set(_fz ${CMAKE_CURRENT_SOURCE_DIR})
set(_cli ${KESTREL_ROOT}/tests/cli)
set(_data ${KESTREL_DATA_DIR})

set(_deps_scene kestrel_scene kestrel_collision)
set(_deps_schedule kestrel_executive)
set(_deps_params kestrel_base)
set(_deps_trajectory kestrel_trajectory kestrel_collision)
set(_deps_urdf kestrel_scene kestrel_collision)
set(_deps_sdf kestrel_scene)
set(_deps_mesh kestrel_scene)
set(_deps_ulog kestrel_ulog kestrel_trajectory)

# The corpus of each reader: folders or files, read where they are (never copied).
set(_corpus_scene ${_cli}/verify_data ${_cli}/hardening_data ${_cli}/verify_data/run_clean)
set(_corpus_schedule ${KESTREL_ROOT}/executive/examples ${_cli}/hardening_data)
file(GLOB _plugin_params ${KESTREL_ROOT}/plugins/*/*.yaml)
set(_corpus_params ${KESTREL_ROOT}/models/params ${KESTREL_ROOT}/executive/examples ${_plugin_params})
set(_corpus_trajectory ${_cli}/verify_data ${_cli}/hardening_data ${_data}/traj_euroc
    ${_data}/traj_uzh_fpv ${_data}/tum_fr1_rpy_48/groundtruth.txt
    ${_data}/tum_fr3_cabinet_kf58/truth_cam_poses.txt)
set(_corpus_urdf ${_cli}/hardening_data ${_data}/env_forest/aerial_gym_trees)
set(_corpus_sdf ${_data}/env_forest/px4_forest.sdf)
set(_corpus_mesh ${_cli}/hardening_data)
set(_corpus_ulog ${_data}/px4_ulog)

set(KESTREL_FUZZ_READERS scene schedule params trajectory urdf sdf mesh ulog)
set(KESTREL_FUZZ_READERS ${KESTREL_FUZZ_READERS} PARENT_SCOPE)
if(KESTREL_FUZZ)
  add_custom_target(kestrel_fuzz_targets)
endif()
foreach(r ${KESTREL_FUZZ_READERS})
  if(NOT KESTREL_FUZZ)
    add_executable(fuzz_${r}_replay ${_fz}/fuzz_${r}.cpp ${_fz}/replay_main.cpp)
    target_compile_options(fuzz_${r}_replay PRIVATE ${KESTREL_WARNINGS})
    target_include_directories(fuzz_${r}_replay PRIVATE ${KESTREL_ROOT})
    target_link_libraries(fuzz_${r}_replay PRIVATE ${_deps_${r}})
    add_test(NAME fuzz_${r}
             COMMAND fuzz_${r}_replay --mutations 100 ${_fz}/seeds/${r} ${_fz}/regressions/${r}
                     ${_corpus_${r}})
    set_tests_properties(fuzz_${r} PROPERTIES TIMEOUT 300 LABELS fuzz)
  else()
    add_executable(fuzz_${r} ${_fz}/fuzz_${r}.cpp)
    target_include_directories(fuzz_${r} PRIVATE ${KESTREL_ROOT})
    target_link_libraries(fuzz_${r} PRIVATE ${_deps_${r}})
    target_link_options(fuzz_${r} PRIVATE -fsanitize=fuzzer)
    add_dependencies(kestrel_fuzz_targets fuzz_${r})
  endif()
  # The corpus as libFuzzer takes it (folders): one line per path, for tools/fuzz.sh.
  string(REPLACE ";" "\n" _lines "${_fz}/seeds/${r};${_fz}/regressions/${r};${_corpus_${r}}")
  file(WRITE ${CMAKE_BINARY_DIR}/fuzz/${r}.corpus "${_lines}\n")
endforeach()
