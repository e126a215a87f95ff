// Copies an lcm-logger log without the STATUS events of one update (STATUS.updates == U): the
// replay must stop there and name the cycle.
//   log_cut IN OUT STATUS_CHANNEL U
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <cstdlib>
#include <ikinqp/status_t.hpp>
#include <string>

int main(int argc, char** argv) {
  if (argc != 5) return std::fputs("usage: log_cut IN OUT STATUS_CHANNEL U\n", stderr), 2;
  lcm::LogFile in(argv[1], "r"), out(argv[2], "w");
  if (!in.good() || !out.good()) return std::fputs("log_cut: cannot open the logs\n", stderr), 2;
  const std::string channel = argv[3];
  const long long drop = std::atoll(argv[4]);
  long long dropped = 0;
  while (const lcm::LogEvent* e = in.readNextEvent()) {
    if (e->channel == channel) {
      ikinqp::status_t s;
      if (s.decode(e->data, 0, e->datalen) >= 0 && s.updates == drop) {
        ++dropped;
        continue;
      }
    }
    lcm::LogEvent copy = *e;
    if (out.writeEvent(&copy) != 0) return std::fputs("log_cut: write failed\n", stderr), 2;
  }
  std::printf("log_cut: dropped %lld STATUS of update %lld\n", dropped, drop);
  return dropped > 0 ? 0 : 1;
}
