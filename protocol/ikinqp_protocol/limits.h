// Sizes every process agrees on: what a message may carry, so that a decoder checks a packet
// against them before it allocates anything (one place for the whole system).
#pragma once

#include <cstddef>

namespace ikinqp::protocol {

inline constexpr int kMaxArms = 8;                // arms in one scenario
inline constexpr int kMaxArmDof = 16;             // joints of one arm
inline constexpr int kMaxContacts = 256;          // contacts in one STATE
inline constexpr int kMaxNameLength = 128;        // bytes of an arm, link or geom name
inline constexpr int kMaxObstacleCapacity = 64;   // single runtime obstacle slots (each can be
                                                  // attached, so each is scanned every cycle)
inline constexpr int kMaxObstacleSets = 16;       // obstacle sets (perception frames)
inline constexpr int kMaxObstacleSetSize = 1024;  // primitives in one set, one OBSTACLE message
inline constexpr int kMaxPairCapacity = 4096;     // pairs (collision rows) per cycle

}  // namespace ikinqp::protocol
