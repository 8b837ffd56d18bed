// kestrel export: a run or a trajectory file in a format other tools read (docs/logs.md).
//
//   kestrel export RUN_DIR|TRAJECTORY --format tum|euroc|csv [-o FILE] [--input-format F]
//                  [--topic NAME]
//   kestrel export RUN_DIR --format mcap -o FILE.mcap [--depth-images]   (Foxglove)
//
// TRAJECTORY is anything `kestrel verify` reads (kestrel CSV, TUM, EuRoC, PX4 ULog). The
// output goes to FILE or stdout; notes about the input go to stderr. Exit 0, 2 bad input.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "executive/base/error.hpp"
#include "executive/cli/commands.hpp"
#include "executive/flight/mcap_export.hpp"
#include "models/trajectory/trajectory.hpp"
#include "models/trajectory/trajectory_export.hpp"

namespace kestrel::cli {
namespace {

namespace km = kestrel::models;

struct ExportOptions {
  std::string input;
  std::string format;
  std::string output;
  std::string input_format = "auto";
  std::string topic;
  bool depth_images = false;
};

km::TrajectoryFormat output_format(const std::string& name) {
  if (name == "tum") return km::TrajectoryFormat::kTum;
  if (name == "euroc") return km::TrajectoryFormat::kEuroc;
  if (name == "csv" || name == "kestrel") return km::TrajectoryFormat::kKestrel;
  throw ConfigError("export: --format must be tum, euroc, csv or mcap (got '" + name + "')");
}

// A run folder as a Foxglove MCAP log (executive/flight/mcap_export.hpp).
int run_export_mcap(const ExportOptions& o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(o.input, ec))
    throw ConfigError("export: --format mcap exports a run folder (got '" + o.input + "')");
  if (o.output.empty())
    throw ConfigError("export: --format mcap writes a binary file: give it with -o FILE.mcap");
  flight::McapExportOptions options;
  options.depth_images = o.depth_images;
  const flight::McapExport mcap = flight::export_run_mcap(o.input, options);
  for (const auto& note : mcap.notes)
    std::fprintf(stderr, "kestrel: %s: note: %s\n", o.input.c_str(), note.c_str());
  std::ofstream out(o.output, std::ios::binary);
  out << mcap.bytes;
  if (!out) throw ConfigError(o.output + ": cannot write the MCAP file");
  std::string topics;
  for (const auto& t : mcap.topics)
    topics += (topics.empty() ? "" : ", ") + t.topic + " " + std::to_string(t.messages);
  std::fprintf(stderr, "kestrel: wrote %s (mcap, %llu messages in %u chunks: %s)\n",
               o.output.c_str(), static_cast<unsigned long long>(mcap.messages), mcap.chunks,
               topics.c_str());
  return 0;
}

int run_export(const ExportOptions& o) {
  namespace fs = std::filesystem;
  if (o.format == "mcap") return run_export_mcap(o);
  if (o.depth_images) throw ConfigError("export: --depth-images needs --format mcap");
  const km::TrajectoryFormat format = output_format(o.format);
  std::string path = o.input;
  std::error_code ec;
  const bool run_folder = fs::is_directory(o.input, ec);
  if (run_folder) path = (fs::path(o.input) / "trajectory.csv").string();
  if (!fs::exists(path, ec)) throw ConfigError(path + ": no such run folder or trajectory file");
  const km::Trajectory trajectory =
      km::load_trajectory(path, km::trajectory_format_from_name(o.input_format),
                          km::TrajectoryReadOptions{o.topic, run_folder});
  const std::string text = km::format_trajectory(trajectory, format);
  for (const auto& note : trajectory.notes)
    std::fprintf(stderr, "kestrel: %s: note: %s\n", path.c_str(), note.c_str());
  if (!trajectory.has_orientation)
    std::fprintf(stderr, "kestrel: %s: note: no orientation in the input; identity written\n",
                 path.c_str());
  if (o.output.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return 0;
  }
  std::ofstream out(o.output, std::ios::binary);
  out << text;
  if (!out) throw ConfigError(o.output + ": cannot write the exported trajectory");
  std::fprintf(stderr, "kestrel: wrote %s (%s, %zu samples)\n", o.output.c_str(), o.format.c_str(),
               trajectory.samples.size());
  return 0;
}

}  // namespace

Command add_export_command(CLI::App& app) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export",
      "Write a run's or a log's trajectory as TUM, EuRoC or kestrel CSV (evo reads them), or a "
      "run as an MCAP log for Foxglove");
  sub->add_option("input", options->input,
                  "RUN_DIR (its trajectory.csv) or a trajectory file (kestrel CSV, TUM, EuRoC, "
                  "PX4 ULog)")
      ->required();
  sub->add_option("--format", options->format,
                  "Output format: tum|euroc|csv, or mcap (a run folder as a Foxglove log)")
      ->required();
  sub->add_flag("--depth-images", options->depth_images,
                "mcap: add the run's depth images (depth.bin, recorded with --set "
                "logger.depth_every_n=N)");
  sub->add_option("-o,--output", options->output, "Output file (default stdout)");
  sub->add_option("--input-format", options->input_format,
                  "Input format: auto|kestrel|tum|euroc|ulog (default auto)");
  sub->add_option("--topic", options->topic, "ULog input: the position topic");
  return [options] { return run_export(*options); };
}

}  // namespace kestrel::cli
