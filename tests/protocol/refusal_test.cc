// refusal.h: the codes are status_t's REFUSED_* constants, 1 .. NUM_REFUSAL_CODES - 1 without a
// gap, each with its own name; refuse() fills a fixed, NUL-terminated buffer whatever it is given.
#include "ikinqp_protocol/refusal.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace ikinqp::protocol {
namespace {

// Every enumerator, listed here by hand: a new one must be added to the test too.
constexpr Refusal kAll[] = {Refusal::kUndecodable,   Refusal::kTooLarge,
                            Refusal::kUnknownArm,    Refusal::kArmCount,
                            Refusal::kWrongDof,      Refusal::kNonFinite,
                            Refusal::kOutOfRange,    Refusal::kNonUnitQuaternion,
                            Refusal::kBadSize,       Refusal::kBadDuration,
                            Refusal::kUnknownEnum,   Refusal::kUnknownLink,
                            Refusal::kUnknownId,     Refusal::kFull,
                            Refusal::kOtherSender,   Refusal::kJointLimit,
                            Refusal::kVelocityLimit, Refusal::kAttachment};

TEST(Refusal, CodesAreContiguousFromOneToTheCount) {
  std::set<int> codes;
  for (Refusal r : kAll) codes.insert(wire(r));
  EXPECT_EQ(codes.size(), std::size(kAll));  // distinct
  EXPECT_EQ(*codes.begin(), 1);
  EXPECT_EQ(*codes.rbegin(), kNumRefusals - 1);
  EXPECT_EQ(static_cast<int>(codes.size()), kNumRefusals - 1);  // no gap
  EXPECT_EQ(kNumRefusals, +ikinqp::status_t::NUM_REFUSAL_CODES);
  EXPECT_EQ(wire(Refusal::kNone), 0);  // refusals[0] of STATUS is unused
}

TEST(Refusal, CodesAreTheStatusConstants) {
  using S = ikinqp::status_t;
  EXPECT_EQ(wire(Refusal::kUndecodable), +S::REFUSED_UNDECODABLE);
  EXPECT_EQ(wire(Refusal::kTooLarge), +S::REFUSED_TOO_LARGE);
  EXPECT_EQ(wire(Refusal::kNonFinite), +S::REFUSED_NON_FINITE);
  EXPECT_EQ(wire(Refusal::kOtherSender), +S::REFUSED_OTHER_SENDER);
  EXPECT_EQ(wire(Refusal::kAttachment), +S::REFUSED_ATTACHMENT);
  // The values lcmtypes/status_t.lcm documents.
  EXPECT_EQ(wire(Refusal::kUndecodable), 1);
  EXPECT_EQ(wire(Refusal::kUnknownId), 13);
  EXPECT_EQ(wire(Refusal::kAttachment), 18);
}

TEST(Refusal, NamesAreDistinctAndSaySomething) {
  std::set<std::string> names;
  for (Refusal r : kAll) {
    const std::string name = refusal_name(r);
    EXPECT_FALSE(name.empty()) << wire(r);
    EXPECT_NE(name, "?") << wire(r);
    EXPECT_NE(name, "none") << wire(r);
    names.insert(name);
  }
  EXPECT_EQ(names.size(), std::size(kAll));
  EXPECT_STREQ(refusal_name(Refusal::kNone), "none");
  EXPECT_STREQ(refusal_name(static_cast<Refusal>(kNumRefusals)), "?");
}

TEST(Refusal, RefuseTruncatesIntoItsBuffer) {
  Rejection why;
  const std::string long_text(1000, 'x');
  refuse(why, Refusal::kUnknownArm, "unknown arm '%s'", long_text.c_str());
  EXPECT_EQ(why.code, Refusal::kUnknownArm);
  EXPECT_EQ(why.view().size(), kReasonSize - 1);
  EXPECT_EQ(why.view().substr(0, 13), "unknown arm '");
  refuse(why, Refusal::kFull, "%s", "short");
  EXPECT_EQ(why.view(), "short");  // nothing of the longer text left
  EXPECT_EQ(why.code, Refusal::kFull);
}

}  // namespace
}  // namespace ikinqp::protocol
