#include "session_threads.hpp"

namespace povstream::server {

SessionThreads::~SessionThreads() {
  join_closed(true);
}

void SessionThreads::start(std::unique_ptr<RunSession> session) {
  auto c = std::make_unique<Closing>();
  c->session = std::move(session);
  Closing* p = c.get();
  closing_.push_back(std::move(c));
  p->thread = std::thread([p] {
    p->session->close(false);
    p->done = true;
  });
}

void SessionThreads::join_closed(bool all) {
  for (auto& c : closing_) {
    if (c->joined || (!all && !c->done)) continue;
    c->thread.join();
    c->joined = true;
  }
}

std::vector<std::unique_ptr<RunSession>> SessionThreads::take_joined() {
  std::vector<std::unique_ptr<RunSession>> out;
  for (auto it = closing_.begin(); it != closing_.end();) {
    if (!(*it)->joined) {
      ++it;
      continue;
    }
    out.push_back(std::move((*it)->session));
    it = closing_.erase(it);
  }
  return out;
}

}  // namespace povstream::server
