#include "route.hpp"

namespace povstream::adaptor {

bool Route::redirect(const std::string& endpoint) {
  if (endpoint == (pending_ ? *pending_ : current_)) return false;
  if (endpoint == current_) {
    // Told to stay after a redirect was asked: that move is off (a return to the front after a loss is
    // not). A Hello the solver's thread already queued for it goes to the server in use, which reads it
    // as any Hello said again.
    if (!returning_) ask(std::nullopt, Move::None);
    return false;
  }
  ask(endpoint, Move::Redirect);
  return true;
}

bool Route::back_to_front() {
  if (!away() || (pending_ && *pending_ == front_)) return false;
  ask(front_, Move::Front);
  return true;
}

std::string Route::take_move() {
  std::lock_guard<std::mutex> lock(mutex_);
  current_ = *pending_;
  pending_.reset();
  returning_ = false;
  return current_;
}

void Route::stay(const std::string& back) {
  std::lock_guard<std::mutex> lock(mutex_);
  current_ = back;
}

std::string Route::destination() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_ ? *pending_ : current_;
}

void Route::ask(std::optional<std::string> to, Move why) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = std::move(to);
  }
  returning_ = why == Move::Front;
  asked_.store(holding_ ? Move::None : why, std::memory_order_release);
}

}  // namespace povstream::adaptor
