// Decoding the messages of an lcm-logger log in the log checkers of the process tests.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <exception>

namespace ikinqp::testing {

// False (never a throw) when the event does not decode as T.
template <typename T>
bool decode(const lcm::LogEvent& e, T& out) {
  try {
    return out.decode(e.data, 0, static_cast<int>(e.datalen)) >= 0;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace ikinqp::testing
