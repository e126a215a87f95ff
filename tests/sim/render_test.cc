// Headless rendering (run under xvfb-run -a by ctest): a scene's snapshot differs from the empty
// scene's, and the PNG round-trips. Without a display this fails; it never skips.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "mjcf_builder.h"
#include "png_writer.h"
#include "renderer.h"
#include "sanitizers.h"
#include "sim_test_util.h"

#if IKINQP_TEST_ASAN
// Mesa's DRI driver (swrast_dri.so under Xvfb) keeps blocks it allocated in its own globals and is
// unloaded (dlclose) before LeakSanitizer looks at exit: they would be reported as leaks from an
// unknown module (224 bytes in 4 blocks here). Under ASan this test unloads no library, so
// LeakSanitizer sees those globals and still checks everything else.
extern "C" int dlclose(void* /*handle*/) {
  return 0;
}
#endif

namespace ikinqp::sim {
namespace {

using testing::scenario;

TEST(Render, SceneDiffersFromTheEmptyScene) {
  ASSERT_NE(std::getenv("DISPLAY"), nullptr) << "no DISPLAY: run this test under xvfb-run -a";
  const config::Scenario sc = scenario("scenario2_sphere");
  Simulator sim(sc);
  config::Scenario empty = sc;
  empty.arms.clear();
  empty.environment.clear();
  Simulator nothing(empty);
  const mjvCamera camera = workspace_camera(sc);
  Image full, blank;
  {
    Renderer r(sim.model(), camera, false, 640, 480);
    full = r.snapshot(sim.model(), sim.data());
  }
  {
    Renderer r(nothing.model(), camera, false, 640, 480);
    blank = r.snapshot(nothing.model(), nothing.data());
  }
  ASSERT_EQ(full.rgb.size(), 640u * 480u * 3u);
  ASSERT_EQ(blank.rgb.size(), full.rgb.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < full.rgb.size(); i += 3) {
    const int d = std::abs(full.rgb[i] - blank.rgb[i]) +
                  std::abs(full.rgb[i + 1] - blank.rgb[i + 1]) +
                  std::abs(full.rgb[i + 2] - blank.rgb[i + 2]);
    differing += d > 30 ? 1 : 0;
  }
  const double fraction = static_cast<double>(differing) / (640.0 * 480.0);
  std::printf("[ render ] %.1f %% of the pixels differ from the empty scene\n", 100.0 * fraction);
  EXPECT_GT(fraction, 0.2);  // the floor, the arm and the ball

  const std::string path =
      (std::filesystem::temp_directory_path() / "ikinqp_sim_render_test.png").string();
  write_png(path, full);
  const Image back = read_png(path);
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_EQ(back.rgb, full.rgb);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ikinqp::sim
