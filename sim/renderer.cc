#include "renderer.h"

#include <GLFW/glfw3.h>

#include <algorithm>

#include "setup_error.h"

namespace ikinqp::sim {

mjvCamera workspace_camera(const config::Scenario& sc) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const config::ArmConfig& a : sc.arms) centre += a.base.translation();
  if (!sc.arms.empty()) centre /= static_cast<double>(sc.arms.size());
  double spread = 0.0;
  for (const config::ArmConfig& a : sc.arms) {
    spread = std::max(spread, (a.base.translation() - centre).norm());
  }
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  // Gen3 reaches about 0.9 m from its shoulder, 0.28 m above the base.
  cam.lookat[0] = centre.x();
  cam.lookat[1] = centre.y();
  cam.lookat[2] = centre.z() + 0.4;
  cam.distance = 2.3 + 2.0 * spread;
  cam.azimuth = 135.0;
  cam.elevation = -20.0;
  return cam;
}

Renderer::Renderer(const mjModel& m, const mjvCamera& camera, bool visible, int width, int height)
    : data_(make_data(m)), camera_(camera), width_(width), height_(height) {
  if (glfwInit() != GLFW_TRUE) {
    throw SetupError("GLFW: cannot initialise (no display? run headless under xvfb-run -a)");
  }
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  window_ =
      glfwCreateWindow(visible ? width : 64, visible ? height : 64, "ikinqp-sim", nullptr, nullptr);
  if (window_ == nullptr) {
    glfwTerminate();
    throw SetupError("GLFW: cannot create an OpenGL window (no display? try xvfb-run -a)");
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(visible ? 1 : 0);
  mjv_defaultOption(&option_);
  mjv_defaultScene(&scene_);
  mjr_defaultContext(&context_);
  mjv_makeScene(&m, &scene_, 2000);
  mjr_makeContext(&m, &context_, mjFONTSCALE_150);
  if (context_.currentBuffer < 0) {
    throw SetupError("MuJoCo: cannot create a rendering context");
  }
}

Renderer::~Renderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  if (window_ != nullptr) glfwDestroyWindow(window_);
  glfwTerminate();
}

void Renderer::update_scene(const mjModel& m, const mjData& d) {
  mj_copyData(data_.get(), &m, &d);
  mjv_updateScene(&m, data_.get(), &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
}

Image Renderer::snapshot(const mjModel& m, const mjData& d) {
  glfwMakeContextCurrent(window_);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  const mjrRect viewport{0, 0, std::min(width_, context_.offWidth),
                         std::min(height_, context_.offHeight)};
  update_scene(m, d);
  mjr_render(viewport, &scene_, &context_);
  Image img;
  img.width = viewport.width;
  img.height = viewport.height;
  std::vector<unsigned char> bottom_up(static_cast<std::size_t>(img.width) * img.height * 3);
  mjr_readPixels(bottom_up.data(), nullptr, viewport, &context_);
  // OpenGL rows start at the bottom; PNG rows at the top.
  const std::size_t row = static_cast<std::size_t>(img.width) * 3;
  img.rgb.resize(bottom_up.size());
  for (int y = 0; y < img.height; ++y) {
    std::copy_n(bottom_up.begin() + static_cast<std::ptrdiff_t>(row * (img.height - 1 - y)), row,
                img.rgb.begin() + static_cast<std::ptrdiff_t>(row * y));
  }
  return img;
}

bool Renderer::show(const mjModel& m, const mjData& d) {
  if (glfwWindowShouldClose(window_)) return false;
  glfwMakeContextCurrent(window_);
  glfwPollEvents();
  double x = 0.0, y = 0.0;
  glfwGetCursorPos(window_, &x, &y);
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  const bool left = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  const bool right = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
  if ((left || right) && h > 0) {
    const mjtMouse action = left ? mjMOUSE_ROTATE_V : mjMOUSE_MOVE_V;
    mjv_moveCamera(&m, action, (x - last_x_) / h, (y - last_y_) / h, &scene_, &camera_);
  }
  last_x_ = x;
  last_y_ = y;
  mjr_setBuffer(mjFB_WINDOW, &context_);
  update_scene(m, d);
  mjr_render(mjrRect{0, 0, w, h}, &scene_, &context_);
  glfwSwapBuffers(window_);
  return !glfwWindowShouldClose(window_);
}

}  // namespace ikinqp::sim
