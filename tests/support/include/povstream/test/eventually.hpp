#pragma once
// Waiting for something another thread or process does, bounded only against a hang: a correct run never
// reaches the limit, however loaded the machine, so no test depends on timing.
#include <chrono>
#include <thread>

namespace povstream::test {

// Polls `ready` every `poll` until it holds (true) or `limit` has passed (false).
template <typename F>
bool eventually(F ready, std::chrono::milliseconds limit = std::chrono::minutes(2),
                std::chrono::milliseconds poll = std::chrono::milliseconds(20)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!ready()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(poll);
  }
  return true;
}

}  // namespace povstream::test
