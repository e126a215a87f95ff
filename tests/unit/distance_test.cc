// Signed distances against oracles independent of distance.cc:
//  - support-function oracle: for convex A, B the signed distance is
//    max over unit n of [min_{a in A} n.a - max_{b in B} n.b] (separating-axis form; it also gives
//    minus the penetration depth when they overlap). Evaluated by dense direction sampling plus
//    local refinement, with the test's own support functions (box: all 8 corners).
//  - MuJoCo's narrow-phase functions (mjCOLLISIONFUNC) with a large margin, so that separated
//    pairs report positive contact.dist. MuJoCo 2.2 has dedicated functions for plane-*, sphere,
//    capsule, sphere-box, capsule-box and box-box; cylinder vs sphere/capsule/box/cylinder goes
//    through its libccd MPR path with no exact margin handling, so those pairs are checked by the
//    other oracles only.
//  - dense surface sampling for separated pairs: the min over sampled surface points of A of the
//    exact distance to B (and the reverse) is an upper bound that converges to the distance.
#include "ikinqp/distance.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace ikinqp {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// ---- test-own geometry (independent of distance.cc) -------------------------------------------

Vector3d oracle_support(const Shape& s, const Vector3d& u) {
  const Eigen::Matrix3d& r = s.pose.linear();
  const Vector3d& c = s.pose.translation();
  const Vector3d un = u.normalized();
  switch (s.type) {
    case ShapeType::kSphere:
      return c + s.radius * un;
    case ShapeType::kCapsule: {
      const Vector3d e0 = c + s.half_length * r.col(2), e1 = c - s.half_length * r.col(2);
      return (e0.dot(u) >= e1.dot(u) ? e0 : e1) + s.radius * un;
    }
    case ShapeType::kBox: {
      Vector3d best = c;
      double best_h = -std::numeric_limits<double>::infinity();
      for (int k = 0; k < 8; ++k) {
        const Vector3d corner = c + r * Vector3d((k & 1 ? 1 : -1) * s.half_extents.x(),
                                                 (k & 2 ? 1 : -1) * s.half_extents.y(),
                                                 (k & 4 ? 1 : -1) * s.half_extents.z());
        if (corner.dot(u) > best_h) {
          best_h = corner.dot(u);
          best = corner;
        }
      }
      return best;
    }
    case ShapeType::kCylinder: {
      // Each cap disc's support is its centre plus r times the in-plane direction (taken in
      // the local frame so that it stays in the cap plane when u is along the axis).
      const Vector3d z = r.col(2);
      const Vector3d ul = r.transpose() * u;
      const double rho = std::hypot(ul.x(), ul.y());
      const Vector3d radial =
          rho > 0.0 ? Vector3d(r * Vector3d(s.radius * ul.x() / rho, s.radius * ul.y() / rho, 0.0))
                    : Vector3d::Zero();
      const Vector3d top = c + s.half_length * z + radial, bottom = c - s.half_length * z + radial;
      return top.dot(u) >= bottom.dot(u) ? top : bottom;
    }
    case ShapeType::kHalfSpace:
      break;
  }
  throw std::logic_error("no support for half-space");
}

double h(const Shape& s, const Vector3d& u) {
  return u.dot(oracle_support(s, u));
}

double gap(const Shape& a, const Shape& b, const Vector3d& n) {
  return -h(a, -n) - h(b, n);
}

// Distance [m] from p to the shape (0 inside): exact closed forms per type.
double point_distance(const Shape& s, const Vector3d& p) {
  const Vector3d q = s.pose.linear().transpose() * (p - s.pose.translation());
  switch (s.type) {
    case ShapeType::kSphere:
      return std::max(0.0, q.norm() - s.radius);
    case ShapeType::kCapsule: {
      const double z = std::clamp(q.z(), -s.half_length, s.half_length);
      return std::max(0.0, (q - Vector3d(0, 0, z)).norm() - s.radius);
    }
    case ShapeType::kBox:
      return (q.cwiseAbs() - s.half_extents).cwiseMax(0.0).norm();
    case ShapeType::kCylinder: {
      const double dr = std::max(0.0, std::hypot(q.x(), q.y()) - s.radius);
      const double dz = std::max(0.0, std::abs(q.z()) - s.half_length);
      return std::hypot(dr, dz);
    }
    case ShapeType::kHalfSpace:
      return std::max(0.0, q.z());
  }
  return 0.0;
}

// Points on the surface, roughly evenly spaced about `step` [m] apart (edges and corners
// included for the box and cylinder).
std::vector<Vector3d> surface_samples(const Shape& s, double step) {
  std::vector<Vector3d> local;
  auto steps = [step](double len) {
    return std::max(2, static_cast<int>(std::ceil(len / step)) + 1);
  };
  auto sphere_pts = [&](double r, double z_sign_filter, double z_offset) {
    const int n = std::max(50, static_cast<int>(4 * kPi * r * r / (step * step)));
    for (int i = 0; i < n; ++i) {  // Fibonacci sphere
      const double z = 1.0 - 2.0 * (i + 0.5) / n;
      const double phi = i * kPi * (3.0 - std::sqrt(5.0));
      const Vector3d v(std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi),
                       z);
      if (z_sign_filter * v.z() < 0.0) continue;
      local.push_back(r * v + Vector3d(0, 0, z_offset));
    }
  };
  switch (s.type) {
    case ShapeType::kSphere:
      sphere_pts(s.radius, 0.0, 0.0);
      break;
    case ShapeType::kCapsule: {
      sphere_pts(s.radius, 1.0, s.half_length);
      sphere_pts(s.radius, -1.0, -s.half_length);
      const int nz = steps(2 * s.half_length), na = steps(2 * kPi * s.radius);
      for (int i = 0; i < nz; ++i)
        for (int j = 0; j < na; ++j) {
          const double a = 2 * kPi * j / na, z = -s.half_length + 2 * s.half_length * i / (nz - 1);
          local.emplace_back(s.radius * std::cos(a), s.radius * std::sin(a), z);
        }
      break;
    }
    case ShapeType::kBox: {
      const Vector3d& e = s.half_extents;
      for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        const int nu = steps(2 * e[u]), nv = steps(2 * e[v]);
        for (double side : {-1.0, 1.0})
          for (int i = 0; i < nu; ++i)
            for (int j = 0; j < nv; ++j) {
              Vector3d p;
              p[axis] = side * e[axis];
              p[u] = -e[u] + 2 * e[u] * i / (nu - 1);
              p[v] = -e[v] + 2 * e[v] * j / (nv - 1);
              local.push_back(p);
            }
      }
      break;
    }
    case ShapeType::kCylinder: {
      const int nz = steps(2 * s.half_length), na = steps(2 * kPi * s.radius), nr = steps(s.radius);
      for (int j = 0; j < na; ++j) {
        const double a = 2 * kPi * j / na;
        for (int i = 0; i < nz; ++i) {
          const double z = -s.half_length + 2 * s.half_length * i / (nz - 1);
          local.emplace_back(s.radius * std::cos(a), s.radius * std::sin(a), z);
        }
        for (int i = 0; i < nr; ++i)
          for (double side : {-1.0, 1.0}) {
            const double rr = s.radius * i / (nr - 1);
            local.emplace_back(rr * std::cos(a), rr * std::sin(a), side * s.half_length);
          }
      }
      break;
    }
    case ShapeType::kHalfSpace:
      break;
  }
  std::vector<Vector3d> world;
  world.reserve(local.size());
  for (const Vector3d& p : local) world.push_back(s.pose * p);
  return world;
}

double sampled_distance(const Shape& a, const Shape& b, double step) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vector3d& p : surface_samples(a, step)) best = std::min(best, point_distance(b, p));
  for (const Vector3d& p : surface_samples(b, step)) best = std::min(best, point_distance(a, p));
  return best;
}

struct Oracle {
  double distance;
  Vector3d normal;  // from B to A
};

// max over unit n of gap(n): dense Fibonacci start, then pattern search from the best starts.
Oracle support_oracle(const Shape& a, const Shape& b) {
  constexpr int kDirs = 2000;
  std::vector<std::pair<double, Vector3d>> starts;
  starts.reserve(kDirs);
  for (int i = 0; i < kDirs; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / kDirs;
    const double phi = i * kPi * (3.0 - std::sqrt(5.0));
    const Vector3d n(std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z);
    starts.emplace_back(gap(a, b, n), n);
  }
  std::partial_sort(starts.begin(), starts.begin() + 4, starts.end(),
                    [](const auto& x, const auto& y) { return x.first > y.first; });
  Oracle best{-std::numeric_limits<double>::infinity(), Vector3d::UnitZ()};
  for (int k = 0; k < 4; ++k) {
    Vector3d n = starts[static_cast<std::size_t>(k)].second;
    double g = starts[static_cast<std::size_t>(k)].first;
    for (double step = 0.05; step > 1e-9;) {
      const Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
      bool improved = false;
      for (int j = 0; j < 16; ++j) {
        const double ang = 2 * kPi * j / 16;
        const Vector3d m = (n + step * (std::cos(ang) * t1 + std::sin(ang) * t2)).normalized();
        const double gm = gap(a, b, m);
        if (gm > g) {
          g = gm;
          n = m;
          improved = true;
        }
      }
      // Expand after a success, shrink after a failure (pattern search).
      step = improved ? std::min(0.05, 2.0 * step) : 0.5 * step;
    }
    if (g > best.distance) best = {g, n};
  }
  return best;
}

// ---- MuJoCo narrow phase -----------------------------------------------------------------------

class MujocoPair {
 public:
  MujocoPair() {
    // Two geoms of every type; sizes and poses are overwritten per query.
    const char* xml = R"(<mujoco><worldbody>
      <geom name="p0" type="plane" size="0 0 1"/><geom name="p1" type="plane" size="0 0 1"/>
      <geom name="s0" type="sphere" size="0.1"/><geom name="s1" type="sphere" size="0.1"/>
      <geom name="c0" type="capsule" size="0.1 0.1"/><geom name="c1" type="capsule" size="0.1 0.1"/>
      <geom name="b0" type="box" size="0.1 0.1 0.1"/><geom name="b1" type="box" size="0.1 0.1 0.1"/>
      <geom name="y0" type="cylinder" size="0.1 0.1"/><geom name="y1" type="cylinder" size="0.1 0.1"/>
      </worldbody></mujoco>)";
    std::array<char, 1000> err{};
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    mj_makeEmptyFileVFS(&vfs, "pair.xml", static_cast<int>(std::char_traits<char>::length(xml)));
    const int f = mj_findFileVFS(&vfs, "pair.xml");
    std::copy(xml, xml + std::char_traits<char>::length(xml), static_cast<char*>(vfs.filedata[f]));
    m_ = mj_loadXML("pair.xml", &vfs, err.data(), static_cast<int>(err.size()));
    mj_deleteVFS(&vfs);
    if (!m_) throw std::runtime_error(std::string("MuJoCo: ") + err.data());
    d_ = mj_makeData(m_);
  }
  ~MujocoPair() {
    mj_deleteData(d_);
    mj_deleteModel(m_);
  }
  MujocoPair(const MujocoPair&) = delete;
  MujocoPair& operator=(const MujocoPair&) = delete;

  static int mj_type(ShapeType t) {
    switch (t) {
      case ShapeType::kHalfSpace:
        return mjGEOM_PLANE;
      case ShapeType::kSphere:
        return mjGEOM_SPHERE;
      case ShapeType::kCapsule:
        return mjGEOM_CAPSULE;
      case ShapeType::kBox:
        return mjGEOM_BOX;
      case ShapeType::kCylinder:
        return mjGEOM_CYLINDER;
    }
    return -1;
  }
  // True when MuJoCo 2.2 has an exact function with margin for this pair (see file comment).
  static bool supported(ShapeType a, ShapeType b) {
    if (a == ShapeType::kHalfSpace || b == ShapeType::kHalfSpace) return a != b;
    // MuJoCo 2.2's box-box is not an oracle for random poses: overlapping, its depth is not the
    // minimal translation (a corner 0.02 m into a face gives dist -0.01); separated with a
    // margin it can miss the closest feature pair by 0.27 m on pairs that the duality
    // certificate proves. Box-box is compared on the hand-built edge-edge case only.
    if (a == ShapeType::kBox && b == ShapeType::kBox) return false;
    return a != ShapeType::kCylinder && b != ShapeType::kCylinder;
  }

  // Minimum contact.dist with a margin of 1 m; A = geom1 so the normal (geom1 to geom2) flips.
  bool query(const Shape& a, const Shape& b, DistanceResult& out) {
    return supported(a.type, b.type) && query_any(a, b, out);
  }
  bool query_any(const Shape& a, const Shape& b, DistanceResult& out) {
    int ta = mj_type(a.type), tb = mj_type(b.type);
    const Shape* sa = &a;
    const Shape* sb = &b;
    bool swapped = false;
    if (ta > tb) {
      std::swap(ta, tb);
      std::swap(sa, sb);
      swapped = true;
    }
    const int g1 = 2 * ta_index(ta), g2 = 2 * ta_index(tb) + 1;
    place(g1, *sa);
    place(g2, *sb);
    std::array<mjContact, mjMAXCONPAIR> con{};
    const mjfCollision fn = mjCOLLISIONFUNC[ta][tb];
    if (!fn) return false;
    const int n = fn(m_, d_, con.data(), g1, g2, 1.0);
    if (n <= 0) return false;
    int best = 0;
    for (int i = 1; i < n; ++i)
      if (con[static_cast<std::size_t>(i)].dist < con[static_cast<std::size_t>(best)].dist)
        best = i;
    const mjContact& c = con[static_cast<std::size_t>(best)];
    const Vector3d normal12(c.frame[0], c.frame[1], c.frame[2]);
    const Vector3d pos(c.pos[0], c.pos[1], c.pos[2]);
    out.distance = c.dist;
    out.normal = swapped ? normal12 : Vector3d(-normal12);
    out.point_a = pos + 0.5 * c.dist * out.normal;
    out.point_b = pos - 0.5 * c.dist * out.normal;
    return true;
  }

 private:
  static int ta_index(int mjtype) {
    switch (mjtype) {
      case mjGEOM_PLANE:
        return 0;
      case mjGEOM_SPHERE:
        return 1;
      case mjGEOM_CAPSULE:
        return 2;
      case mjGEOM_BOX:
        return 3;
      default:
        return 4;
    }
  }
  void place(int g, const Shape& s) {
    mjtNum* size = m_->geom_size + 3 * g;
    switch (s.type) {
      case ShapeType::kSphere:
        size[0] = s.radius;
        break;
      case ShapeType::kCapsule:
      case ShapeType::kCylinder:
        size[0] = s.radius;
        size[1] = s.half_length;
        break;
      case ShapeType::kBox:
        for (int i = 0; i < 3; ++i) size[i] = s.half_extents[i];
        break;
      case ShapeType::kHalfSpace:
        size[0] = size[1] = 0.0;
        break;
    }
    m_->geom_rbound[g] = 10.0;
    for (int i = 0; i < 3; ++i) d_->geom_xpos[3 * g + i] = s.pose.translation()[i];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) d_->geom_xmat[9 * g + 3 * r + c] = s.pose.linear()(r, c);
  }
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
};

// ---- random shapes -----------------------------------------------------------------------------

Eigen::Isometry3d random_pose(std::mt19937& rng, double spread) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-spread, spread);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  t.translation() = Vector3d(u(rng), u(rng), u(rng));
  return t;
}

Shape random_shape(ShapeType type, std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> size(0.03, 0.25);
  Shape s;
  s.type = type;
  s.pose = random_pose(rng, spread);
  switch (type) {
    case ShapeType::kSphere:
      s.radius = size(rng);
      break;
    case ShapeType::kCapsule:
    case ShapeType::kCylinder:
      s.radius = size(rng);
      s.half_length = size(rng);
      break;
    case ShapeType::kBox:
      s.half_extents = Vector3d(size(rng), size(rng), size(rng));
      break;
    case ShapeType::kHalfSpace:
      break;
  }
  return s;
}

constexpr std::array<ShapeType, 4> kSolids = {ShapeType::kSphere, ShapeType::kCapsule,
                                              ShapeType::kBox, ShapeType::kCylinder};

bool closed_form(ShapeType a, ShapeType b) {
  auto swept = [](ShapeType t) { return t == ShapeType::kSphere || t == ShapeType::kCapsule; };
  return swept(a) && swept(b);
}

// Checks one pair against the support oracle (and MuJoCo where supported); returns |error|.
struct PairErrors {
  double dist = 0, normal = 0, mujoco = 0, invariant = 0, overlap = 0;
};

// Separated: weak duality gives gap(n) <= d_true <= |p_a - p_b| for any unit n and any p_a in A,
// p_b in B, so the result is certified when both ends agree with d (computed with the test's own
// support and point-distance functions). Overlapping: gap(n) along the returned normal must equal
// d (the overlap along n is real), and d must not be below a dense direction search of max gap
// (a deeper d would overestimate the penetration depth).
void check_pair(const Shape& a, const Shape& b, MujocoPair& mj, PairErrors& e) {
  DistanceResult r;
  ASSERT_EQ(signed_distance(a, b, r), DistanceStatus::kOk);
  ASSERT_NEAR(r.normal.norm(), 1.0, 1e-12);
  e.invariant = std::max(e.invariant, (r.point_a - r.point_b - r.distance * r.normal).norm());
  const double cert = std::abs(gap(a, b, r.normal) - r.distance);
  if (r.distance > 0.0) {
    e.dist = std::max(e.dist, cert);
    e.invariant = std::max(e.invariant, point_distance(a, r.point_a));
    e.invariant = std::max(e.invariant, point_distance(b, r.point_b));
  } else {
    e.overlap = std::max(e.overlap, cert);
    const Oracle o = support_oracle(a, b);
    e.normal = std::max(e.normal, o.distance - r.distance);
  }
  DistanceResult m;
  if (MujocoPair::supported(a.type, b.type) && r.distance < 0.9 && mj.query(a, b, m)) {
    // MuJoCo 2.2's sphere-box and capsule-box report, for deep overlaps (a core inside the
    // box), a contact distance smaller than the overlap along their own normal: for overlapping
    // pairs compare the overlap along MuJoCo's normal, which must not be smaller than ours.
    // MuJoCo 2.2's box-box reports overlapping contacts with a depth that is not the minimal
    // translation (a corner 0.02 m into a face gives dist -0.01): box-box is compared separated
    // only.
    if (r.distance < 0.0) {
      if (a.type == ShapeType::kBox && b.type == ShapeType::kBox) return;
      e.mujoco = std::max(e.mujoco, gap(a, b, m.normal) - r.distance);
      return;
    }
    e.mujoco = std::max(e.mujoco, std::abs(m.distance - r.distance));
  }
}

TEST(SignedDistance, AllSolidPairsMatchOracles) {
  MujocoPair mj;
  std::mt19937 rng(7);
  for (ShapeType ta : kSolids) {
    for (ShapeType tb : kSolids) {
      PairErrors e;
      int separated = 0, penetrating = 0;
      for (int trial = 0; trial < 100; ++trial) {
        const Shape a = random_shape(ta, rng, 0.25), b = random_shape(tb, rng, 0.25);
        check_pair(a, b, mj, e);
        DistanceResult r;
        signed_distance(a, b, r);
        (r.distance > 0 ? separated : penetrating)++;
        // Touching: translate A by -d n (the oracle's minimal translation): d becomes 0.
        if (trial % 5 == 0) {
          Shape at = a;
          at.pose.translation() -= r.distance * r.normal;
          DistanceResult rt;
          signed_distance(at, b, rt);
          e.dist = std::max(e.dist, std::abs(rt.distance));
        }
      }
      const bool exact = closed_form(ta, tb);
      // Tolerances: closed forms are exact to rounding; GJK is exact on polytopes and converges on
      // curved cylinder sides; overlapping GJK pairs go through MPR, whose depth is measured along
      // the portal direction and is not the minimal translation: see PenetrationDepthOfMpr below.
      const double tol = exact ? 1e-9 : 1e-6;
      EXPECT_LT(e.dist, tol) << shape_type_name(ta) << "-" << shape_type_name(tb);
      EXPECT_LT(e.mujoco, tol) << shape_type_name(ta) << "-" << shape_type_name(tb);
      EXPECT_LT(e.overlap, tol) << shape_type_name(ta) << "-" << shape_type_name(tb);
      EXPECT_LT(e.invariant, 1e-7) << shape_type_name(ta) << "-" << shape_type_name(tb);
      // The dense search is approximate (ridges of the gap function): 1e-4 m slack.
      EXPECT_LT(e.normal, 1e-4) << shape_type_name(ta) << "-" << shape_type_name(tb);
      EXPECT_GT(separated, 10);
      EXPECT_GT(penetrating, 10);
      std::printf(
          "%-9s %-9s certificate %.1e  mujoco %.1e  depth-vs-search %.1e  invariant %.1e  overlap "
          "%.1e (sep %d pen %d)\n",
          shape_type_name(ta), shape_type_name(tb), e.dist, e.mujoco, e.normal, e.invariant,
          e.overlap, separated, penetrating);
    }
  }
}

TEST(SignedDistance, SeparatedPairsMatchSurfaceSampling) {
  std::mt19937 rng(11);
  for (ShapeType ta : kSolids) {
    for (ShapeType tb : kSolids) {
      int checked = 0;
      double worst = 0;
      while (checked < 12) {
        const Shape a = random_shape(ta, rng, 0.3), b = random_shape(tb, rng, 0.3);
        DistanceResult r;
        signed_distance(a, b, r);
        if (r.distance <= 1e-3) continue;
        const double s = sampled_distance(a, b, 0.004);
        // Sampling is an upper bound of the distance: never below it, and close.
        EXPECT_GE(s, r.distance - 1e-9) << shape_type_name(ta) << "-" << shape_type_name(tb);
        worst = std::max(worst, s - r.distance);
        ++checked;
      }
      EXPECT_LT(worst, 2e-3) << shape_type_name(ta) << "-" << shape_type_name(tb);
    }
  }
}

TEST(SignedDistance, HalfSpacePairs) {
  MujocoPair mj;
  std::mt19937 rng(13);
  double worst = 0, worst_mj = 0;
  for (ShapeType t : kSolids) {
    for (int trial = 0; trial < 200; ++trial) {
      const Shape x = random_shape(t, rng, 0.3);
      const Eigen::Isometry3d hp = random_pose(rng, 0.2);
      const Shape hs =
          Shape::half_space(hp.linear().col(2), hp.linear().col(2).dot(hp.translation()));
      const Vector3d n = hs.pose.linear().col(2);
      const double off = n.dot(hs.pose.translation());
      const double oracle = -h(x, -n) - off;
      for (bool x_is_a : {true, false}) {
        DistanceResult r;
        ASSERT_EQ(x_is_a ? signed_distance(x, hs, r) : signed_distance(hs, x, r),
                  DistanceStatus::kOk);
        worst = std::max(worst, std::abs(r.distance - oracle));
        EXPECT_LT((r.normal - (x_is_a ? n : Vector3d(-n))).norm(), 1e-12);
        EXPECT_LT((r.point_a - r.point_b - r.distance * r.normal).norm(), 1e-12);
        const Vector3d on_plane = x_is_a ? r.point_b : r.point_a;
        EXPECT_NEAR(n.dot(on_plane), off, 1e-12);
        DistanceResult m;
        if (r.distance < 0.9 && (x_is_a ? mj.query(x, hs, m) : mj.query(hs, x, m))) {
          worst_mj = std::max(worst_mj, std::abs(m.distance - r.distance));
        }
      }
    }
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(worst_mj, 1e-9);
  DistanceResult r;
  EXPECT_EQ(signed_distance(Shape::half_space(Vector3d::UnitZ(), 0),
                            Shape::half_space(-Vector3d::UnitZ(), 1), r),
            DistanceStatus::kUnsupported);
}

TEST(SignedDistance, DegenerateCapsules) {
  MujocoPair mj;
  // Parallel capsules side by side with overlapping projections: d = 0.3 - 0.1 - 0.05.
  const Shape a = Shape::capsule(Vector3d(0, 0, 0), Vector3d(1, 0, 0), 0.1);
  const Shape b = Shape::capsule(Vector3d(0.4, 0.3, 0), Vector3d(1.6, 0.3, 0), 0.05);
  DistanceResult r;
  signed_distance(a, b, r);
  EXPECT_NEAR(r.distance, 0.15, 1e-12);
  EXPECT_TRUE(r.normal.isApprox(-Vector3d::UnitY(), 1e-12));
  // Witnesses in the middle of the overlap [0.4, 1] of the two projections.
  EXPECT_NEAR(r.point_a.x(), 0.7, 1e-12);
  EXPECT_NEAR(r.point_b.x(), 0.7, 1e-12);
  DistanceResult m;
  ASSERT_TRUE(mj.query(a, b, m));
  EXPECT_NEAR(m.distance, r.distance, 1e-12);
  // Collinear, end to end: the gap between the caps.
  const Shape c = Shape::capsule(Vector3d(1.5, 0, 0), Vector3d(2.5, 0, 0), 0.1);
  signed_distance(a, c, r);
  EXPECT_NEAR(r.distance, 0.3, 1e-12);
  EXPECT_TRUE(r.normal.isApprox(-Vector3d::UnitX(), 1e-12));
  // Antiparallel, nearly parallel.
  const Shape d = Shape::capsule(Vector3d(1, 0.2, 1e-13), Vector3d(0, 0.2, 0), 0.05);
  signed_distance(a, d, r);
  EXPECT_NEAR(r.distance, 0.05, 1e-12);
  // Zero-length capsule (a sphere) against a capsule, a box and a capsule of zero length.
  const Shape z = Shape::capsule(Vector3d(0.5, 0.5, 0), Vector3d(0.5, 0.5, 0), 0.1);
  signed_distance(z, a, r);
  EXPECT_NEAR(r.distance, 0.3, 1e-12);
  signed_distance(z, z, r);
  EXPECT_NEAR(r.distance, -0.2, 1e-12);
  EXPECT_NEAR(r.normal.norm(), 1.0, 1e-12);
  const Shape box =
      Shape::box(Eigen::Isometry3d(Eigen::Translation3d(0.5, 0.0, 0.0)), Vector3d(0.1, 0.2, 0.1));
  signed_distance(z, box, r);
  EXPECT_NEAR(r.distance, 0.2, 1e-9);
  ASSERT_TRUE(mj.query(z, box, m));
  EXPECT_NEAR(m.distance, r.distance, 1e-9);
  // Coincident centres: crossing capsules and concentric spheres.
  const Shape x1 = Shape::capsule(Vector3d(-1, 0, 0), Vector3d(1, 0, 0), 0.1);
  const Shape x2 = Shape::capsule(Vector3d(0, -1, 0), Vector3d(0, 1, 0), 0.2);
  signed_distance(x1, x2, r);
  EXPECT_NEAR(r.distance, -0.3, 1e-12);
  EXPECT_NEAR(r.normal.norm(), 1.0, 1e-12);
  EXPECT_LT((r.point_a - r.point_b - r.distance * r.normal).norm(), 1e-12);
  signed_distance(Shape::sphere(Vector3d(1, 2, 3), 0.1), Shape::sphere(Vector3d(1, 2, 3), 0.3), r);
  EXPECT_NEAR(r.distance, -0.4, 1e-12);
}

TEST(SignedDistance, BoxCornersAndEdges) {
  MujocoPair mj;
  const Vector3d he(0.1, 0.2, 0.3);
  const Shape box = Shape::box(Eigen::Isometry3d::Identity(), he);
  // Sphere off a corner along the diagonal.
  const Vector3d dir = Vector3d(1, 1, 1).normalized();
  const Shape s = Shape::sphere(he + 0.5 * dir, 0.1);
  DistanceResult r, m;
  signed_distance(s, box, r);
  EXPECT_NEAR(r.distance, 0.4, 1e-9);
  EXPECT_TRUE(r.point_b.isApprox(he, 1e-9));
  EXPECT_TRUE(r.normal.isApprox(dir, 1e-9));
  ASSERT_TRUE(mj.query(s, box, m));
  EXPECT_NEAR(m.distance, r.distance, 1e-9);
  // Box-box edge to edge: B rotated 45 degrees about z and about x, placed off the +x+y edge.
  Eigen::Isometry3d pb = Eigen::Isometry3d::Identity();
  pb.linear() = Eigen::AngleAxisd(kPi / 4, Vector3d::UnitX()).toRotationMatrix();
  const Vector3d off = Vector3d(1, 1, 0).normalized();
  pb.translation() = Vector3d(0.1, 0.2, 0) + off * (0.05 + 0.1);  // edge gap 0.05 in the xy plane
  const Shape b2 = Shape::box(pb, Vector3d(0.1 / std::sqrt(2.0) * std::sqrt(2.0), 0.1, 0.1));
  signed_distance(box, b2, r);
  const Oracle o = support_oracle(box, b2);
  EXPECT_NEAR(r.distance, o.distance, 1e-9);
  ASSERT_TRUE(mj.query_any(box, b2, m));
  EXPECT_NEAR(m.distance, r.distance, 1e-9);
  // Corner into a face, penetrating by 0.02.
  Eigen::Isometry3d pc = Eigen::Isometry3d::Identity();
  pc.linear() =
      Eigen::Quaterniond::FromTwoVectors(Vector3d(1, 1, 1), -Vector3d::UnitZ()).toRotationMatrix();
  const Vector3d hc(0.05, 0.05, 0.05);
  pc.translation() = Vector3d(0, 0, 0.3 - 0.02 + hc.norm());
  const Shape corner = Shape::box(pc, hc);
  signed_distance(corner, box, r);
  EXPECT_NEAR(r.distance, -0.02, 1e-6);
  EXPECT_TRUE(r.normal.isApprox(Vector3d::UnitZ(), 1e-6));
  // (MuJoCo 2.2's box-box reports -0.01 here, half the depth: not used as the oracle.)
  // Coincident centres: box in box (overlap along the thinnest axis), sphere at a box centre.
  const Shape inner = Shape::box(Eigen::Isometry3d::Identity(), Vector3d(0.05, 0.3, 0.4));
  signed_distance(inner, box, r);
  const Oracle oi = support_oracle(inner, box);
  EXPECT_NEAR(r.distance, oi.distance, 1e-6);  // -0.15 along x
  signed_distance(Shape::sphere(Vector3d::Zero(), 0.05), box, r);
  EXPECT_NEAR(r.distance, support_oracle(Shape::sphere(Vector3d::Zero(), 0.05), box).distance,
              1e-6);
}

// Deep overlaps of box and cylinder against everything (the EPA path): the overlap along the
// returned normal is real (gap(n) = d) and no direction found by the dense search has a smaller
// overlap (d >= search - tol: the depth is not over-estimated).
TEST(SignedDistance, DeepPenetration) {
  std::mt19937 rng(17);
  for (ShapeType ta : {ShapeType::kBox, ShapeType::kCylinder}) {
    for (ShapeType tb : kSolids) {
      double worst_over = 0, worst_gap = 0;
      int n = 0;
      while (n < 40) {
        const Shape a = random_shape(ta, rng, 0.1), b = random_shape(tb, rng, 0.1);
        DistanceResult r;
        ASSERT_EQ(signed_distance(a, b, r), DistanceStatus::kOk);
        if (r.distance >= 0) continue;
        const Oracle o = support_oracle(a, b);
        worst_over = std::max(worst_over, o.distance - r.distance);
        worst_gap = std::max(worst_gap, std::abs(gap(a, b, r.normal) - r.distance));
        ++n;
      }
      // Also where EPA on a curved cylinder side runs out of iterations: its last polytope's
      // closest face is the answer (it once reported a face the last step had replaced, 6e-5 m
      // too deep for cylinder-sphere).
      EXPECT_LT(worst_over, 1e-6) << shape_type_name(ta) << "-" << shape_type_name(tb);
      EXPECT_LT(worst_gap, 1e-6) << shape_type_name(ta) << "-" << shape_type_name(tb);
      std::printf("deep %-9s %-9s depth over-estimate %.1e m, overlap along n %.1e m\n",
                  shape_type_name(ta), shape_type_name(tb), worst_over, worst_gap);
    }
  }
}

}  // namespace
}  // namespace ikinqp
