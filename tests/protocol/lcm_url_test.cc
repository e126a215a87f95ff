// The one URL rule (lcm_url.h): multicast stays on this host unless the scenario allows remote
// hosts, a udpm URL says its ttl exactly once in plain decimal, no other network provider.
#include "ikinqp_protocol/lcm_url.h"

#include <gtest/gtest.h>

namespace ikinqp::protocol {
namespace {

const std::string kGroup = "udpm://239.255.76.67:7667";

bool allowed(const std::string& url, bool allow_remote = false) {
  return check_lcm_url(url, allow_remote).empty();
}

TEST(LcmUrl, TtlZeroIsAllowedWithOrWithoutRemoteHosts) {
  EXPECT_TRUE(allowed(kGroup + "?ttl=0"));
  EXPECT_TRUE(allowed(kGroup + "?ttl=0", true));
  EXPECT_TRUE(allowed(kGroup + "?ttl=0&recv_buf_size=2097152"));
  EXPECT_TRUE(allowed(kGroup + "?recv_buf_size=2097152&ttl=0"));
}

TEST(LcmUrl, TtlAboveZeroNeedsAllowRemote) {
  for (const char* ttl : {"1", "2", "255"}) {
    const std::string url = kGroup + "?ttl=" + ttl;
    const std::string why = check_lcm_url(url, false);
    EXPECT_FALSE(why.empty()) << url;
    EXPECT_NE(why.find("allow_remote"), std::string::npos) << why;
    EXPECT_TRUE(allowed(url, true)) << url;
  }
}

TEST(LcmUrl, TtlOutsideTheIpRangeIsRefusedEvenWhenRemoteIsAllowed) {
  for (const char* ttl : {"256", "999", "1000", "-1", "+1"}) {
    EXPECT_FALSE(allowed(kGroup + "?ttl=" + ttl, true)) << ttl;
  }
}

TEST(LcmUrl, TtlMustBePlainDecimalWithoutLeadingZeros) {
  for (const char* ttl : {"01", "00", "001", "0x0", "1e0", "0.0", " 0", "0 ", "", "zero"}) {
    EXPECT_FALSE(allowed(kGroup + "?ttl=" + ttl, true)) << "'" << ttl << "'";
  }
  EXPECT_FALSE(allowed(kGroup + "?ttl", true));  // a key without a value
}

TEST(LcmUrl, EveryKeyAtMostOnce) {
  EXPECT_FALSE(allowed(kGroup + "?ttl=0&ttl=1", true));
  EXPECT_FALSE(allowed(kGroup + "?ttl=0&ttl=0"));
  EXPECT_FALSE(allowed(kGroup + "?ttl=1&ttl=0", true));
  const std::string why = check_lcm_url(kGroup + "?ttl=0&recv_buf_size=1&recv_buf_size=2", true);
  EXPECT_NE(why.find("twice"), std::string::npos) << why;
}

TEST(LcmUrl, AUdpmUrlWithoutTtlIsRefused) {
  EXPECT_FALSE(allowed(kGroup, true));
  EXPECT_FALSE(allowed(kGroup + "?", true));
  EXPECT_FALSE(allowed(kGroup + "?recv_buf_size=2097152", true));
  EXPECT_FALSE(allowed(kGroup + "?xttl=0", true));  // not the ttl key
}

TEST(LcmUrl, OtherProvidersAreRefused) {
  for (const char* url :
       {"", "udp://239.255.76.67:7667?ttl=0", "tcpq://localhost:7700",
        "mpudpm://239.255.76.67:7667", "UDPM://239.255.76.67:7667?ttl=0",
        " udpm://239.255.76.67:7667?ttl=0", "memq:/", "239.255.76.67:7667?ttl=0"}) {
    const std::string why = check_lcm_url(url, true);
    EXPECT_FALSE(why.empty()) << "'" << url << "'";
  }
}

TEST(LcmUrl, NoNetworkProvidersAreAllowed) {
  EXPECT_TRUE(allowed("memq://"));
  EXPECT_TRUE(allowed("file:///tmp/x.lcmlog?mode=w"));
}

TEST(LcmUrl, TheRefusalQuotesTheUrl) {
  const std::string url = kGroup + "?ttl=7";
  EXPECT_NE(check_lcm_url(url, false).find("'" + url + "'"), std::string::npos);
}

TEST(LcmUrl, TtlOfACheckedUrl) {
  EXPECT_EQ(lcm_url_ttl(kGroup + "?ttl=0"), 0);
  EXPECT_EQ(lcm_url_ttl(kGroup + "?ttl=1"), 1);
  EXPECT_EQ(lcm_url_ttl(kGroup + "?recv_buf_size=100&ttl=255"), 255);
  EXPECT_EQ(lcm_url_ttl("memq://"), 0);
  EXPECT_EQ(lcm_url_ttl("file:///tmp/x?ttl=3"), 0);
}

// lcm_url_ttl reads the same key check_lcm_url checked, not any text ending in "ttl=".
TEST(LcmUrl, TtlIsReadFromTheTtlKeyOnly) {
  const std::string url = kGroup + "?xttl=5&ttl=0";
  ASSERT_TRUE(allowed(url)) << check_lcm_url(url, false);
  EXPECT_EQ(lcm_url_ttl(url), 0);
}

}  // namespace
}  // namespace ikinqp::protocol
