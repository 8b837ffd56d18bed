# PX4 ULog reader (docs/logs.md): the file format, PX4 events, pyulog-layout reports.
# liblzma and nlohmann-json decode the event definitions a PX4 log embeds (xz-compressed JSON).
find_package(LibLZMA REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
kestrel_library(kestrel_ulog
  SOURCES ulog.cpp px4_events.cpp python_format.cpp ulog_report.cpp
  DEPS kestrel_base LibLZMA::LibLZMA nlohmann_json::nlohmann_json)
