#include "signals.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstring>

#include "povstream/server/process.hpp"

namespace povstream::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
char g_first_int[512], g_first_term[512];  // whole lines, each written at once

void say(const char* s) {
  (void)!write(STDERR_FILENO, s, std::strlen(s));
}

// Only async-signal-safe calls here: write, kill (in signal_children), _exit.
void on_signal(int sig) {
  if (g_signal.exchange(sig) == 0) {
    g_stop = true;
    say(sig == SIGINT ? g_first_int : g_first_term);
    return;
  }
  say(sig == SIGINT ? "SIGINT again: exiting at once\n" : "SIGTERM again: exiting at once\n");
  server::signal_children(SIGKILL);
  _exit(128 + sig);
}

}  // namespace

const std::atomic<bool>& stop_on_signals(const std::string& first) {
  std::strncpy(g_first_int, ("\nSIGINT: " + first + "\n").c_str(), sizeof g_first_int - 1);
  std::strncpy(g_first_term, ("\nSIGTERM: " + first + "\n").c_str(), sizeof g_first_term - 1);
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
