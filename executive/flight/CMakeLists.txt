# The flight tools library kestrel_flight, beside the `kestrel` program (executive/cli/):
# reading a run folder, the flight summary and pictures (with a zlib PNG writer), the
# `kestrel run` flight set-up, the `kestrel eval` sweeps and plots, the `kestrel budget`
# measurement, the MCAP export of a run (`kestrel export --format mcap`). A composition-root library like the program: it includes the executive and
# models/, never a plugin header (plugins/messages/ aside). Tests link it without the program.
kestrel_library(kestrel_flight
  SOURCES run_folder.cpp summary.cpp pictures.cpp png_writer.cpp run_setup.cpp
          eval_sweep.cpp eval_plots.cpp budget.cpp mcap_writer.cpp mcap_export.cpp
  DEPS kestrel_executive kestrel_scene kestrel_trajectory kestrel_opencv ZLIB::ZLIB yaml-cpp
       Eigen3::Eigen)
target_compile_definitions(kestrel_flight PRIVATE KESTREL_SOURCE_DIR="${KESTREL_ROOT}")
