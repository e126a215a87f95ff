// Seeded sphere clouds for the scaling benchmark: spread over a box around the arms, about a
// tenth of them within 0.3 m of an arm link at the start configuration (none below d_infl + 1 cm
// of a link, so no cycle starts in a clearance violation).
#pragma once

#include <Eigen/Core>
#include <random>
#include <vector>

#include "ikinqp/controller.h"
#include "ikinqp/distance.h"
#include "ikinqp_common/scenario.h"

namespace ikinqp::bench {

// Link shapes of every arm at the scenario's q_init, in the world frame.
inline std::vector<Shape> link_shapes(const config::Scenario& sc, const Controller& c) {
  std::vector<Shape> out;
  for (int a = 0; a < c.num_arms(); ++a) {
    const ArmModel& m = c.arm_model(a);
    ArmData data(m);
    const auto& q = sc.arms[static_cast<std::size_t>(a)].q_init;
    forward_kinematics(m, Eigen::Map<const Eigen::VectorXd>(q.data(), m.dof()), data);
    for (const config::LinkShape& s : sc.arms[static_cast<std::size_t>(a)].collision.shapes) {
      out.push_back(
          world_shape(s.shape, data.link_pose[static_cast<std::size_t>(m.link_index(s.link))]));
    }
  }
  return out;
}

inline double distance_to_links(const std::vector<Shape>& links, const Shape& s) {
  double d = 1e9;
  for (const Shape& l : links) {
    DistanceResult r;
    signed_distance(l, s, r);
    d = std::min(d, r.distance);
  }
  return d;
}

// count spheres of radius 2-5 cm: one in near_every within [near_min, 0.3] m of the links (none
// when near_every is 0), the others farther than 0.3 m, in the box lo..hi [m].
inline std::vector<Shape> sphere_cloud(const std::vector<Shape>& links, int count,
                                       const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                       double near_min, unsigned seed, int near_every = 10) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Shape> out;
  for (int i = 0; i < count; ++i) {
    const bool near = near_every > 0 && i % near_every == 0;
    for (;;) {
      const Eigen::Vector3d p =
          lo + (hi - lo).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      const Shape s = Shape::sphere(p, 0.02 + 0.03 * u(rng));
      const double d = distance_to_links(links, s);
      if (near ? (d >= near_min && d <= 0.3) : d > 0.3) {
        out.push_back(s);
        break;
      }
    }
  }
  return out;
}

}  // namespace ikinqp::bench
