#include "resend_throttle.hpp"

#include <iterator>

namespace povstream::server {

bool ResendThrottle::allow(std::string_view identity, Clock::time_point now) {
  std::string key(identity);
  if (const auto it = last_.find(key); it != last_.end() && now - it->second < kEvery) return false;
  if (last_.size() >= kConnectionsKept)  // forget the connections not asked within the last kEvery
    for (auto it = last_.begin(); it != last_.end();)
      it = now - it->second >= kEvery ? last_.erase(it) : std::next(it);
  if (last_.size() >= kConnectionsKept) return false;
  last_[key] = now;
  return true;
}

}  // namespace povstream::server
