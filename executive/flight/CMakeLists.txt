# The flight tools library kestrel_flight, beside the `kestrel` program (executive/cli/):
# reading a run folder, the flight summary and pictures (insets found by models/collision,
# written by a zlib PNG writer), the `kestrel run` flight set-up, the `kestrel eval` sweeps
# and plots, the `kestrel budget` measurement, the MCAP export of a run (`kestrel export
# --format mcap`). A composition-root library like the program: it includes the executive
# and models/, never a plugin header (plugins/messages/ aside). Tests link it without the
# program.
kestrel_library(kestrel_flight
  SOURCES run_folder.cpp summary.cpp pictures.cpp png_writer.cpp run_setup.cpp
          eval_sweep.cpp eval_plots.cpp budget.cpp replay_setup.cpp mcap_writer.cpp
          mcap_export.cpp
  DEPS kestrel_executive kestrel_scene kestrel_sequence kestrel_collision kestrel_trajectory
       kestrel_run_log kestrel_opencv ZLIB::ZLIB yaml-cpp Eigen3::Eigen)
kestrel_embed_text(kestrel_flight ${CMAKE_CURRENT_SOURCE_DIR}/pictures.yaml
                   kestrel_flight_pictures_yaml)
target_compile_definitions(kestrel_flight PRIVATE KESTREL_SOURCE_DIR="${KESTREL_ROOT}")
