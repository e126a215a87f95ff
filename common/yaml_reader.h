// Reading YAML files key by key (private to ikinqp_common): every refusal is a ConfigError of one
// line "FILE: KEY.PATH: what was expected, got what".
#pragma once

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "ikinqp_common/scenario.h"

namespace ikinqp::config {

// Accepted values of a number: [lo, hi], an end excluded when open; `unit` and `note` (why the
// bound, e.g. "xi < rate") go into the message.
struct Range {
  double lo;
  double hi;
  const char* unit = "";
  bool lo_open = false;
  bool hi_open = false;
  std::string note = {};

  bool contains(double v) const noexcept {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const;  // "(0, 1000] Hz (note)"
};

// Text of a regular file of at most limits::kMaxFileSize bytes; `where` starts the message.
std::string read_text(const std::string& path, const std::string& where);

// A YAML file as a node; refusals name the file (and the line for syntax errors).
YAML::Node load_yaml(const std::string& path);

std::string format_number(double v);  // %.6g

// A YAML map being read: every key must be consumed, so finish() refuses unknown ones; duplicate
// keys are refused on construction.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string file, std::string path);

  [[noreturn]] void fail(const std::string& what) const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string child_path(const std::string& key) const;
  const std::string& file() const { return file_; }

  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node take(const std::string& key);  // refuses a missing key
  void take_optional(const std::string& key) { seen_.insert(key); }
  std::vector<std::string> keys() const;  // in file order
  MapReader map(const std::string& key) { return {take(key), file_, child_path(key)}; }

  // Numbers: finite and in `range`; a missing key gives `fallback`, checked the same way.
  double number(const std::string& key, const Range& range);
  double number(const std::string& key, double fallback, const Range& range);
  // An integer in [lo, hi], written in decimal, checked on its text before any conversion (no
  // wrap-around); `note` says what the range is.
  long long integer(const std::string& key, long long fallback, long long lo, long long hi,
                    const std::string& note = "");
  std::string text(const std::string& key);
  std::string text(const std::string& key, const std::string& fallback);
  // A non-empty string of at most max_length bytes.
  std::string name(const std::string& key, int max_length);
  bool flag(const std::string& key, bool fallback);
  // A list of numbers, each in `range`.
  std::vector<double> numbers(const std::string& key, const Range& range);
  Eigen::Vector3d vec3(const std::string& key, const Range& range);
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback, const Range& range);
  template <typename Enum>
  Enum choice(const std::string& key, std::initializer_list<std::pair<const char*, Enum>> options,
              Enum fallback);

  void finish() const;

 private:
  double to_number(const YAML::Node& n, const std::string& where) const;
  void check(double v, const std::string& where, const Range& range, bool given) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> seen_;
};

// What a node holds, for messages: its scalar, "<list>", "<map>" or "<nothing>".
std::string node_text(const YAML::Node& n);

template <typename Enum>
Enum MapReader::choice(const std::string& key,
                       std::initializer_list<std::pair<const char*, Enum>> options, Enum fallback) {
  if (!has(key)) return seen_.insert(key), fallback;
  const std::string v = text(key);
  std::string names;
  for (const auto& [option, value] : options) {
    if (v == option) return value;
    names += names.empty() ? option : std::string(", ") + option;
  }
  fail(key, "expected one of " + names + ", got '" + v + "'");
}

}  // namespace ikinqp::config
