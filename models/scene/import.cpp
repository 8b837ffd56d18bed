#include "models/scene/import.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <tuple>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"
#include "executive/base/random.hpp"
#include "models/scene/procedural.hpp"

namespace kestrel::models {
namespace {

namespace fs = std::filesystem;

// --- a minimal XML reader ------------------------------------------------------------
// URDF and SDF use plain XML: elements, attributes, text, comments, a declaration. This
// reads that subset (no DTDs; the five predefined entities) into a small tree with line
// numbers for messages. Not a general XML parser, and it says so when it meets one.
// Iterative (an explicit stack, elements owned flat by the document), so no recursion
// depth or destructor chain grows with the input's nesting; line numbers are counted
// once, forward, as the reader advances.
struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;
  std::vector<const XmlElement*> children;
  int line = 0;

  const XmlElement* child(const std::string& n) const {
    for (const XmlElement* c : children)
      if (c->name == n) return c;
    return nullptr;
  }
  std::vector<const XmlElement*> all(const std::string& n) const {
    std::vector<const XmlElement*> out;
    for (const XmlElement* c : children)
      if (c->name == n) out.push_back(c);
    return out;
  }
  std::string attr(const std::string& n, const std::string& fallback = "") const {
    const auto it = attributes.find(n);
    return it == attributes.end() ? fallback : it->second;
  }
};

struct XmlDocument {
  std::deque<XmlElement> elements;  // every element; children point into it
  const XmlElement* root = nullptr;
};

class XmlReader {
 public:
  XmlReader(std::string text, std::string file) : s_(std::move(text)), file_(std::move(file)) {
    if (s_.rfind("\xEF\xBB\xBF", 0) == 0) pos_ = 3;  // UTF-8 byte order mark
  }

  XmlDocument parse() {
    XmlDocument doc;
    skip_misc();
    bool closed = false;
    XmlElement* root = open_element(doc, &closed);
    doc.root = root;
    std::vector<XmlElement*> open;
    if (!closed) open.push_back(root);
    while (!open.empty()) {
      XmlElement* e = open.back();
      if (pos_ >= s_.size()) fail("element <" + e->name + "> is not closed");
      if (starts("</")) {
        pos_ += 2;
        const std::string closing = name();
        if (closing != e->name) fail("</" + closing + "> closes <" + e->name + ">");
        skip_ws();
        if (!starts(">")) fail("expected '>'");
        ++pos_;
        open.pop_back();
      } else if (starts("<!--")) {
        skip_until("-->");
      } else if (starts("<![CDATA[")) {
        pos_ += 9;
        const std::size_t end = s_.find("]]>", pos_);
        if (end == std::string::npos) fail("unterminated CDATA");
        e->text += s_.substr(pos_, end - pos_);
        pos_ = end + 3;
      } else if (starts("<")) {
        XmlElement* c = open_element(doc, &closed);
        e->children.push_back(c);
        if (!closed) open.push_back(c);
      } else {
        const std::size_t end = s_.find('<', pos_);
        e->text +=
            decode(s_.substr(pos_, end == std::string::npos ? std::string::npos : end - pos_));
        pos_ = end == std::string::npos ? s_.size() : end;
      }
    }
    skip_misc();
    if (pos_ < s_.size()) fail("text after the root element");
    return doc;
  }

 private:
  [[noreturn]] void fail(const std::string& what) {
    throw ConfigError(file_ + ":" + std::to_string(line()) + ": XML: " + what);
  }
  // The line of pos_: pos_ only moves forward, so count the newlines since the last call.
  int line() {
    const std::size_t to = std::min(pos_, s_.size());
    if (to > counted_to_) {
      line_ += static_cast<int>(std::count(s_.begin() + static_cast<std::ptrdiff_t>(counted_to_),
                                           s_.begin() + static_cast<std::ptrdiff_t>(to), '\n'));
      counted_to_ = to;
    }
    return line_;
  }
  bool starts(const char* p) const {
    return s_.compare(pos_, std::char_traits<char>::length(p), p) == 0;
  }
  void skip_ws() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skip_until(const char* end) {
    const std::size_t at = s_.find(end, pos_);
    if (at == std::string::npos) fail(std::string("missing '") + end + "'");
    pos_ = at + std::char_traits<char>::length(end);
  }
  // Declarations, comments and whitespace between elements.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<?")) {
        skip_until("?>");
      } else if (starts("<!--")) {
        skip_until("-->");
      } else if (starts("<!")) {
        fail("DTDs are not supported");
      } else {
        return;
      }
    }
  }
  static std::string decode(const std::string& raw) {
    std::string out;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] != '&') {
        out += raw[i];
        continue;
      }
      static const std::pair<const char*, char> entities[] = {
          {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
      bool done = false;
      for (const auto& [entity, ch] : entities) {
        if (raw.compare(i, std::char_traits<char>::length(entity), entity) == 0) {
          out += ch;
          i += std::char_traits<char>::length(entity) - 1;
          done = true;
          break;
        }
      }
      if (!done) out += '&';
    }
    return out;
  }
  std::string name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() &&
           (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_' ||
            s_[pos_] == '-' || s_[pos_] == ':' || s_[pos_] == '.'))
      ++pos_;
    if (pos_ == start) fail("expected a name");
    return s_.substr(start, pos_ - start);
  }
  // "<name attr='v' ...>" or ".../>" (then *closed): the element, added to the document.
  XmlElement* open_element(XmlDocument& doc, bool* closed) {
    if (!starts("<")) fail("expected an element");
    if (doc.elements.size() >= kMaxItems)
      fail("more than " + std::to_string(kMaxItems) + " elements");
    XmlElement& e = doc.elements.emplace_back();
    e.line = line();
    ++pos_;
    e.name = name();
    for (;;) {
      skip_ws();
      if (starts("/>")) {
        pos_ += 2;
        *closed = true;
        return &e;
      }
      if (starts(">")) {
        ++pos_;
        *closed = false;
        return &e;
      }
      const std::string key = name();
      skip_ws();
      if (!starts("=")) fail("expected '=' after attribute '" + key + "'");
      ++pos_;
      skip_ws();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\''))
        fail("expected a quoted value");
      const char quote = s_[pos_++];
      const std::size_t end = s_.find(quote, pos_);
      if (end == std::string::npos) fail("unterminated attribute value");
      e.attributes[key] = decode(s_.substr(pos_, end - pos_));
      pos_ = end + 1;
    }
  }

  std::string s_;
  std::string file_;
  std::size_t pos_ = 0;
  std::size_t counted_to_ = 0;
  int line_ = 1;
};

std::vector<double> parse_numbers(const std::string& text, std::size_t count,
                                  const std::string& where) {
  std::istringstream in(text);
  std::vector<double> out;
  double v = 0;
  while (in >> v) out.push_back(v);
  if (!in.eof() || out.size() != count ||
      !std::all_of(out.begin(), out.end(), [](double x) { return within(x, kMaxCoordinateM); }))
    throw ConfigError(where + ": expected " + std::to_string(count) +
                      " finite numbers within +-1e6 (got '" + text.substr(0, 80) + "')");
  return out;
}

double parse_positive(const XmlElement& e, const std::string& key, const std::string& where) {
  const std::string text = e.attr(key);
  if (text.empty()) throw ConfigError(where + ": <" + e.name + "> needs '" + key + "'");
  const double v = parse_numbers(text, 1, where + ": " + e.name + " " + key)[0];
  if (!(v > 0))
    throw ConfigError(where + ": <" + e.name + "> '" + key + "' must be > 0 (got " + text + ")");
  if (v < 1e-6)
    throw ConfigError(where + ": <" + e.name + "> '" + key + "' must be >= 1e-6 m (got " + text +
                      ")");
  return v;
}

// URDF <origin xyz rpy>: rotation Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, y, z).
Eigen::Isometry3d urdf_origin(const XmlElement* origin, const std::string& where) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (origin == nullptr) return t;
  const auto xyz = parse_numbers(origin->attr("xyz", "0 0 0"), 3, where + ": origin xyz");
  const auto rpy = parse_numbers(origin->attr("rpy", "0 0 0"), 3, where + ": origin rpy");
  t.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  t.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

Shape transformed(const Shape& shape, const Eigen::Isometry3d& t) {
  struct Apply {
    const Eigen::Isometry3d& t;
    Shape operator()(Cylinder c) const {
      c.center = t * c.center;
      c.axis = (t.linear() * c.axis).normalized();
      return c;
    }
    Shape operator()(Box b) const {
      b.center = t * b.center;
      b.orientation = Eigen::Quaterniond(t.linear()) * b.orientation;
      b.orientation.normalize();
      return b;
    }
    Shape operator()(Sphere s) const {
      s.center = t * s.center;
      return s;
    }
    Shape operator()(Capsule c) const {
      c.a = t * c.a;
      c.b = t * c.b;
      return c;
    }
    Shape operator()(TriangleMesh m) const {
      for (auto& v : m.vertices) v = t * v;
      m.position = t * m.position;
      m.orientation = Eigen::Quaterniond(t.linear()) * m.orientation;
      return m;
    }
  };
  return std::visit(Apply{t}, shape);
}

bool natural_less(const fs::path& a, const fs::path& b) {
  // tree_2 before tree_10: compare the trailing number when the stems share a prefix.
  // The number is compared as digits (no conversion, so any length is fine): without
  // leading zeros, a shorter one is smaller; a stem without a number comes first.
  auto split = [](const std::string& s) {
    std::size_t i = s.size();
    while (i > 0 && std::isdigit(static_cast<unsigned char>(s[i - 1]))) --i;
    std::string digits = s.substr(i);
    const bool has_number = !digits.empty();
    digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
    return std::make_tuple(s.substr(0, i), has_number, digits.size(), digits);
  };
  const auto sa = split(a.stem().string()), sb = split(b.stem().string());
  if (sa != sb) return sa < sb;
  return a.filename() < b.filename();
}

Scene import_urdf_folder(const std::string& dir, const ImportOptions& io) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().extension() == ".urdf")
      files.push_back(entry.path());
  if (files.empty()) throw ConfigError(dir + ": no .urdf files in this folder");
  std::sort(files.begin(), files.end(), natural_less);
  std::vector<std::vector<Obstacle>> models;
  std::vector<std::string> names;
  for (const auto& f : files) {
    models.push_back(read_urdf(f.string()));
    names.push_back(f.stem().string());
  }

  ProceduralOptions layout;
  layout.kind = "forest";
  layout.seed = io.seed;
  layout.density_per_m2 = io.density_per_m2;
  layout.length_m = io.length_m;
  layout.width_m = io.width_m;
  layout.clear_radius_m = io.clear_radius_m;
  layout.flight_height_m = io.flight_height_m;
  layout = kind_defaults(layout);
  const double density = *layout.density_per_m2, length = *layout.length_m, width = *layout.width_m;
  if (!(density >= 0 && density <= 10 && length > 0 && length <= 10000 && width > 0 &&
        width <= 10000 && density * (length + 10) * width <= 1e6 && layout.clear_radius_m >= 0 &&
        layout.clear_radius_m <= 1000 && within(layout.flight_height_m, 1000)))
    throw ConfigError(dir +
                      ": import needs --density in [0, 10] (<= 1e6 trees expected), --length and "
                      "--width in (0, 10000], a clear radius in [0, 1000] m");

  Random rng(Random::derive(io.seed, "urdf_forest"));
  Scene s;
  s.name = fs::path(dir).filename().string() + "_seed_" + std::to_string(io.seed);
  s.start = Eigen::Vector3d(0, 0, layout.flight_height_m);
  s.goal = Eigen::Vector3d(length, 0, layout.flight_height_m);
  const double margin = 5.0;
  const double half_w = 0.5 * width;
  const std::int64_t n = rng.poisson(density * (length + 2 * margin) * width);
  std::size_t next_model = 0;
  double top = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const double x = rng.uniform(-margin, length + margin);
    const double y = rng.uniform(-half_w, half_w);
    const double yaw = rng.uniform(0, 2 * M_PI);
    Eigen::Isometry3d place = Eigen::Isometry3d::Identity();
    place.translation() = Eigen::Vector3d(x, y, 0);
    place.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const std::size_t m = next_model % models.size();
    std::vector<Obstacle> parts;
    bool clear = true;
    for (const auto& part : models[m]) {
      Obstacle o = part;
      o.shape = transformed(part.shape, place);
      o.source_line = 0;
      o.name = names[m] + "@" + std::to_string(i) + "/" + part.name;
      clear = clear && distance_to_shape(o.shape, s.start) >= layout.clear_radius_m &&
              distance_to_shape(o.shape, s.goal) >= layout.clear_radius_m;
      parts.push_back(std::move(o));
    }
    if (!clear) continue;
    ++next_model;
    for (auto& p : parts) {
      top = std::max(top, bounding_box(p.shape).max().z());
      s.obstacles.push_back(std::move(p));
    }
  }
  s.bounds = Eigen::AlignedBox3d(
      Eigen::Vector3d(-2 * margin, -half_w - 2 * margin, 0),
      Eigen::Vector3d(length + 2 * margin, half_w + 2 * margin, std::max(top, 5.0) + 2));
  char buf[256];
  std::snprintf(buf, sizeof buf,
                ", %.6g trees/m^2 (Poisson), course %.6g m x %.6g m, clear zone %.6g m", density,
                length, width, layout.clear_radius_m);
  s.description = "imported from " + dir + " (" + std::to_string(files.size()) +
                  " URDF models, used in order, random yaw): seed " + std::to_string(io.seed) + buf;
  return s;
}

Scene import_urdf_file(const std::string& path) {
  Scene s;
  s.name = fs::path(path).stem().string();
  s.obstacles = read_urdf(path);
  for (auto& o : s.obstacles) o.source_line = 0;
  s.start = Eigen::Vector3d(-6, 0, 1.5);
  s.goal = Eigen::Vector3d(6, 0, 1.5);
  Eigen::AlignedBox3d box(Eigen::Vector3d(-10, -10, 0), Eigen::Vector3d(10, 10, 5));
  for (const auto& o : s.obstacles) box.extend(bounding_box(o.shape));
  s.bounds = Eigen::AlignedBox3d(box.min() - Eigen::Vector3d::Constant(2),
                                 box.max() + Eigen::Vector3d::Constant(2));
  s.bounds.min().z() = std::min(0.0, s.bounds.min().z());
  s.description = "imported from " + path + " (one URDF object at the origin)";
  return s;
}

}  // namespace

Scene parse_sdf(const std::string& text, const std::string& path, const ImportOptions& io) {
  const XmlDocument doc = XmlReader(text, path).parse();
  const XmlElement* root = doc.root;
  const XmlElement* world = root->name == "sdf" ? root->child("world") : nullptr;
  if (world == nullptr) throw ConfigError(path + ": expected <sdf><world>...");
  struct StandIn {
    const char* uri_part;
    double radius_m, height_m;
  };
  static const StandIn kStandIns[] = {{"Oak Tree", 0.30, 10.0}, {"Pine Tree", 0.20, 12.0}};
  Scene s;
  s.name = fs::path(path).stem().string();
  int skipped = 0;
  for (const XmlElement* inc : world->all("include")) {
    const XmlElement* uri = inc->child("uri");
    const XmlElement* pose = inc->child("pose");
    const XmlElement* name = inc->child("name");
    const std::string where = path + ":" + std::to_string(inc->line);
    const StandIn* stand_in = nullptr;
    for (const auto& si : kStandIns)
      if (uri != nullptr && uri->text.find(si.uri_part) != std::string::npos) stand_in = &si;
    if (stand_in == nullptr) {
      ++skipped;
      continue;
    }
    const auto p = parse_numbers(pose ? pose->text : "0 0 0 0 0 0", 6, where + ": <pose>");
    Cylinder c;
    c.center = Eigen::Vector3d(p[0], p[1], p[2] + 0.5 * stand_in->height_m);
    c.radius_m = stand_in->radius_m;
    c.height_m = stand_in->height_m;
    Obstacle o;
    o.shape = c;
    o.name = (name ? name->text : std::string("tree")) + " (" + stand_in->uri_part + " stand-in)";
    s.obstacles.push_back(o);
  }
  if (s.obstacles.empty())
    throw ConfigError(path + ": no tree <include> (Oak Tree / Pine Tree) found");
  Eigen::AlignedBox3d box;
  for (const auto& o : s.obstacles) box.extend(bounding_box(o.shape));
  const double y_mean = [&] {
    double sum = 0;
    for (const auto& o : s.obstacles) sum += std::get<Cylinder>(o.shape).center.y();
    return sum / static_cast<double>(s.obstacles.size());
  }();
  s.start = Eigen::Vector3d(box.min().x() - 5, y_mean, io.flight_height_m);
  s.goal = Eigen::Vector3d(box.max().x() + 5, y_mean, io.flight_height_m);
  s.bounds = Eigen::AlignedBox3d(
      Eigen::Vector3d(box.min().x() - 15, box.min().y() - 10, 0),
      Eigen::Vector3d(box.max().x() + 15, box.max().y() + 10, box.max().z() + 2));
  s.description = "imported from " + path + ": " + std::to_string(s.obstacles.size()) +
                  " tree include poses as stand-in cylinders (Oak Tree r 0.30 m h 10 m, Pine Tree "
                  "r 0.20 m h 12 m; "
                  "the Fuel meshes are not available offline), " +
                  std::to_string(skipped) + " other includes (grass patches) skipped";
  return s;
}

std::vector<Obstacle> read_urdf(const std::string& path) {
  return parse_urdf(read_file_limited(path, kMaxConfigFileBytes, "URDF file"), path);
}

std::vector<Obstacle> parse_urdf(const std::string& text, const std::string& path) {
  const XmlDocument doc = XmlReader(text, path).parse();
  const XmlElement* root = doc.root;
  if (root->name != "robot")
    throw ConfigError(path + ":" + std::to_string(root->line) + ": expected <robot>");
  std::map<std::string, const XmlElement*> links;
  std::vector<std::string> link_order;
  for (const XmlElement* l : root->all("link")) {
    const std::string name = l->attr("name");
    if (name.empty())
      throw ConfigError(path + ":" + std::to_string(l->line) + ": <link> without a name");
    links[name] = l;
    link_order.push_back(name);
  }
  // child -> (parent, joint origin)
  std::map<std::string, std::pair<std::string, Eigen::Isometry3d>> parent_of;
  for (const XmlElement* j : root->all("joint")) {
    const std::string where = path + ":" + std::to_string(j->line);
    const XmlElement* parent = j->child("parent");
    const XmlElement* child = j->child("child");
    if (!parent || !child)
      throw ConfigError(where + ": <joint> needs <parent link> and <child link>");
    const std::string c = child->attr("link"), p = parent->attr("link");
    if (!links.count(c) || !links.count(p))
      throw ConfigError(where + ": joint '" + j->attr("name") + "' names an unknown link");
    parent_of[c] = {p, urdf_origin(j->child("origin"), where)};
  }
  // Fixed joints only matter here; a moving joint is taken at its zero position. Each
  // link's pose is computed once (walk up to a known link, then fill the chain down), so
  // a long chain of links costs linear time.
  std::map<std::string, Eigen::Isometry3d> pose_of;
  auto world_of = [&](const std::string& link) {
    std::vector<std::string> chain;
    std::string at = link;
    while (!pose_of.count(at) && parent_of.count(at)) {
      if (chain.size() > links.size())
        throw ConfigError(path + ": the joints form a loop at link '" + link + "'");
      chain.push_back(at);
      at = parent_of.at(at).first;
    }
    Eigen::Isometry3d t = pose_of.count(at) ? pose_of.at(at) : Eigen::Isometry3d::Identity();
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      t = t * parent_of.at(*it).second;
      pose_of[*it] = t;
    }
    return t;
  };
  std::vector<Obstacle> out;
  for (const auto& name : link_order) {
    const XmlElement* link = links[name];
    const Eigen::Isometry3d link_pose = world_of(name);
    int k = 0;
    for (const XmlElement* col : link->all("collision")) {
      const std::string where = path + ":" + std::to_string(col->line);
      const XmlElement* geometry = col->child("geometry");
      if (geometry == nullptr || geometry->children.empty())
        throw ConfigError(where + ": <collision> without <geometry>");
      const Eigen::Isometry3d t = link_pose * urdf_origin(col->child("origin"), where);
      const XmlElement& g = *geometry->children.front();
      Shape shape;
      if (g.name == "cylinder") {
        Cylinder c;
        c.radius_m = parse_positive(g, "radius", where);
        c.height_m = parse_positive(g, "length", where);
        shape = c;
      } else if (g.name == "box") {
        Box b;
        const auto size = parse_numbers(g.attr("size"), 3, where + ": box size");
        b.size_m = Eigen::Vector3d(size[0], size[1], size[2]);
        if (!(b.size_m.minCoeff() > 0))
          throw ConfigError(where + ": box size must be > 0 (got '" + g.attr("size") + "')");
        shape = b;
      } else if (g.name == "sphere") {
        Sphere sp;
        sp.radius_m = parse_positive(g, "radius", where);
        shape = sp;
      } else {
        throw ConfigError(where + ": link '" + name + "': <" + g.name +
                          "> collisions are not supported (cylinder, box, sphere)");
      }
      Obstacle o;
      o.shape = transformed(shape, t);
      o.source_line = col->line;
      o.name = name + (k > 0 ? "#" + std::to_string(k) : "");
      out.push_back(std::move(o));
      ++k;
    }
  }
  if (out.empty()) throw ConfigError(path + ": no <collision> shapes");
  return out;
}

Scene import_scene(const std::string& path, const ImportOptions& options) {
  if (!fs::exists(path)) throw ConfigError(path + ": no such file or folder");
  if (fs::is_directory(path)) return import_urdf_folder(path, options);
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".urdf") return import_urdf_file(path);
  if (ext == ".sdf" || ext == ".world")
    return parse_sdf(read_file_limited(path, kMaxConfigFileBytes, "SDF file"), path, options);
  throw ConfigError(path + ": cannot import '" + ext +
                    "' files (a folder of .urdf, .urdf, .sdf, .world)");
}

}  // namespace kestrel::models
