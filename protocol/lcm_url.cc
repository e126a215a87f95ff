#include "ikinqp_protocol/lcm_url.h"

#include <algorithm>
#include <cctype>
#include <vector>

namespace ikinqp::protocol {
namespace {

struct Param {
  std::string_view key, value;
};

// "a=1&b=2" -> {a,1},{b,2}; a key without '=' has an empty value.
std::vector<Param> split_query(std::string_view query) {
  std::vector<Param> out;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view item = query.substr(0, amp);
    const std::size_t eq = item.find('=');
    out.push_back({item.substr(0, eq), eq == std::string_view::npos ? "" : item.substr(eq + 1)});
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return out;
}

// Decimal without sign or leading zeros, at most 3 digits; -1 otherwise.
int parse_ttl(std::string_view v) noexcept {
  if (v.empty() || v.size() > 3 || (v.size() > 1 && v[0] == '0')) return -1;
  int n = 0;
  for (char c : v) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
    n = 10 * n + (c - '0');
  }
  return n;
}

}  // namespace

std::string check_lcm_url(std::string_view url, bool allow_remote) {
  const std::string quoted = "LCM URL '" + std::string(url) + "': ";
  if (url.rfind("memq://", 0) == 0 || url.rfind("file://", 0) == 0) return {};
  if (url.rfind("udpm://", 0) != 0) {
    return quoted + "expected udpm://, memq:// or file://";
  }
  const std::size_t q = url.find('?');
  if (q == std::string_view::npos) return quoted + "a udpm URL needs ?ttl=0";
  const std::vector<Param> params = split_query(url.substr(q + 1));
  int ttl = -1;
  for (std::size_t i = 0; i < params.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (params[j].key == params[i].key) {
        return quoted + "'" + std::string(params[i].key) + "' given twice";
      }
    }
    if (params[i].key == "ttl") {
      ttl = parse_ttl(params[i].value);
      if (ttl < 0 || ttl > kMaxTtl) return quoted + "ttl must be an integer 0..255";
    }
  }
  if (ttl < 0) return quoted + "a udpm URL needs ttl=0";
  if (ttl > 0 && !allow_remote) {
    return quoted + "ttl=" + std::to_string(ttl) +
           " sends beyond this host; set lcm.allow_remote: true in the scenario to allow it";
  }
  return {};
}

int lcm_url_ttl(std::string_view url) noexcept {
  if (url.rfind("udpm://", 0) != 0) return 0;
  const std::size_t q = url.find('?');
  // The "ttl" key itself, as check_lcm_url reads it (not "xttl=" or a "ttl=" elsewhere).
  for (std::string_view rest = q == std::string_view::npos ? "" : url.substr(q + 1);
       !rest.empty();) {
    const std::size_t amp = rest.find('&');
    const std::string_view item = rest.substr(0, amp);
    if (item.substr(0, 4) == "ttl=") return std::max(0, parse_ttl(item.substr(4)));
    if (amp == std::string_view::npos) break;
    rest.remove_prefix(amp + 1);
  }
  return 0;
}

}  // namespace ikinqp::protocol
