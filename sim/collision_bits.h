// contype/conaffinity masks. MuJoCo collides two geoms when (type_a & affinity_b) or
// (type_b & affinity_a) is non-zero. Bit 0: arm geoms; bit 1: world and free obstacles; bit 2+k:
// arm k. Arms collide with everything; world geoms and free obstacles only with arms (static
// pairs are never worth checking); an obstacle attached to arm k collides with every arm but k,
// because a payload is part of its arm's tree (and a mocap payload pressing on its own carrier
// would push the arm with forces the real payload never exerts).
#pragma once

namespace ikinqp::sim::collision_bits {

inline constexpr int kMaxArms = 29;  // bits 2..30 of an int

inline constexpr int arm_type(int arm) {
  return 1 | (1 << (arm + 2));
}
inline constexpr int kArmAffinity = 1;
inline constexpr int kWorldType = 2;
inline constexpr int kWorldAffinity = 1;

// Affinity of an obstacle attached to `arm` in a model with `num_arms` arms.
inline constexpr int attached_affinity(int arm, int num_arms) {
  int mask = 0;
  for (int k = 0; k < num_arms; ++k) {
    if (k != arm) mask |= 1 << (k + 2);
  }
  return mask;
}

}  // namespace ikinqp::sim::collision_bits
