#include "executive/flight/run_folder.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "executive/base/error.hpp"

namespace kestrel::flight {
namespace {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int column(const std::string& path, const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    throw ConfigError(path + ":1: missing column '" + name + "'");
  }
};

std::string cut_note(const std::string& path, int line, std::size_t rows) {
  return path + ": last line " + std::to_string(line) +
         " is cut (no newline: a killed run); skipped (the " + std::to_string(rows) +
         " rows before it are used)";
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// Numeric rows; a row with the wrong number of cells or unparsable numbers is only
// accepted as the file's last line, and then skipped; so is a last line without its
// newline (the logger ends every line: a killed run cut it), even when it parses.
Csv read_csv(const std::string& path, std::vector<std::string>* notes) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot read");
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) throw ConfigError(path + ": empty file (no header)");
  csv.header = split(line);
  int line_no = 1;
  std::string bad;
  int bad_line = 0;
  int cut_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    if (!bad.empty())
      throw ConfigError(path + ":" + std::to_string(bad_line) + ": malformed row: " + bad);
    if (in.eof()) {  // no newline: the logger ends every line, so a killed run cut this one
      cut_line = line_no;
      break;
    }
    const auto cells = split(line);
    std::vector<double> row;
    bool ok = cells.size() == csv.header.size();
    for (const auto& c : cells) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      row.push_back(v);
      if (end == c.c_str() || *end != '\0') ok = false;
    }
    if (!ok) {
      bad = line;
      bad_line = line_no;
      continue;
    }
    csv.rows.push_back(std::move(row));
  }
  if (notes != nullptr && cut_line != 0)
    notes->push_back(cut_note(path, cut_line, csv.rows.size()));
  if (notes != nullptr && !bad.empty())
    notes->push_back(path + ": last line " + std::to_string(bad_line) + " is malformed; skipped");
  return csv;
}

// Rows of text cells, for files with text columns; the same tolerance of a cut last line.
struct TextCsv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // file line of each row
  std::size_t column(const std::string& path, const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw ConfigError(path + ":1: missing column '" + name + "'");
  }
};

TextCsv read_text_csv(const std::string& path, std::vector<std::string>* notes) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot read");
  TextCsv csv;
  std::string line;
  if (!std::getline(in, line)) throw ConfigError(path + ": empty file (no header)");
  csv.header = split(line);
  int line_no = 1;
  int bad_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    if (bad_line != 0)
      throw ConfigError(path + ":" + std::to_string(bad_line) + ": malformed row (" +
                        std::to_string(split(line).size()) + " cells)");
    if (in.eof()) {  // no newline: cut by a killed run (as read_csv)
      bad_line = line_no;
      break;
    }
    auto cells = split(line);
    if (cells.size() != csv.header.size()) {
      bad_line = line_no;
      continue;
    }
    csv.rows.push_back(std::move(cells));
    csv.lines.push_back(line_no);
  }
  if (bad_line != 0 && notes != nullptr)
    notes->push_back(cut_note(path, bad_line, csv.rows.size()));
  return csv;
}

double number_cell(const std::string& path, int line, const std::string& cell,
                   const std::string& column) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end == cell.c_str() || *end != '\0')
    throw ConfigError(path + ":" + std::to_string(line) + ": column '" + column +
                      "': not a number (got '" + cell + "')");
  return v;
}

}  // namespace

std::vector<CommandRow> read_commands_csv(const std::string& path,
                                          std::vector<std::string>* notes) {
  const TextCsv csv = read_text_csv(path, notes);
  const char* numeric[] = {"t_s", "ax", "ay", "az", "yaw_rad"};
  std::vector<std::size_t> col;
  for (const char* name : numeric) col.push_back(csv.column(path, name));
  const std::size_t source = csv.column(path, "source"),
                    iterations = csv.column(path, "iterations"),
                    rounds = csv.column(path, "rounds"), solve = csv.column(path, "solve_ms"),
                    clearance = csv.column(path, "predicted_clearance_m"),
                    fallback = csv.column(path, "fallback"),
                    status = csv.column(path, "solver_status");
  std::vector<CommandRow> out;
  out.reserve(csv.rows.size());
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const auto& r = csv.rows[i];
    const int line = csv.lines[i];
    const auto num = [&](std::size_t c) { return number_cell(path, line, r[c], csv.header[c]); };
    CommandRow c;
    c.t_s = num(col[0]);
    c.accel_mps2 = {num(col[1]), num(col[2]), num(col[3])};
    c.yaw_rad = num(col[4]);
    c.source = r[source];
    c.has_status = !r[iterations].empty();
    if (c.has_status) {
      c.iterations = static_cast<int>(num(iterations));
      c.rounds = static_cast<int>(num(rounds));
      c.solve_ms = num(solve);
      c.predicted_clearance_m = num(clearance);
      c.fallback = r[fallback];
      c.solver_status = static_cast<int>(num(status));
    }
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<TrajectorySample> read_trajectory_csv(const std::string& path,
                                                  std::vector<std::string>* notes) {
  const Csv csv = read_csv(path, notes);
  const int t = csv.column(path, "t_s"), px = csv.column(path, "px"), py = csv.column(path, "py"),
            pz = csv.column(path, "pz"), vx = csv.column(path, "vx"), vy = csv.column(path, "vy"),
            vz = csv.column(path, "vz");
  std::vector<TrajectorySample> out;
  out.reserve(csv.rows.size());
  for (const auto& r : csv.rows) {
    TrajectorySample s;
    s.t_s = r[static_cast<std::size_t>(t)];
    s.position_m = {r[static_cast<std::size_t>(px)], r[static_cast<std::size_t>(py)],
                    r[static_cast<std::size_t>(pz)]};
    s.velocity_mps = {r[static_cast<std::size_t>(vx)], r[static_cast<std::size_t>(vy)],
                      r[static_cast<std::size_t>(vz)]};
    out.push_back(s);
  }
  return out;
}

std::vector<HorizonPath> read_horizons_csv(const std::string& path,
                                           std::vector<std::string>* notes) {
  const Csv csv = read_csv(path, notes);
  const int t = csv.column(path, "t_s"), px = csv.column(path, "px"), py = csv.column(path, "py"),
            pz = csv.column(path, "pz");
  std::vector<HorizonPath> out;
  for (const auto& r : csv.rows) {
    const double ts = r[static_cast<std::size_t>(t)];
    if (out.empty() || out.back().t_s != ts) out.push_back(HorizonPath{ts, {}});
    out.back().position_m.emplace_back(r[static_cast<std::size_t>(px)],
                                       r[static_cast<std::size_t>(py)],
                                       r[static_cast<std::size_t>(pz)]);
  }
  return out;
}

const std::vector<std::string>& run_folder_files() {
  static const std::vector<std::string> files{"schedule.yaml", "timing.csv",     "timing.json",
                                              "summary.json",  "trajectory.csv", "commands.csv",
                                              "horizons.csv",  "points.bin",     "depth.bin",
                                              "scene.yaml",    "topdown.png",    "side.png"};
  return files;
}

void clear_run_folder(const std::string& dir, bool force, const std::string& keep) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  const auto& ours = run_folder_files();
  const fs::path kept = keep.empty() ? fs::path() : fs::weakly_canonical(keep, ec);
  std::vector<fs::path> remove, foreign;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const bool our_file =
        entry.is_regular_file() && std::find(ours.begin(), ours.end(), name) != ours.end();
    if (!our_file) {
      foreign.push_back(entry.path());
    } else if (kept.empty() || fs::weakly_canonical(entry.path(), ec) != kept) {
      remove.push_back(entry.path());
    }
  }
  if (!foreign.empty() && !force) {
    std::sort(foreign.begin(), foreign.end());
    std::string names;
    for (std::size_t i = 0; i < foreign.size() && i < 3; ++i)
      names += (i == 0 ? "" : ", ") + foreign[i].filename().string();
    if (foreign.size() > 3) names += ", ...";
    throw ConfigError(dir + ": the run folder holds " + std::to_string(foreign.size()) +
                      " file(s) a run does not write (" + names +
                      "); choose another --out or add --force (they are kept)");
  }
  for (const auto& p : remove) {
    fs::remove(p, ec);
    if (ec) throw ConfigError(p.string() + ": cannot remove (" + ec.message() + ")");
  }
}

}  // namespace kestrel::flight
