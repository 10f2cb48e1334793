#pragma once
// How often the server asks one connection to say hello again (Ack{resend}, for a run it does not know):
// a rank goes on sending (its frames, its heartbeats) until it has read the request, and answering each
// of those messages would flood it. At most one request a second per connection; the connections kept in
// mind are bounded, so that many connections at once cannot grow it without limit.
#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>

namespace povstream::server {

class ResendThrottle {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::seconds kEvery{1};
  static constexpr std::size_t kConnectionsKept = 4096;

  // Whether the connection whose routing id is `identity` may be asked now; if so it counts as asked at
  // `now`. False while kConnectionsKept other connections were asked within the last kEvery.
  bool allow(std::string_view identity, Clock::time_point now);

 private:
  std::unordered_map<std::string, Clock::time_point> last_;  // by routing id
};

}  // namespace povstream::server
