// A solver whose ranks are separate processes, forked by this one, speaking through the real adaptor
// (povstream::adaptor) over a SocketComm: a rank can die (kill -9) or stop (kill -STOP) while the others
// go on, which MPI's launcher would not allow (it ends the job when a rank dies).
//
//   fork_ranks PRM ENDPOINT RANKS FRAMES [--wait FRAME FILE]... [--interval MS]
//
// The domain is 4*RANKS x 8 x 8 cells, rank r owning the slab x = 4r+1 .. 4r+4. Every frame each rank puts
// FIELD_DENS (float64), FLAG_FIELD (uint16: 256 in a wall at z = 1), one sphere (id r + 1) and fill levels
// (a water column at x <= 6, z <= 4): every kind of data the parameter file's povray block may use.
// Frames follow a schedule, frame f at `interval` * f after open (after a `--wait`, counted from there),
// as a solver's steps do: a rank that was stopped sends the frames it missed at once, then keeps pace.
// `--wait FRAME FILE`: before frame FRAME every rank waits until FILE exists (a test's barrier).
// Prints "rank R pid P" for each rank at the start, "rank R: produced P sent S delivered D dropped X"
// when a rank closed, "rank R exited S" or "rank R killed by signal N" at the end. Exit 0 if every rank
// that was not killed exited 0.
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <povstream/adaptor.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "socket_comm.hpp"

namespace {

constexpr int kSlab = 4, kNy = 8, kNz = 8;

struct Options {
  std::string prm, endpoint;
  int ranks = 0, frames = 0, interval_ms = 20;
  std::vector<std::pair<int, std::string>> waits;
};

bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

int run_rank(const Options& o, int rank, std::vector<int> peers) {
  const int nx = kSlab * o.ranks;
  povstream::AdaptorOptions a;
  a.parameter_file = o.prm;
  a.domain = {nx, kNy, kNz};
  a.endpoint = o.endpoint;
  auto vis = povstream::Adaptor::open(a, std::make_unique<povstream::test::SocketComm>(rank, o.ranks, peers));
  const int lo[3] = {kSlab * rank + 1, 1, 1}, hi[3] = {kSlab * rank + kSlab, kNy, kNz};
  const std::size_t cells = std::size_t(kSlab) * kNy * kNz;
  std::vector<double> dens(cells);
  std::vector<std::uint16_t> flags(cells);
  std::vector<float> fill(cells);
  auto start = std::chrono::steady_clock::now();
  int from = 0;
  for (int f = 0; f < o.frames; ++f) {
    for (const auto& [frame, file] : o.waits)
      if (frame == f)
        for (int i = 0; !exists(file); ++i) {
          if (i > 6000) {  // 120 s: the test is broken, not this rank
            std::fprintf(stderr, "rank %d: %s did not appear\n", rank, file.c_str());
            return 3;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          start = std::chrono::steady_clock::now();
          from = f;
        }
    std::this_thread::sleep_until(start + std::chrono::milliseconds(o.interval_ms) * (f - from));
    if (vis->begin_frame(f)) {
      std::size_t i = 0;
      for (int z = 1; z <= kNz; ++z)
        for (int y = 1; y <= kNy; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x, ++i) {
            dens[i] = 1.0 + 0.01 * ((x + y + z + f) % 50);
            flags[i] = z == 1 ? 256 : 0;
            const double col = std::min(std::max(6.5 - x, 0.0), 1.0),
                         h = std::min(std::max(4.5 - z, 0.0), 1.0);
            fill[i] = static_cast<float>(std::min(col, h));
          }
      povstream_patch p;
      povstream_patch_contiguous(&p, lo, hi, 0, dens.data(), POVSTREAM_FLOAT64, 1, 0);
      vis->put_field("FIELD_DENS", p);
      povstream_patch_contiguous(&p, lo, hi, 0, flags.data(), POVSTREAM_UINT16, 1, 0);
      vis->put_flags("FLAG_FIELD", p);
      povstream_object s{};
      s.id = static_cast<std::uint64_t>(rank) + 1;
      s.shape = POVSTREAM_SPHERE;
      s.vis_type = 1;
      s.size[0] = 1;
      s.position[0] = lo[0] + 1.5, s.position[1] = 4 + 0.1 * f, s.position[2] = 6;
      s.rotation[0] = 1;
      vis->put_objects(&s, 1);
      povstream_patch_contiguous(&p, lo, hi, 0, fill.data(), POVSTREAM_FLOAT32, 1, 0);
      vis->put_fill_levels(p);
      vis->end_frame();
    }
  }
  vis->close();
  const auto st = vis->stats();
  std::printf("rank %d: produced %llu sent %llu delivered %llu dropped %llu\n", rank,
              static_cast<unsigned long long>(st.frames_produced),
              static_cast<unsigned long long>(st.frames_sent),
              static_cast<unsigned long long>(st.frames_delivered),
              static_cast<unsigned long long>(st.frames_dropped));
  std::fflush(stdout);
  return 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: fork_ranks PRM ENDPOINT RANKS FRAMES [--wait FRAME FILE]... [--interval MS]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) return usage();
  Options o;
  o.prm = argv[1];
  o.endpoint = argv[2];
  o.ranks = std::atoi(argv[3]);
  o.frames = std::atoi(argv[4]);
  for (int i = 5; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--wait" && i + 2 < argc) {
      o.waits.emplace_back(std::atoi(argv[i + 1]), argv[i + 2]);
      i += 2;
    } else if (a == "--interval" && i + 1 < argc) {
      o.interval_ms = std::atoi(argv[++i]);
    } else {
      return usage();
    }
  }
  if (o.ranks < 1 || o.ranks > 64 || o.frames < 0) return usage();

  // One pair per rank r > 0: [r][0] rank 0's end, [r][1] rank r's.
  std::vector<std::array<int, 2>> pairs(o.ranks, {-1, -1});
  for (int r = 1; r < o.ranks; ++r)
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, pairs[r].data()) != 0) {
      std::perror("socketpair");
      return 1;
    }
  std::vector<pid_t> pids(o.ranks);
  for (int r = 0; r < o.ranks; ++r) {
    std::fflush(stdout);
    const pid_t pid = ::fork();
    if (pid < 0) {
      std::perror("fork");
      return 1;
    }
    if (pid == 0) {
      std::vector<int> mine;
      for (int q = 1; q < o.ranks; ++q) {
        if (r == 0) {
          ::close(pairs[q][1]);
          mine.resize(o.ranks, -1);
        } else {
          ::close(pairs[q][0]);
          if (q != r) ::close(pairs[q][1]);
        }
      }
      if (r == 0)
        for (int q = 1; q < o.ranks; ++q) mine[q] = pairs[q][0];
      else
        mine = {pairs[r][1]};
      int rc = 1;
      try {
        rc = run_rank(o, r, mine);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "rank %d: %s\n", r, e.what());
      }
      std::fflush(stdout);
      std::_Exit(rc);
    }
    pids[r] = pid;
    std::printf("rank %d pid %d\n", r, static_cast<int>(pid));
    std::fflush(stdout);
  }
  for (int r = 1; r < o.ranks; ++r) ::close(pairs[r][0]), ::close(pairs[r][1]);
  int rc = 0;
  for (int r = 0; r < o.ranks; ++r) {
    int status = 0;
    ::waitpid(pids[r], &status, 0);
    if (WIFSIGNALED(status)) {
      std::printf("rank %d killed by signal %d\n", r, WTERMSIG(status));
    } else {
      std::printf("rank %d exited %d\n", r, WEXITSTATUS(status));
      if (WEXITSTATUS(status) != 0) rc = 1;
    }
    std::fflush(stdout);
  }
  return rc;
}
