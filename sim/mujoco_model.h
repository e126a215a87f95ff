// Owning handles for MuJoCo objects, and compiling MJCF text held in memory.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

namespace ikinqp::sim {

struct ModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Compiles `mjcf` through a virtual file system (no temp files). `what` names the source in the
// SetupError thrown with MuJoCo's message on failure.
ModelPtr compile_mjcf(const std::string& mjcf, const std::string& what);

DataPtr make_data(const mjModel& m);

// Id of a named MuJoCo object; throws SetupError naming it when absent.
int require_id(const mjModel& m, mjtObj type, const std::string& name);

}  // namespace ikinqp::sim
