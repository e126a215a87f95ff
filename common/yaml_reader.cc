#include "yaml_reader.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ikinqp_common/scenario_limits.h"

namespace ikinqp::config {

namespace fs = std::filesystem;

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Range::text() const {
  std::string s = std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
                  (hi_open ? ")" : "]");
  if (*unit) s += std::string(" ") + unit;
  if (!note.empty()) s += " (" + note + ")";
  return s;
}

std::string read_text(const std::string& path, const std::string& where) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw ConfigError(where + ": cannot open file '" + path + "': no such file");
  }
  // Checked before reading: a huge file would stall set-up.
  if (fs::file_size(path, ec) > limits::kMaxFileSize) {
    throw ConfigError(where + ": '" + path + "' is larger than " +
                      std::to_string(limits::kMaxFileSize >> 20) + " MiB");
  }
  std::ifstream in(path);
  if (!in) throw ConfigError(where + ": cannot open file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

YAML::Node load_yaml(const std::string& path) {
  const std::string text = read_text(path, path);
  try {
    return YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw ConfigError(path + ": line " + std::to_string(e.mark.line + 1) + ": nested " +
                      std::to_string(e.depth()) + " levels deep");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

std::string node_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "<list>";
  return n.IsMap() ? "<map>" : "<nothing>";
}

MapReader::MapReader(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {
  if (!node_.IsMap()) fail("expected a map, got '" + node_text(node_) + "'");
  std::set<std::string> keys;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) fail("expected text keys, got '" + node_text(kv.first) + "'");
    // yaml-cpp keeps the first of two equal keys: the second would be ignored silently.
    if (!keys.insert(kv.first.Scalar()).second) fail(kv.first.Scalar(), "duplicate key");
  }
}

void MapReader::fail(const std::string& what) const {
  throw ConfigError(file_ + ": " + (path_.empty() ? "<top>" : path_) + ": " + what);
}

void MapReader::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(file_ + ": " + child_path(key) + ": " + what);
}

std::string MapReader::child_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

YAML::Node MapReader::take(const std::string& key) {
  seen_.insert(key);
  YAML::Node n = node_[key];
  if (!n) fail(key, "missing required key");
  return n;
}

std::vector<std::string> MapReader::keys() const {
  std::vector<std::string> out;
  for (const auto& kv : node_) out.push_back(kv.first.Scalar());
  return out;
}

double MapReader::number(const std::string& key, const Range& range) {
  const double v = to_number(take(key), child_path(key));
  check(v, child_path(key), range, true);
  return v;
}

double MapReader::number(const std::string& key, double fallback, const Range& range) {
  if (has(key)) return number(key, range);
  seen_.insert(key);
  check(fallback, child_path(key), range, false);
  return fallback;
}

long long MapReader::integer(const std::string& key, long long fallback, long long lo, long long hi,
                             const std::string& note) {
  // Appended: GCC 12 warns (-Wrestrict, a false positive) on "[" + std::to_string(lo).
  std::string range = std::string("[").append(std::to_string(lo)).append(", ");
  range.append(std::to_string(hi)).append("]");
  if (!note.empty()) range.append(" (").append(note).append(")");
  long long v = fallback;
  if (has(key)) {
    const YAML::Node n = take(key);
    const std::string s = node_text(n);
    const char* first = s.data() + (s.size() > 1 && s[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(first, s.data() + s.size(), v);
    if (!n.IsScalar() || ec == std::errc::invalid_argument || end != s.data() + s.size()) {
      fail(key, "expected an integer in " + range + ", got '" + s + "'");
    }
    if (ec == std::errc::result_out_of_range || v < lo || v > hi) {
      fail(key, "expected an integer in " + range + ", got " + s);
    }
  } else {
    seen_.insert(key);
    if (v < lo || v > hi) {
      fail(key, "expected an integer in " + range + ", got " + std::to_string(v) + " (default)");
    }
  }
  return v;
}

std::string MapReader::text(const std::string& key) {
  YAML::Node n = take(key);
  if (!n.IsScalar()) fail(key, "expected a string, got '" + node_text(n) + "'");
  return n.Scalar();
}

std::string MapReader::text(const std::string& key, const std::string& fallback) {
  return has(key) ? text(key) : (seen_.insert(key), fallback);
}

std::string MapReader::name(const std::string& key, int max_length) {
  const std::string v = text(key);
  if (v.empty() || v.size() > static_cast<std::size_t>(max_length)) {
    fail(key, "expected a name of 1 to " + std::to_string(max_length) + " bytes, got " +
                  std::to_string(v.size()));
  }
  return v;
}

bool MapReader::flag(const std::string& key, bool fallback) {
  if (!has(key)) return seen_.insert(key), fallback;
  YAML::Node n = take(key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    fail(key, "expected true or false, got '" + node_text(n) + "'");
  }
  return v;
}

std::vector<double> MapReader::numbers(const std::string& key, const Range& range) {
  const YAML::Node n = take(key);
  const std::string where = child_path(key);
  if (!n.IsSequence()) fail(key, "expected a list of numbers, got '" + node_text(n) + "'");
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string item = where + "[" + std::to_string(i) + "]";
    out.push_back(to_number(n[i], item));
    check(out.back(), item, range, true);
  }
  return out;
}

Eigen::Vector3d MapReader::vec3(const std::string& key, const Range& range) {
  const std::vector<double> v = numbers(key, range);
  if (v.size() != 3) fail(key, "expected 3 numbers, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

Eigen::Vector3d MapReader::vec3(const std::string& key, const Eigen::Vector3d& fallback,
                                const Range& range) {
  return has(key) ? vec3(key, range) : (seen_.insert(key), fallback);
}

void MapReader::finish() const {
  for (const auto& kv : node_) {
    if (!seen_.count(kv.first.Scalar())) fail(kv.first.Scalar(), "unknown key");
  }
}

double MapReader::to_number(const YAML::Node& n, const std::string& where) const {
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
    throw ConfigError(file_ + ": " + where + ": expected a number, got '" + node_text(n) + "'");
  }
  if (!std::isfinite(v)) {
    throw ConfigError(file_ + ": " + where + ": expected a finite number, got '" + n.Scalar() +
                      "'");
  }
  return v;
}

void MapReader::check(double v, const std::string& where, const Range& range, bool given) const {
  if (range.contains(v)) return;
  throw ConfigError(file_ + ": " + where + ": expected a number in " + range.text() + ", got " +
                    format_number(v) + (given ? "" : " (default)"));
}

}  // namespace ikinqp::config
