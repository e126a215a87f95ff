// The one rule for LCM URLs, applied by every executable: multicast stays on this host (ttl=0)
// unless the scenario allows other hosts (lcm.allow_remote), and a URL says exactly what it does.
#pragma once

#include <string>
#include <string_view>

namespace ikinqp::protocol {

inline constexpr int kMaxTtl = 255;  // IP multicast TTL range

// Messages LCM holds per subscription until its handler takes them. LCM's default, 30, drops the
// rest without a trace (a burst of waypoints or obstacle updates while the receiving thread waits
// for a core); every subscriber of ours sets this. Bounded, so that a flood cannot take the
// memory: 1000 of the largest OBSTACLE set are about 100 MB.
inline constexpr int kLcmQueueCapacity = 1000;

// Empty when `url` is allowed; otherwise one line saying what is wrong. Allowed: memq:// and
// file:// (no network), and udpm://GROUP:PORT?ttl=N with exactly one ttl, N in decimal without
// leading zeros, N = 0 unless allow_remote, then 0..255. Every query key at most once.
std::string check_lcm_url(std::string_view url, bool allow_remote);

// The TTL a checked udpm URL multicasts with; 0 for other providers.
int lcm_url_ttl(std::string_view url) noexcept;

}  // namespace ikinqp::protocol
