// Names of things as every process reports them (STATUS, the sim's contacts, the report).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace ikinqp::protocol {

// A runtime obstacle is named after its sender's id: "obstacle/<id>".
inline int obstacle_name(char* out, std::size_t size, int id) noexcept {
  return std::snprintf(out, size, "obstacle/%d", id);
}
inline std::string obstacle_name(int id) {
  return "obstacle/" + std::to_string(id);
}

// A primitive of an obstacle set: "obstacle_set/<set>#<element>" (as the core's
// Controller::pair_name() names it).
inline int obstacle_set_name(char* out, std::size_t size, int set, int element) noexcept {
  return std::snprintf(out, size, "obstacle_set/%d#%d", set, element);
}
inline std::string obstacle_set_name(int set, int element) {
  return "obstacle_set/" + std::to_string(set) + "#" + std::to_string(element);
}

}  // namespace ikinqp::protocol
