#include "povstream/server/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace povstream::server {
namespace {

// The running children, for signal_children: lock-free slots a signal handler can read.
constexpr int kSlots = 256;
std::atomic<pid_t> g_children[kSlots];

int remember(pid_t pid) {
  for (int i = 0; i < kSlots; ++i) {
    pid_t none = 0;
    if (g_children[i].compare_exchange_strong(none, pid)) return i;
  }
  return -1;  // more children than slots: they still die with us (PR_SET_PDEATHSIG), just not forwarded
}

void forget(int slot) {
  if (slot >= 0) g_children[slot] = 0;
}

}  // namespace

void signal_children(int sig) noexcept {
  for (auto& c : g_children)
    if (const pid_t pid = c.load(); pid > 0) kill(-pid, sig);
}

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd,
                          std::chrono::milliseconds timeout, const std::atomic<bool>* cancel) {
  using clock = std::chrono::steady_clock;
  ProcessResult r;
  int fds[2];
  if (argv.empty() || pipe2(fds, O_CLOEXEC) != 0) {
    r.output = "cannot start process: " + std::string(std::strerror(errno));
    return r;
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    r.output = "fork failed: " + std::string(std::strerror(errno));
    return r;
  }
  if (pid == 0) {
    // Killed when the thread that started it ends, however this process ends (kill -9 included): a
    // render must not outlive the command that asked for it. The signal is kept across exec.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(125);  // the parent died before prctl took effect
    setpgid(0, 0);  // its own group, so a timeout kills its children too (and a terminal's Ctrl-C
                    // reaches this process, which decides what happens to the children)
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    const char msg[] = "exec failed\n";
    (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
    _exit(127);
  }
  setpgid(pid, pid);
  const int slot = remember(pid);
  close(fds[1]);
  const auto deadline = clock::now() + timeout;
  clock::time_point killed_at{};  // when SIGTERM went out (cancel); SIGKILL follows after kTermGrace
  bool terminated = false, reaped = false;
  int out = fds[0], status = 0;
  char buf[4096];
  while (!reaped) {
    const auto now = clock::now();
    if (!r.timed_out && !r.cancelled && now >= deadline) {
      r.timed_out = true;
      kill(-pid, SIGKILL);
    }
    if (!r.timed_out && !r.cancelled && cancel && cancel->load()) {
      r.cancelled = true;
      killed_at = now;
      kill(-pid, SIGTERM);
    }
    if (r.cancelled && !terminated && now - killed_at >= kTermGrace) {
      terminated = true;
      kill(-pid, SIGKILL);
    }
    if (out >= 0) {
      pollfd p{out, POLLIN, 0};
      const int n = poll(&p, 1, 100);
      if (n > 0) {
        const ssize_t got = read(out, buf, sizeof buf);
        if (got > 0) {
          r.output.append(buf, static_cast<std::size_t>(got));
          continue;
        }
        close(out);  // EOF: the child closed its output; it may still be running
        out = -1;
      } else if (n < 0 && errno != EINTR) {
        close(out);
        out = -1;
      }
    } else {
      usleep(2000);
    }
    const pid_t w = waitpid(pid, &status, WNOHANG);
    reaped = w == pid || (w < 0 && errno != EINTR);
  }
  // What the program wrote before it ended is in the pipe: its last lines are the error message.
  while (out >= 0) {
    pollfd p{out, POLLIN, 0};
    const ssize_t got = poll(&p, 1, 0) > 0 ? read(out, buf, sizeof buf) : 0;
    if (got <= 0) break;
    r.output.append(buf, static_cast<std::size_t>(got));
  }
  if (out >= 0) close(out);
  forget(slot);
  if (!r.timed_out && !r.cancelled && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  return r;
}

}  // namespace povstream::server
