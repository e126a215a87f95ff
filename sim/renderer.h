// MuJoCo rendering through GLFW: a viewer window on a desktop, or a hidden window whose offscreen
// buffer is read back into an image (headless under xvfb-run -a).
#pragma once

#include <memory>

#include "ikinqp_common/scenario.h"
#include "mujoco_model.h"
#include "png_writer.h"

struct GLFWwindow;

namespace ikinqp::sim {

// A free camera looking at the workspace: at the arms' shoulders, from far enough to see all.
mjvCamera workspace_camera(const config::Scenario& scenario);

class Renderer {
 public:
  // `visible`: a viewer window of width x height [px]; else a hidden one for offscreen images.
  // Throws SetupError when there is no display (the message suggests xvfb-run -a).
  Renderer(const mjModel& m, const mjvCamera& camera, bool visible, int width = 1280,
           int height = 960);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Offscreen image of the current state (at most the model's offwidth x offheight).
  Image snapshot(const mjModel& m, const mjData& d);

  // Draws one frame in the window and handles its input (left drag: rotate, right drag: move).
  // False once the window was closed.
  bool show(const mjModel& m, const mjData& d);

 private:
  void update_scene(const mjModel& m, const mjData& d);

  GLFWwindow* window_ = nullptr;
  DataPtr data_;  // the copy that is drawn: the scene update needs a mutable mjData
  mjvCamera camera_{};
  mjvOption option_{};
  mjvScene scene_{};
  mjrContext context_{};
  int width_, height_;
  double last_x_ = 0.0, last_y_ = 0.0;
};

}  // namespace ikinqp::sim
