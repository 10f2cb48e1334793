#include "signals.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstring>

#include "povstream/server/process.hpp"

namespace povstream::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
char g_first[512];

void say(const char* s) {
  (void)!write(STDERR_FILENO, s, std::strlen(s));
}

// Only async-signal-safe calls here: write, kill (in signal_children), _exit.
void on_signal(int sig) {
  const char* name = sig == SIGINT ? "SIGINT" : "SIGTERM";
  if (g_signal.exchange(sig) == 0) {
    g_stop = true;
    say("\n");
    say(name);
    say(g_first);
    return;
  }
  say(name);
  say(" again: exiting at once\n");
  server::signal_children(SIGKILL);
  _exit(128 + sig);
}

}  // namespace

const std::atomic<bool>& stop_on_signals(const std::string& first) {
  std::strncpy(g_first, (": " + first + "\n").c_str(), sizeof g_first - 1);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

int stop_signal() {
  return g_signal.load();
}

}  // namespace povstream::cli
