// Runs a program (PATH lookup, this environment) and waits for it.
#pragma once

#include <string>
#include <vector>

namespace ikinqp::tools {

// The program's exit status; -1 when it could not start or did not exit normally.
int run_command(const std::vector<std::string>& args);

}  // namespace ikinqp::tools
