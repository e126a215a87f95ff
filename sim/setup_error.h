// Refused set-up (bad scenario, URDF the sim cannot model, MuJoCo compile error): main() prints
// the message, which names what failed and where, and exits with status 2.
#pragma once

#include <stdexcept>

namespace ikinqp::sim {

class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ikinqp::sim
