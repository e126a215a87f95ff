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

}  // namespace ikinqp::protocol
