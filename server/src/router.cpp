#include "router.hpp"

namespace povstream::server {

RunSession* Router::find(std::uint64_t run_id) const {
  const auto it = live_.find(run_id);
  return it == live_.end() ? nullptr : it->second.get();
}

bool Router::finished(std::uint64_t run_id) const {
  return finished_.count(run_id) > 0;
}

void Router::add(std::unique_ptr<RunSession> session) {
  const std::uint64_t id = session->run_id();
  if (!first_run_) first_run_ = id;
  live_.emplace(id, std::move(session));
}

std::unique_ptr<RunSession> Router::remove(std::uint64_t run_id, bool finished) {
  std::unique_ptr<RunSession> s;
  if (const auto it = live_.find(run_id); it != live_.end()) {
    s = std::move(it->second);
    live_.erase(it);
  }
  if (finished) {
    finished_.insert(run_id);
    finished_order_.push_back(run_id);
    if (finished_order_.size() > kFinishedKept) {
      finished_.erase(finished_order_.front());
      finished_order_.pop_front();
    }
  }
  return s;
}

std::vector<std::unique_ptr<RunSession>> Router::remove_all() {
  std::vector<std::unique_ptr<RunSession>> all;
  for (auto& [id, s] : live_) all.push_back(std::move(s));
  live_.clear();
  return all;
}

}  // namespace povstream::server
