#include "splatcast/train/calibration.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <utility>

#include "splatcast/core/file_io.h"
#include "splatcast/core/text.h"

namespace splatcast::train {
namespace {

using core::make_error;

// ---- a small XML reader: elements and their attributes, nothing else ----------------------------
// Enough for machine-written calibration files: a declaration, comments, elements with quoted
// attributes (the five predefined entities and numeric character references decoded), text
// skipped. No DTDs (refused), no CDATA, no namespaces. Every name, value, attribute count and the
// nesting depth is bounded.

constexpr size_t kMaxName = 64;
constexpr size_t kMaxValue = 256;
constexpr size_t kMaxAttributes = 64;
constexpr size_t kMaxDepth = 32;

struct Element {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;
  size_t depth = 0;  // 0: the root
  std::string parent;

  const std::string* attribute(std::string_view key) const {
    for (const auto& [k, v] : attributes) {
      if (k == key) return &v;
    }
    return nullptr;
  }
};

using core::printable;

class XmlReader {
 public:
  explicit XmlReader(std::string_view text) : s_(text) {}

  // Calls on_element for each start (or empty) element, in document order.
  template <typename F>
  core::Status read(F&& on_element) {
    std::vector<std::string> stack;
    bool root_seen = false;
    while (pos_ < s_.size()) {
      const size_t lt = s_.find('<', pos_);
      if (lt == std::string_view::npos) break;
      pos_ = lt;
      if (starts("<?")) {
        if (!skip_past("?>")) return error("an unterminated <? … ?>");
      } else if (starts("<!--")) {
        if (!skip_past("-->")) return error("an unterminated comment");
      } else if (starts("<!")) {
        return error("a DTD or CDATA section (not read in calibration files)");
      } else if (starts("</")) {
        pos_ += 2;
        std::string name;
        if (auto s = read_name(name); !s) return s;
        skip_space();
        if (!starts(">")) return error("a malformed closing tag </{}", printable(name));
        ++pos_;
        if (stack.empty() || stack.back() != name) {
          return error("</{}> closes {}", printable(name), stack.empty() ? std::string("nothing") : "<" + printable(stack.back()) + ">");
        }
        stack.pop_back();
      } else {
        ++pos_;
        Element e;
        if (auto s = read_name(e.name); !s) return s;
        if (stack.empty() && root_seen) return error("a second root element <{}>", printable(e.name));
        root_seen = true;
        bool empty = false;
        for (;;) {
          skip_space();
          if (starts("/>")) {
            pos_ += 2;
            empty = true;
            break;
          }
          if (starts(">")) {
            ++pos_;
            break;
          }
          if (pos_ >= s_.size()) return error("<{}> is not closed", printable(e.name));
          std::string key, value;
          if (auto s = read_name(key); !s) return s;
          skip_space();
          if (!starts("=")) return error("attribute {} of <{}> has no value", printable(key), printable(e.name));
          ++pos_;
          skip_space();
          if (auto s = read_value(value); !s) return s;
          if (e.attribute(key)) return error("<{}> repeats attribute {}", printable(e.name), printable(key));
          if (e.attributes.size() >= kMaxAttributes) return error("<{}> has more than {} attributes", printable(e.name), kMaxAttributes);
          e.attributes.emplace_back(std::move(key), std::move(value));
        }
        e.depth = stack.size();
        e.parent = stack.empty() ? "" : stack.back();
        if (auto s = on_element(e); !s) return s;
        if (!empty) {
          if (stack.size() >= kMaxDepth) return error("elements nested deeper than {}", kMaxDepth);
          stack.push_back(e.name);
        }
      }
    }
    if (!stack.empty()) return error("<{}> is never closed", printable(stack.back()));
    if (!root_seen) return error("no XML element");
    return core::ok_status();
  }

 private:
  template <typename... Args>
  core::Error error(fmt::format_string<Args...> format, Args&&... args) const {
    return make_error("XML at byte {}: {}", pos_, fmt::format(format, std::forward<Args>(args)...));
  }
  bool starts(std::string_view p) const { return s_.substr(pos_, p.size()) == p; }
  bool skip_past(std::string_view p) {
    const size_t at = s_.find(p, pos_);
    if (at == std::string_view::npos) return false;
    pos_ = at + p.size();
    return true;
  }
  void skip_space() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }
  core::Status read_name(std::string& out) {
    const size_t start = pos_;
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.' || c == ':')) break;
      if (pos_ - start >= kMaxName) return error("a name longer than {} characters", kMaxName);
      ++pos_;
    }
    if (pos_ == start) return error("a name was expected");
    out.assign(s_.substr(start, pos_ - start));
    return core::ok_status();
  }
  core::Status read_value(std::string& out) {
    if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) return error("an attribute value must be quoted");
    const char quote = s_[pos_++];
    while (pos_ < s_.size() && s_[pos_] != quote) {
      char c = s_[pos_];
      if (c == '<') return error("'<' inside an attribute value");
      if (c == '&') {
        const size_t semi = s_.find(';', pos_);
        if (semi == std::string_view::npos || semi - pos_ > 10) return error("a malformed character reference");
        const std::string_view ref = s_.substr(pos_ + 1, semi - pos_ - 1);
        if (ref == "amp") c = '&';
        else if (ref == "lt") c = '<';
        else if (ref == "gt") c = '>';
        else if (ref == "quot") c = '"';
        else if (ref == "apos") c = '\'';
        else if (ref.size() >= 2 && ref[0] == '#') {
          int code = 0;
          const bool hex = ref[1] == 'x';
          const auto digits = ref.substr(hex ? 2 : 1);
          const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), code, hex ? 16 : 10);
          if (ec != std::errc() || p != digits.data() + digits.size() || code < 0x20 || code > 0x7e) {
            return error("character reference &{}; (only printable ASCII is read)", printable(ref));
          }
          c = static_cast<char>(code);
        } else {
          return error("unknown entity &{};", printable(ref));
        }
        pos_ = semi;
      }
      if (out.size() >= kMaxValue) return error("an attribute value longer than {} characters", kMaxValue);
      out += c;
      ++pos_;
    }
    if (pos_ >= s_.size()) return error("an unterminated attribute value");
    ++pos_;
    return core::ok_status();
  }

  std::string_view s_;
  size_t pos_ = 0;
};

// ---- Qualisys ------------------------------------------------------------------------------------

constexpr double kSubPixels = 64.0;  // Qualisys intrinsics are in 1/64 pixel at binning 1

struct QualisysCamera {
  std::string serial;
  bool active = true;
  double residual = 0;
  int view_rotation = 0;
  std::optional<Element> fov, transform, intrinsic;
};

// The whole of `v` as a finite number (a leading '+' allowed), or nothing: both readers' numbers.
std::optional<double> finite_number(std::string_view v) {
  if (!v.empty() && v.front() == '+') v.remove_prefix(1);
  double x = 0;
  const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (v.empty() || ec != std::errc() || p != v.data() + v.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

core::Result<double> number(const Element& e, std::string_view key, const std::string& camera) {
  const std::string* v = e.attribute(key);
  if (!v) return make_error("camera {}: <{}> has no {}", camera, e.name, key);
  std::string_view text = *v;
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  const auto x = finite_number(text);
  if (!x) return make_error("camera {}: <{} {}=\"{}\"> is not a finite number", camera, e.name, key, printable(*v));
  return *x;
}

core::Result<CalibratedCamera> qualisys_camera(const QualisysCamera& q) {
  const std::string& name = q.serial;
  if (!q.fov) return make_error("camera {}: no <fov_video> (the video's field of view)", name);
  if (!q.transform) return make_error("camera {}: no <transform> (its position and rotation)", name);
  if (!q.intrinsic) return make_error("camera {}: no <intrinsic>", name);
  if (q.view_rotation != 0) {
    return make_error("camera {}: viewrotation=\"{}\" (a rotated view) is not supported; only 0 is", name, q.view_rotation);
  }
  CalibratedCamera out;
  out.name = name;
  out.active = q.active;
  out.residual_mm = q.residual;
  // The field of view: inclusive pixel bounds.
  std::array<double, 4> fov{};
  const char* fov_keys[] = {"left", "top", "right", "bottom"};
  for (int i = 0; i < 4; ++i) {
    auto v = number(*q.fov, fov_keys[i], name);
    if (!v) return v.error();
    fov[static_cast<size_t>(i)] = *v;
  }
  const double width = fov[2] - fov[0] + 1, height = fov[3] - fov[1] + 1;
  if (!(width >= 1 && height >= 1 && width <= 16384 && height <= 16384) || fov[0] < 0 || fov[1] < 0 ||
      std::floor(width) != width || std::floor(height) != height) {
    return make_error("camera {}: <fov_video> left={} top={} right={} bottom={} is not an image of 1..16384 whole pixels a side", name,
                      fov[0], fov[1], fov[2], fov[3]);
  }
  core::Camera& c = out.camera;
  c.width = static_cast<int>(width);
  c.height = static_cast<int>(height);
  // Intrinsics: sub-pixel units; the principal point counts from the sensor's corner, the image
  // from the field of view's; OpenCV's pixel centres are at whole coordinates, ours at +0.5.
  const char* in_keys[] = {"focalLengthU", "focalLengthV", "centerPointU", "centerPointV", "radialDistortion1", "radialDistortion2",
                           "radialDistortion3", "tangentalDistortion1", "tangentalDistortion2"};
  std::array<double, 9> in{};
  for (size_t i = 0; i < in.size(); ++i) {
    auto v = number(*q.intrinsic, in_keys[i], name);
    if (!v) return v.error();
    in[i] = *v;
  }
  c.fx = in[0] / kSubPixels;
  c.fy = in[1] / kSubPixels;
  c.cx = in[2] / kSubPixels - fov[0] + 0.5;
  c.cy = in[3] / kSubPixels - fov[1] + 0.5;
  out.distortion = {in[4], in[5], in[6], in[7], in[8]};
  for (size_t i = 4; i < in.size(); ++i) {
    if (std::fabs(in[i]) > 100) return make_error("camera {}: {}={} is not a lens", name, in_keys[i], in[i]);
  }
  // Extrinsics: r maps world axes to the camera's (Qualisys: +Y up, looking along −Z); turning
  // the camera half a turn about its x axis gives OpenCV's (+Y down, looking along +Z). The
  // position is the camera centre in millimetres.
  const char* r_keys[] = {"r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33"};
  std::array<double, 9> r{};
  for (size_t i = 0; i < r.size(); ++i) {
    auto v = number(*q.transform, r_keys[i], name);
    if (!v) return v.error();
    r[i] = *v;
  }
  std::array<double, 3> centre{};
  const char* t_keys[] = {"x", "y", "z"};
  for (size_t i = 0; i < 3; ++i) {
    auto v = number(*q.transform, t_keys[i], name);
    if (!v) return v.error();
    centre[i] = *v / 1000.0;
  }
  for (size_t row = 0; row < 3; ++row) {
    const double flip = row == 0 ? 1.0 : -1.0;
    for (size_t col = 0; col < 3; ++col) c.rotation[3 * row + col] = flip * r[3 * row + col];
  }
  for (size_t row = 0; row < 3; ++row) {
    c.translation[row] = -(c.rotation[3 * row] * centre[0] + c.rotation[3 * row + 1] * centre[1] + c.rotation[3 * row + 2] * centre[2]);
  }
  if (auto s = core::validate_camera(c); !s) return make_error("camera {}: {}", name, s.message());
  return out;
}


// ---- OpenCV FileStorage YAML (the subset EasyMocap writes) ---------------------------------------
// Top-level entries only: `key: scalar`, `key: [a, b]` or a block list of `- item` lines, and
// `key: !!opencv-matrix` with indented rows, cols, dt and data: [ … ] (which may run over lines).

constexpr size_t kMaxYamlEntries = 4096;
constexpr size_t kMaxMatrix = 16;
constexpr size_t kMaxNames = 256;

struct YamlEntry {
  enum Kind { kScalar, kList, kMatrix } kind = kScalar;
  std::string scalar;
  std::vector<std::string> list;
  int rows = 0, cols = 0;
  std::vector<double> data;
  size_t line = 0;
};
using YamlDoc = std::vector<std::pair<std::string, YamlEntry>>;

std::string_view trim(std::string_view v) {
  while (!v.empty() && (v.front() == ' ' || v.front() == '\t' || v.front() == '\r')) v.remove_prefix(1);
  while (!v.empty() && (v.back() == ' ' || v.back() == '\t' || v.back() == '\r')) v.remove_suffix(1);
  return v;
}
std::string unquote(std::string_view v) {
  v = trim(v);
  if (v.size() >= 2 && ((v.front() == '"' && v.back() == '"') || (v.front() == '\'' && v.back() == '\''))) v = v.substr(1, v.size() - 2);
  return std::string(v);
}
core::Result<double> yaml_number(std::string_view v, const std::string& where) {
  v = trim(v);
  const auto x = finite_number(v);
  if (!x) return make_error("{}: '{}' is not a finite number", where, printable(v.starts_with('+') ? v.substr(1) : v));
  return *x;
}
// Splits "a, b, c" (the inside of [ … ]) into items.
std::vector<std::string_view> split_items(std::string_view inside) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= inside.size(); ++i) {
    if (i == inside.size() || inside[i] == ',') {
      const auto item = trim(inside.substr(start, i - start));
      if (!item.empty()) out.push_back(item);
      start = i + 1;
    }
  }
  return out;
}

core::Result<YamlDoc> parse_yaml(std::string_view text, const char* file) {
  std::vector<std::string_view> lines;
  for (size_t start = 0; start <= text.size();) {
    const size_t nl = text.find('\n', start);
    const size_t end = nl == std::string_view::npos ? text.size() : nl;
    lines.push_back(text.substr(start, end - start));
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }
  auto indent_of = [](std::string_view l) {
    size_t i = 0;
    while (i < l.size() && l[i] == ' ') ++i;
    return i;
  };
  auto blank = [](std::string_view l) {
    const auto t = trim(l);
    return t.empty() || t.front() == '#' || t.starts_with("%YAML") || t == "---" || t == "...";
  };
  YamlDoc doc;
  size_t i = 0;
  // Reads [ … ] starting in `first` and running on over the following lines.
  auto bracketed = [&](std::string_view first, size_t& at, std::string& out) -> core::Status {
    std::string joined(trim(first));
    while (joined.find(']') == std::string::npos) {
      if (++at >= lines.size()) return make_error("{} line {}: a '[' that is never closed", file, at);
      if (joined.size() > (1u << 16)) return make_error("{} line {}: a list longer than 64 KB", file, at + 1);
      joined += ' ';
      joined += trim(lines[at]);
    }
    const size_t open = joined.find('['), close = joined.find(']');
    if (open != 0 || close + 1 != joined.size()) return make_error("{} line {}: malformed [ … ]", file, at + 1);
    out = joined.substr(1, close - 1);
    return core::ok_status();
  };
  while (i < lines.size()) {
    const std::string_view line = lines[i];
    if (blank(line)) {
      ++i;
      continue;
    }
    if (indent_of(line) != 0) return make_error("{} line {}: an indented line outside an entry", file, i + 1);
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos) return make_error("{} line {}: 'key: value' expected", file, i + 1);
    const std::string key = unquote(line.substr(0, colon));
    if (key.empty() || key.size() > kMaxName) return make_error("{} line {}: a key of 1..{} characters expected", file, i + 1, kMaxName);
    for (const auto& [k, e] : doc) {
      if (k == key) return make_error("{} line {}: {} appears twice (first on line {})", file, i + 1, printable(key), e.line);
    }
    if (doc.size() >= kMaxYamlEntries) return make_error(core::ErrorCode::kLimit, "{}: more than {} entries", file, kMaxYamlEntries);
    YamlEntry e;
    e.line = i + 1;
    const std::string_view rest = trim(line.substr(colon + 1));
    if (rest == "!!opencv-matrix") {
      e.kind = YamlEntry::kMatrix;
      std::string data;
      bool have_data = false;
      std::string dt;
      ++i;
      while (i < lines.size() && !blank(lines[i]) && indent_of(lines[i]) > 0) {
        const std::string_view l = trim(lines[i]);
        const size_t c = l.find(':');
        if (c == std::string_view::npos) return make_error("{} line {}: 'field: value' expected in matrix {}", file, i + 1, printable(key));
        const std::string_view field = trim(l.substr(0, c)), value = trim(l.substr(c + 1));
        const std::string where = fmt::format("{} line {} ({}.{})", file, i + 1, printable(key), printable(field));
        if (field == "rows" || field == "cols") {
          auto v = yaml_number(value, where);
          if (!v) return v.error();
          if (*v < 1 || *v > static_cast<double>(kMaxMatrix) || std::floor(*v) != *v) return make_error("{}: {} is not 1..{}", where, *v, kMaxMatrix);
          (field == "rows" ? e.rows : e.cols) = static_cast<int>(*v);
        } else if (field == "dt") {
          dt = unquote(value);
        } else if (field == "data") {
          if (auto s = bracketed(value, i, data); !s) return s.error();
          have_data = true;
        }
        ++i;
      }
      if (!e.rows || !e.cols || !have_data) return make_error("{} line {}: matrix {} needs rows, cols and data", file, e.line, printable(key));
      if (e.rows * e.cols > static_cast<int>(kMaxMatrix)) return make_error("{} line {}: matrix {} is larger than {} values", file, e.line, printable(key), kMaxMatrix);
      if (!dt.empty() && dt != "d" && dt != "f") return make_error("{} line {}: matrix {} has dt '{}' (d or f only)", file, e.line, printable(key), printable(dt));
      const auto items = split_items(data);
      if (items.size() != static_cast<size_t>(e.rows * e.cols)) {
        return make_error("{} line {}: matrix {} is {}x{} but has {} values", file, e.line, printable(key), e.rows, e.cols, items.size());
      }
      for (const auto item : items) {
        auto v = yaml_number(item, fmt::format("{} line {} ({})", file, e.line, printable(key)));
        if (!v) return v.error();
        e.data.push_back(*v);
      }
    } else if (rest.starts_with("[")) {
      e.kind = YamlEntry::kList;
      std::string inside;
      if (auto s = bracketed(rest, i, inside); !s) return s.error();
      for (const auto item : split_items(inside)) e.list.push_back(unquote(item));
      ++i;
    } else if (rest.empty()) {
      e.kind = YamlEntry::kList;
      ++i;
      while (i < lines.size() && !blank(lines[i]) && trim(lines[i]).starts_with("-")) {
        e.list.push_back(unquote(trim(lines[i]).substr(1)));
        ++i;
      }
    } else if (rest.starts_with("!!")) {
      return make_error("{} line {}: {} is a {} (only !!opencv-matrix is read)", file, i + 1, printable(key), printable(rest));
    } else {
      e.scalar = unquote(rest);
      ++i;
    }
    if (e.list.size() > kMaxNames) return make_error(core::ErrorCode::kLimit, "{} line {}: a list of more than {} items", file, e.line, kMaxNames);
    doc.emplace_back(key, std::move(e));
  }
  return doc;
}

const YamlEntry* find(const YamlDoc& doc, const std::string& key) {
  for (const auto& [k, e] : doc) {
    if (k == key) return &e;
  }
  return nullptr;
}

core::Result<std::vector<double>> matrix(const YamlDoc& doc, const char* file, const std::string& key, std::initializer_list<std::pair<int, int>> shapes) {
  const YamlEntry* e = find(doc, key);
  if (!e) return make_error("{}: no {}", file, key);
  if (e->kind != YamlEntry::kMatrix) return make_error("{} line {}: {} is not a !!opencv-matrix", file, e->line, key);
  for (const auto& [r, c] : shapes) {
    if (e->rows == r && e->cols == c) return e->data;
  }
  std::string want;
  for (const auto& [r, c] : shapes) want += fmt::format("{}{}x{}", want.empty() ? "" : " or ", r, c);
  return make_error("{} line {}: {} is {}x{}, not {}", file, e->line, key, e->rows, e->cols, want);
}

}  // namespace

core::Result<std::vector<CalibratedCamera>> parse_qualisys_calibration(std::string_view text, const CalibrationLimits& limits) {
  if (text.size() > limits.max_bytes) return make_error(core::ErrorCode::kLimit, "calibration: {} bytes, more than {}", text.size(), limits.max_bytes);
  std::vector<QualisysCamera> cameras;
  bool root_ok = false, in_cameras = false;
  XmlReader xml(text);
  auto s = xml.read([&](const Element& e) -> core::Status {
    if (e.depth == 0) {
      if (e.name != "calibration") return make_error("calibration: the root element is <{}>, not <calibration> (is this a Qualisys .qca.txt?)", printable(e.name));
      root_ok = true;
    } else if (e.depth == 1 && e.name == "cameras") {
      in_cameras = true;
    } else if (e.depth == 2 && e.parent == "cameras" && e.name == "camera") {
      if (cameras.size() >= limits.max_cameras) return make_error(core::ErrorCode::kLimit, "calibration: more than {} cameras", limits.max_cameras);
      QualisysCamera q;
      const std::string* serial = e.attribute("serial");
      q.serial = serial && !serial->empty() ? printable(*serial) : fmt::format("#{}", cameras.size() + 1);
      if (const std::string* a = e.attribute("active")) q.active = *a != "0";
      if (e.attribute("avg-residual")) {
        auto r = number(e, "avg-residual", q.serial);
        if (!r) return r.error();
        q.residual = *r;
      }
      if (e.attribute("viewrotation")) {
        auto r = number(e, "viewrotation", q.serial);
        if (!r) return r.error();
        if (*r != 0 && *r != 90 && *r != 180 && *r != 270) return make_error("camera {}: viewrotation=\"{}\" is not 0, 90, 180 or 270", q.serial, *r);
        q.view_rotation = static_cast<int>(*r);
      }
      for (const auto& other : cameras) {
        if (other.serial == q.serial) return make_error("calibration: camera {} appears twice", q.serial);
      }
      cameras.push_back(std::move(q));
    } else if (e.depth == 3 && e.parent == "camera" && in_cameras && !cameras.empty()) {
      QualisysCamera& q = cameras.back();
      std::optional<Element>* slot = e.name == "fov_video" ? &q.fov : e.name == "transform" ? &q.transform : e.name == "intrinsic" ? &q.intrinsic : nullptr;
      if (slot) {
        if (*slot) return make_error("camera {}: <{}> appears twice", q.serial, e.name);
        *slot = e;
      }
    }
    return core::ok_status();
  });
  if (!s) return make_error("calibration: {}", s.message());
  if (!root_ok) return make_error("calibration: no <calibration> element");
  if (cameras.empty()) return make_error("calibration: no <cameras><camera …> in the file");
  std::vector<CalibratedCamera> out;
  for (const auto& q : cameras) {
    auto c = qualisys_camera(q);
    if (!c) return make_error("calibration: {}", c.message());
    out.push_back(std::move(*c));
  }
  return out;
}


core::Result<std::vector<CalibratedCamera>> parse_opencv_calibration(std::string_view intri_text, std::string_view extri_text, const ImageSizes& sizes,
                                                                      const CalibrationLimits& limits) {
  for (const auto& [what, text] : {std::pair{"intri.yml", intri_text}, std::pair{"extri.yml", extri_text}}) {
    if (text.size() > limits.max_bytes) return make_error(core::ErrorCode::kLimit, "{}: {} bytes, more than {}", what, text.size(), limits.max_bytes);
  }
  auto intri = parse_yaml(intri_text, "intri.yml");
  if (!intri) return intri.error();
  auto extri = parse_yaml(extri_text, "extri.yml");
  if (!extri) return extri.error();
  // The cameras: `names` in intri.yml (else extri.yml), else every K_<name> in file order.
  std::vector<std::string> names;
  const YamlEntry* listed = find(*intri, "names");
  if (!listed) listed = find(*extri, "names");
  if (listed) {
    if (listed->kind != YamlEntry::kList) return make_error("intri.yml line {}: names is not a list", listed->line);
    names = listed->list;
  } else {
    for (const auto& [k, e] : *intri) {
      if (k.starts_with("K_") && k.size() > 2) names.push_back(k.substr(2));
    }
  }
  if (names.empty()) return make_error("intri.yml: no cameras (no names list and no K_<camera> matrices)");
  if (names.size() > limits.max_cameras) return make_error(core::ErrorCode::kLimit, "intri.yml: more than {} cameras", limits.max_cameras);
  std::vector<CalibratedCamera> out;
  for (const auto& name : names) {
    if (name.empty() || name.size() > kMaxName) return make_error("intri.yml: a camera name of 1..{} characters expected", kMaxName);
    for (const auto& c : out) {
      if (c.name == name) return make_error("intri.yml: camera {} is listed twice", printable(name));
    }
    CalibratedCamera cam;
    cam.name = printable(name);
    auto K = matrix(*intri, "intri.yml", "K_" + name, {{3, 3}});
    if (!K) return K.error();
    const auto& k = *K;
    if (std::fabs(k[1]) > 1e-6 * std::fabs(k[0]) || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1) {
      return make_error("intri.yml: K_{} is not a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1] (skew is not supported)", cam.name);
    }
    core::Camera& c = cam.camera;
    c.fx = k[0];
    c.fy = k[4];
    c.cx = k[2] + 0.5;  // OpenCV's pixel centres sit at whole numbers, ours at +0.5
    c.cy = k[5] + 0.5;
    if (find(*intri, "dist_" + name)) {
      auto D = matrix(*intri, "intri.yml", "dist_" + name, {{1, 5}, {5, 1}, {1, 4}, {4, 1}});
      if (!D) return D.error();
      const auto& d = *D;
      cam.distortion = {d[0], d[1], d.size() == 5 ? d[4] : 0.0, d[2], d[3]};
      for (double v : d) {
        if (std::fabs(v) > 100) return make_error("intri.yml: dist_{} holds {}, not a lens", cam.name, v);
      }
    }
    const YamlEntry* h = find(*intri, "H_" + name);
    const YamlEntry* w = find(*intri, "W_" + name);
    if (h && w) {
      auto hv = yaml_number(h->kind == YamlEntry::kScalar ? h->scalar : std::string(), fmt::format("intri.yml line {} (H_{})", h->line, cam.name));
      if (!hv) return hv.error();
      auto wv = yaml_number(w->kind == YamlEntry::kScalar ? w->scalar : std::string(), fmt::format("intri.yml line {} (W_{})", w->line, cam.name));
      if (!wv) return wv.error();
      if (*hv < 1 || *wv < 1 || *hv > 16384 || *wv > 16384 || std::floor(*hv) != *hv || std::floor(*wv) != *wv) {
        return make_error("intri.yml: camera {} is {}x{} (1..16384 whole pixels a side)", cam.name, *wv, *hv);
      }
      c.width = static_cast<int>(*wv);
      c.height = static_cast<int>(*hv);
    } else if (auto it = sizes.find(name); it != sizes.end()) {
      c.width = it->second.first;
      c.height = it->second.second;
    } else {
      return make_error("intri.yml: camera {} has no H_/W_ and no image size was given for it (the import takes it from its images)", cam.name);
    }
    // World to camera: Rot_ (3x3) or R_ (Rodrigues), T_ in metres.
    Eigen::Matrix3d R;
    if (find(*extri, "Rot_" + name)) {
      auto m = matrix(*extri, "extri.yml", "Rot_" + name, {{3, 3}});
      if (!m) return m.error();
      R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m->data());
    } else {
      auto r = matrix(*extri, "extri.yml", "R_" + name, {{3, 1}, {1, 3}});
      if (!r) return make_error("{} (neither Rot_{} nor R_{} is there)", r.message(), cam.name, cam.name);
      const Eigen::Vector3d v((*r)[0], (*r)[1], (*r)[2]);
      const double angle = v.norm();
      if (angle > 1e3) return make_error("extri.yml: R_{} is a rotation of {} radians", cam.name, angle);
      R = angle > 0 ? Eigen::AngleAxisd(angle, v / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    }
    auto T = matrix(*extri, "extri.yml", "T_" + name, {{3, 1}, {1, 3}});
    if (!T) return T.error();
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) c.rotation[static_cast<size_t>(3 * row + col)] = R(row, col);
      c.translation[static_cast<size_t>(row)] = (*T)[static_cast<size_t>(row)];
    }
    if (auto s = core::validate_camera(c); !s) return make_error("camera {}: {}", cam.name, s.message());
    out.push_back(std::move(cam));
  }
  return out;
}

core::Result<std::vector<CalibratedCamera>> read_calibration(const std::filesystem::path& path, const ImageSizes& sizes, const CalibrationLimits& limits) {
  namespace fs = std::filesystem;
  const std::string name = path.filename().string();
  const auto ends = [&](std::string_view suffix) { return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0; };
  auto text_of = [&](const fs::path& p) -> core::Result<std::string> {
    auto bytes = core::read_file_bytes(p, limits.max_bytes, "calibration");
    if (!bytes) return bytes.error();
    return std::string(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  };
  if (ends(".qca.txt")) {
    auto text = text_of(path);
    if (!text) return text.error();
    auto cams = parse_qualisys_calibration(*text, limits);
    if (!cams) return make_error("{}: {}", path.string(), cams.message());
    return cams;
  }
  std::error_code ec;
  const fs::path dir = fs::is_directory(path, ec) ? path : (name == "intri.yml" || name == "extri.yml") ? path.parent_path() : fs::path();
  if (dir.empty()) return make_error("{}: not a calibration this reads (Qualisys *.qca.txt, OpenCV intri.yml + extri.yml)", path.string());
  auto intri = text_of(dir / "intri.yml");
  if (!intri) return intri.error();
  auto extri = text_of(dir / "extri.yml");
  if (!extri) return extri.error();
  auto cams = parse_opencv_calibration(*intri, *extri, sizes, limits);
  if (!cams) return make_error("{}: {}", dir.string(), cams.message());
  return cams;
}

std::array<double, 2> distort_normalized(const LensDistortion& d, double x, double y) {
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x), y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y};
}

std::array<double, 2> undistort_normalized(const LensDistortion& d, double x, double y) {
  double ux = x, uy = y;
  for (int i = 0; i < 20; ++i) {
    const auto [dx, dy] = distort_normalized(d, ux, uy);
    ux += x - dx;
    uy += y - dy;
  }
  return {ux, uy};
}

}  // namespace splatcast::train
