#include "mujoco_model.h"

#include <array>
#include <cstring>

#include "setup_error.h"

namespace ikinqp::sim {
namespace {

struct VfsDeleter {
  void operator()(mjVFS* v) const noexcept {
    mj_deleteVFS(v);
    delete v;
  }
};

}  // namespace

ModelPtr compile_mjcf(const std::string& mjcf, const std::string& what) {
  // mjVFS is megabytes of fixed arrays: heap, not stack.
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* file = "ikinqp_sim.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(mjcf.size())) != 0) {
    throw SetupError(what + ": MuJoCo virtual file system refused the model text");
  }
  std::memcpy(vfs->filedata[vfs->nfile - 1], mjcf.data(), mjcf.size());
  std::array<char, 1024> error{};
  mjModel* m = mj_loadXML(file, vfs.get(), error.data(), static_cast<int>(error.size()));
  if (m == nullptr) throw SetupError(what + ": MuJoCo compile error: " + error.data());
  return ModelPtr(m);
}

DataPtr make_data(const mjModel& m) {
  mjData* d = mj_makeData(&m);
  if (d == nullptr) throw SetupError("MuJoCo: cannot allocate mjData");
  return DataPtr(d);
}

int require_id(const mjModel& m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(&m, type, name.c_str());
  if (id < 0)
    throw SetupError("MuJoCo model has no " + std::string(mju_type2Str(type)) + " '" + name + "'");
  return id;
}

}  // namespace ikinqp::sim
