// The wire scan: what lcm-gen's decoder is never shown. Valid packets pass; every truncation, wrong
// fingerprint, count or string length outside the receiver's sizes is refused, before anything is
// allocated (the counting allocator of tests/support/allocation_counter.h sees every malloc).
#include "ikinqp_protocol/wire_scan.h"

#include <gtest/gtest.h>

#include <climits>
#include <cstdlib>
#include <functional>
#include <random>

#include "allocation_counter.h"
#include "protocol_test_util.h"

namespace ikinqp::protocol {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace)
using ikinqp::testing::AllocationScope;

using Scan = bool (*)(const void*, int, const WireLimits&, Rejection&) noexcept;

struct Packet {
  const char* type;
  Scan scan;
  Bytes bytes;
};

// The limits a Decoder for toy_arms() sets (checked in LimitsFollowTheArms).
WireLimits toy_limits() {
  return {2, 3, kMaxContacts, kMaxNameLength};
}

std::vector<Packet> valid_packets() {
  const auto arms = toy_arms();
  return {{"STATE", scan_state, encode(valid_state(arms, 3))},
          {"COMMAND", scan_command, encode(valid_command(arms))},
          {"WAYPOINT", scan_waypoint, encode(valid_waypoint())},
          {"OBSTACLE", scan_obstacle, encode(valid_obstacle())}};
}

// Offsets in valid_state(toy_arms(), n): the STATE arms are "right" (3 joints), then "left".
std::size_t state_num_contacts() {
  std::size_t at = first_arm(kStateNumArms);
  for (const auto& [name, dof] : {std::pair{"right", 3}, std::pair{"left", 2}}) {
    at = dof_of_arm(at, name) + 4 + 3 * 8 * static_cast<std::size_t>(dof);
  }
  return at;
}
std::size_t command_second_arm() {
  return dof_of_arm(first_arm(kCommandNumArms), "left") + 4 + 3 * 8 * 2;
}

bool scan(const Packet& p, const Bytes& b, Rejection& why, int size = -1) {
  return p.scan(b.data(), size < 0 ? size_of(b) : size, toy_limits(), why);
}

TEST(WireScan, LimitsFollowTheArms) {
  const Decoder d(toy_arms());
  EXPECT_EQ(d.limits().arms, toy_limits().arms);
  EXPECT_EQ(d.limits().max_dof, toy_limits().max_dof);
  EXPECT_EQ(d.limits().max_contacts, toy_limits().max_contacts);
  EXPECT_EQ(d.limits().max_name, toy_limits().max_name);
}

TEST(WireScan, ValidPacketsOfEveryTypePass) {
  for (const Packet& p : valid_packets()) {
    Rejection why;
    EXPECT_TRUE(scan(p, p.bytes, why)) << p.type << ": " << why.view();
    EXPECT_EQ(why.code, Refusal::kNone) << p.type;
  }
  // Extra bytes after a message are LCM's business (it takes the message's length), not ours.
  for (Packet p : valid_packets()) {
    p.bytes.resize(p.bytes.size() + 5, 0xab);
    Rejection why;
    EXPECT_TRUE(scan(p, p.bytes, why)) << p.type << ": " << why.view();
  }
}

TEST(WireScan, EveryTruncationIsUndecodable) {
  for (const Packet& p : valid_packets()) {
    for (int cut = 0; cut < size_of(p.bytes); ++cut) {
      Rejection why;
      EXPECT_FALSE(scan(p, p.bytes, why, cut)) << p.type << " cut at " << cut;
      EXPECT_EQ(why.code, Refusal::kUndecodable)
          << p.type << " cut at " << cut << ": " << why.view();
    }
    Rejection why;
    EXPECT_FALSE(p.scan(nullptr, 0, toy_limits(), why)) << p.type;
    EXPECT_FALSE(p.scan(nullptr, 100, toy_limits(), why)) << p.type << ": no data, any size";
    EXPECT_FALSE(p.scan(p.bytes.data(), -1, toy_limits(), why)) << p.type;
    EXPECT_EQ(why.code, Refusal::kUndecodable) << p.type;
  }
}

TEST(WireScan, EveryTruncationIsRefusedByTheDecoderToo) {
  Decoder d(toy_arms());
  const std::vector<Packet> packets = valid_packets();
  const std::function<bool(const Bytes&, int, Rejection&)> decode[] = {
      [&](const Bytes& b, int n, Rejection& why) {
        StateInput s;
        return d.decode_state(b.data(), n, s, why);
      },
      [&](const Bytes& b, int n, Rejection& why) {
        CommandInput c;
        return d.decode_command(b.data(), n, c, why);
      },
      [&](const Bytes& b, int n, Rejection& why) {
        WaypointInput w;
        return d.decode_waypoint(b.data(), n, w, why);
      },
      [&](const Bytes& b, int n, Rejection& why) {
        ObstacleInput o;
        return d.decode_obstacle(b.data(), n, o, why);
      }};
  for (std::size_t t = 0; t < packets.size(); ++t) {
    const Bytes& b = packets[t].bytes;
    for (int cut = 0; cut < size_of(b); ++cut) {
      Rejection why;
      EXPECT_FALSE(decode[t](b, cut, why)) << packets[t].type << " cut at " << cut;
      EXPECT_EQ(why.code, Refusal::kUndecodable) << packets[t].type << " cut at " << cut;
    }
    // Nothing is left broken: the whole packet decodes after its truncations.
    Rejection why;
    EXPECT_TRUE(decode[t](b, size_of(b), why)) << packets[t].type << ": " << why.view();
  }
}

TEST(WireScan, AnotherTypeOrAFlippedFingerprintBitIsUndecodable) {
  const std::vector<Packet> packets = valid_packets();
  for (const Packet& as : packets) {
    for (const Packet& p : packets) {
      if (&as == &p) continue;
      Rejection why;
      EXPECT_FALSE(as.scan(p.bytes.data(), size_of(p.bytes), toy_limits(), why))
          << p.type << " read as " << as.type;
      EXPECT_EQ(why.code, Refusal::kUndecodable);
      EXPECT_NE(why.view().find("fingerprint"), std::string_view::npos) << why.view();
    }
    for (std::size_t bit = 0; bit < 64; ++bit) {
      Bytes b = as.bytes;
      b[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      Rejection why;
      EXPECT_FALSE(scan(as, b, why)) << as.type << " fingerprint bit " << bit;
      EXPECT_EQ(why.code, Refusal::kUndecodable);
    }
  }
}

constexpr std::int32_t kHuge[] = {-1, -100, INT_MIN, INT_MAX, 10000000};

void expect_too_large(const Packet& p, const Bytes& b, const std::string& what) {
  Rejection why;
  EXPECT_FALSE(scan(p, b, why)) << p.type << " " << what;
  EXPECT_EQ(why.code, Refusal::kTooLarge) << p.type << " " << what << ": " << why.view();
}

TEST(WireScan, CountsBeyondTheLimitsAreTooLarge) {
  const std::vector<Packet> packets = valid_packets();
  const Packet& state = packets[0];
  const Packet& command = packets[1];
  const std::size_t state_dof = dof_of_arm(first_arm(kStateNumArms), "right");
  const std::size_t command_dof = dof_of_arm(first_arm(kCommandNumArms), "left");
  const std::size_t command_dof2 = dof_of_arm(command_second_arm(), "right");
  std::vector<std::int32_t> arms(std::begin(kHuge), std::end(kHuge));
  std::vector<std::int32_t> dofs = arms;
  std::vector<std::int32_t> contacts = arms;
  arms.push_back(toy_limits().arms + 1);
  dofs.push_back(toy_limits().max_dof + 1);
  contacts.push_back(kMaxContacts + 1);
  for (std::int32_t n : arms) {
    for (const auto& [p, at] : {std::pair{&state, kStateNumArms}, {&command, kCommandNumArms}}) {
      Bytes b = p->bytes;
      put_i32(b, at, n);
      expect_too_large(*p, b, "num_arms " + std::to_string(n));
    }
  }
  for (std::int32_t n : dofs) {
    for (const auto& [p, at] :
         {std::pair{&state, state_dof}, {&command, command_dof}, {&command, command_dof2}}) {
      Bytes b = p->bytes;
      put_i32(b, at, n);
      expect_too_large(*p, b, "dof " + std::to_string(n) + " at " + std::to_string(at));
    }
  }
  for (std::int32_t n : contacts) {
    Bytes b = state.bytes;
    put_i32(b, state_num_contacts(), n);
    expect_too_large(state, b, "num_contacts " + std::to_string(n));
  }
}

TEST(WireScan, CountsAtTheLimitsPass) {
  const auto arms = toy_arms();
  ikinqp::state_t s = valid_state(arms, kMaxContacts);
  s.arms[1].dof = toy_limits().max_dof;  // "left" with 3 joints: a wrong dof, but not too large
  s.arms[1].q = s.arms[1].qd = s.arms[1].tau = {0.0, 0.0, 0.0};
  Rejection why;
  const Bytes b = encode(s);
  EXPECT_TRUE(scan_state(b.data(), size_of(b), toy_limits(), why)) << why.view();
  // No arm joints at all is a count in range, too.
  s = valid_state(arms, 0);
  s.arms[0].dof = 0;
  s.arms[0].q.clear(), s.arms[0].qd.clear(), s.arms[0].tau.clear();
  const Bytes zero = encode(s);
  EXPECT_TRUE(scan_state(zero.data(), size_of(zero), toy_limits(), why)) << why.view();
}

// Every string field of every type: the offset of its length in the valid packets.
struct StringField {
  std::size_t packet;
  std::size_t at;
  const char* name;
};
std::vector<StringField> string_fields() {
  const std::size_t contact = state_num_contacts() + 4;
  const std::size_t geom_b = contact + 4 + std::string("left/upper/0").size() + 1;
  const std::size_t link = kObstacleArm + 4 + std::string("left").size() + 1;
  return {{0, first_arm(kStateNumArms), "STATE arm name"},
          {0, contact, "STATE contact geom_a"},
          {0, geom_b, "STATE contact geom_b"},
          {1, first_arm(kCommandNumArms), "COMMAND arm name"},
          {1, command_second_arm(), "COMMAND second arm name"},
          {2, kWaypointArm, "WAYPOINT arm"},
          {3, kObstacleArm, "OBSTACLE arm"},
          {3, link, "OBSTACLE link"}};
}

TEST(WireScan, StringLengthsBelowOneAreMalformed) {
  // An LCM string always carries its NUL: a length of 0 or less is no string at all.
  const std::vector<Packet> packets = valid_packets();
  for (const StringField& f : string_fields()) {
    for (std::int32_t n : {0, -1, -100, INT_MIN}) {
      Bytes b = packets[f.packet].bytes;
      put_i32(b, f.at, n);
      Rejection why;
      EXPECT_FALSE(scan(packets[f.packet], b, why)) << f.name << " length " << n;
      EXPECT_EQ(why.code, Refusal::kUndecodable) << f.name << " length " << n << ": " << why.view();
    }
  }
}

TEST(WireScan, StringLengthsBeyondTheLimitAreTooLarge) {
  const std::vector<Packet> packets = valid_packets();
  for (const StringField& f : string_fields()) {
    for (std::int32_t n : {kMaxNameLength + 2, 10000000, INT_MAX}) {
      Bytes b = packets[f.packet].bytes;
      put_i32(b, f.at, n);
      expect_too_large(packets[f.packet], b, std::string(f.name) + " " + std::to_string(n));
    }
  }
}

TEST(WireScan, StringWithoutItsNulIsUndecodable) {
  const std::vector<Packet> packets = valid_packets();
  for (const StringField& f : string_fields()) {
    Bytes b = packets[f.packet].bytes;
    const std::size_t length = (std::size_t{b[f.at]} << 24) | (std::size_t{b[f.at + 1]} << 16) |
                               (std::size_t{b[f.at + 2]} << 8) | b[f.at + 3];
    ASSERT_EQ(b.at(f.at + 4 + length - 1), 0) << f.name;
    b[f.at + 4 + length - 1] = 'x';
    Rejection why;
    EXPECT_FALSE(scan(packets[f.packet], b, why)) << f.name;
    EXPECT_EQ(why.code, Refusal::kUndecodable) << f.name << ": " << why.view();
    EXPECT_NE(why.view().find("NUL"), std::string_view::npos) << why.view();
  }
}

TEST(WireScan, NamesOfTheLongestLengthPass) {
  ikinqp::waypoint_t w = valid_waypoint();
  w.arm.assign(kMaxNameLength, 'a');
  ikinqp::obstacle_t o = valid_obstacle();
  o.link.assign(kMaxNameLength, 'b');
  Rejection why;
  const Bytes wb = encode(w);
  const Bytes ob = encode(o);
  EXPECT_TRUE(scan_waypoint(wb.data(), size_of(wb), toy_limits(), why)) << why.view();
  EXPECT_TRUE(scan_obstacle(ob.data(), size_of(ob), toy_limits(), why)) << why.view();
  w.arm.push_back('a');
  const Bytes longer = encode(w);
  EXPECT_FALSE(scan_waypoint(longer.data(), size_of(longer), toy_limits(), why));
  EXPECT_EQ(why.code, Refusal::kTooLarge);
}

// --- Nothing is allocated for a refused packet -------------------------------------------------

// False when this build cannot count (AddressSanitizer keeps its own allocator).
bool counter_is_live() {
  AllocationScope scope;
  void* p = std::malloc(16);
  std::free(p);
  return scope.count() > 0;
}

TEST(WireScan, AFortyFourByteStateAskingForTenMillionArmsAllocatesNothing) {
  if (!counter_is_live()) GTEST_SKIP() << "allocations are not counted in this build";
  // Fingerprint, utime, sender, step, command_cycle, num_arms = 1e7: lcm-gen's decoder alone
  // would resize the arm vector to 10 million records before it noticed the packet ends.
  const Bytes full = encode(valid_state(toy_arms()));
  Bytes b(full.begin(), full.begin() + static_cast<long>(kStateNumArms + 4));
  ASSERT_EQ(b.size(), 44u);
  put_i32(b, kStateNumArms, 10000000);
  Decoder d(toy_arms());
  StateInput out;
  Rejection why;
  bool ok = true;
  long allocations = 0;
  {
    AllocationScope scope;
    ok = d.decode_state(b.data(), size_of(b), out, why);
    allocations = scope.count();
  }
  EXPECT_FALSE(ok);
  EXPECT_EQ(why.code, Refusal::kTooLarge) << why.view();
  EXPECT_EQ(allocations, 0);
  // The counter is live for the decoder: a fresh one decoding a valid STATE allocates.
  Decoder fresh(toy_arms());
  const Bytes valid = encode(valid_state(toy_arms()));
  {
    AllocationScope scope;
    ok = fresh.decode_state(valid.data(), size_of(valid), out, why);
    allocations = scope.count();
  }
  EXPECT_TRUE(ok) << why.view();
  EXPECT_GT(allocations, 0);
}

TEST(WireScan, NoOversizedCountOrLengthAllocatesThroughAnyDecoder) {
  if (!counter_is_live()) GTEST_SKIP() << "allocations are not counted in this build";
  const std::vector<Packet> packets = valid_packets();
  std::vector<std::pair<std::size_t, std::size_t>> fields = {
      {0, kStateNumArms},
      {0, dof_of_arm(first_arm(kStateNumArms), "right")},
      {0, state_num_contacts()},
      {1, kCommandNumArms},
      {1, dof_of_arm(first_arm(kCommandNumArms), "left")}};
  for (const StringField& f : string_fields()) fields.emplace_back(f.packet, f.at);
  Decoder d(toy_arms());
  for (const auto& [packet, at] : fields) {
    for (std::int32_t n : kHuge) {
      Bytes b = packets[packet].bytes;
      put_i32(b, at, n);
      StateInput s;
      CommandInput c;
      WaypointInput w;
      ObstacleInput o;
      Rejection why;
      bool ok = true;
      long allocations = 0;
      {
        AllocationScope scope;
        switch (packet) {
          case 0:
            ok = d.decode_state(b.data(), size_of(b), s, why);
            break;
          case 1:
            ok = d.decode_command(b.data(), size_of(b), c, why);
            break;
          case 2:
            ok = d.decode_waypoint(b.data(), size_of(b), w, why);
            break;
          default:
            ok = d.decode_obstacle(b.data(), size_of(b), o, why);
            break;
        }
        allocations = scope.count();
      }
      EXPECT_FALSE(ok) << packets[packet].type << " field at " << at << " = " << n;
      EXPECT_EQ(allocations, 0) << packets[packet].type << " field at " << at << " = " << n;
    }
  }
}

// --- The scan is enough for lcm-gen -------------------------------------------------------------

// 1 to 3 flipped bytes or small counts and lengths (-1 .. 10) written anywhere, and one time in
// four a cut.
void mutate(Bytes& b, std::mt19937& rng) {
  const auto pick = [&](std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  };
  const int edits = 1 + static_cast<int>(pick(3));
  for (int e = 0; e < edits; ++e) {
    const std::size_t at = kHash + pick(b.size() - kHash);
    if (pick(2) == 0 || at + 4 > b.size()) {
      b[at] = static_cast<std::uint8_t>(pick(256));
    } else {
      put_i32(b, at, static_cast<std::int32_t>(pick(12)) - 1);
    }
  }
  if (pick(4) == 0) b.resize(pick(b.size()) + 1);
}

// Seeded mutations of valid packets (flipped bytes, small counts and lengths written anywhere,
// cuts): whatever the scan passes, lcm-gen's decoder decodes, within the packet.
TEST(WireScan, WhatThePassesScanLcmGenDecodes) {
  std::mt19937 rng(20240611);
  const std::vector<Packet> packets = valid_packets();
  int passed = 0;
  for (int trial = 0; trial < 40000; ++trial) {
    const Packet& p = packets[static_cast<std::size_t>(trial) % packets.size()];
    Bytes b = p.bytes;
    mutate(b, rng);
    Rejection why;
    if (!scan(p, b, why)) continue;
    ++passed;
    int used = -1;
    try {
      switch (static_cast<std::size_t>(trial) % packets.size()) {
        case 0:
          used = ikinqp::state_t().decode(b.data(), 0, size_of(b));
          break;
        case 1:
          used = ikinqp::command_t().decode(b.data(), 0, size_of(b));
          break;
        case 2:
          used = ikinqp::waypoint_t().decode(b.data(), 0, size_of(b));
          break;
        default:
          used = ikinqp::obstacle_t().decode(b.data(), 0, size_of(b));
          break;
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << p.type << " trial " << trial << ": lcm-gen threw " << e.what();
    }
    EXPECT_GE(used, 0) << p.type << " trial " << trial;
    EXPECT_LE(used, size_of(b)) << p.type << " trial " << trial;
  }
  EXPECT_GT(passed, 1000);  // the property was exercised, not vacuous
}

// The same for OBSTACLE SETs (three primitives, limits of eight): the four array counts agree
// with num_primitives whenever the scan passes, so lcm-gen never reads past the packet.
TEST(WireScan, WhatTheScanPassesOfASetLcmGenDecodes) {
  std::mt19937 rng(20261218);
  WireLimits limits = toy_limits();
  limits.max_set_size = 8;
  const Bytes valid = encode(sphere_set(0, 3));
  int passed = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Bytes b = valid;
    mutate(b, rng);
    Rejection why;
    if (!scan_obstacle(b.data(), size_of(b), limits, why)) continue;
    ++passed;
    ikinqp::obstacle_t m{};
    int used = -1;
    try {
      used = m.decode(b.data(), 0, size_of(b));
    } catch (const std::exception& e) {
      ADD_FAILURE() << "trial " << trial << ": lcm-gen threw " << e.what();
    }
    ASSERT_GE(used, 0) << "trial " << trial;
    EXPECT_LE(used, size_of(b)) << "trial " << trial;
    EXPECT_LE(m.num_primitives, limits.max_set_size) << "trial " << trial;
    EXPECT_EQ(m.num_position_values, 3 * m.num_primitives) << "trial " << trial;
    EXPECT_EQ(m.num_orientation_values, 4 * m.num_primitives) << "trial " << trial;
    EXPECT_EQ(m.num_size_values, 3 * m.num_primitives) << "trial " << trial;
  }
  EXPECT_GT(passed, 1000);
}

}  // namespace
}  // namespace ikinqp::protocol
