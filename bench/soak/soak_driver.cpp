// The load test's solver: an MPI program that behaves like a block-structured solver's time loop and
// streams every step through the public C API (adaptor.h), as a solver does. bench/soak/soak.sh runs it on
// many oversubscribed ranks against one `povstream serve` and checks what arrived.
//
// The ranks are cut in a px x py grid of cubic blocks of BLOCK cells (px * py = ranks, as square as the
// count allows), so the domain grows with the ranks: (px * BLOCK) x (py * BLOCK) x BLOCK cells. Each step,
// every rank
//   - updates its density-like field (float32, one ghost layer): a wave travelling through the domain, so
//     every frame's values differ,
//   - updates its flag field (uint8): bit 1 marks a ball of cells that moves along x over the run (its
//     mask changes every frame on the ranks it crosses, and not on the others), bit 2 the bottom layer
//     (never changes: its mask travels as a digest after the first frame, whole every
//     POVSTREAM_FULL_MASK_EVERY frames),
//   - meets the other ranks (MPI_Barrier, standing for the halo exchange that keeps a solver's ranks in
//     step),
//   - and, when begin_frame says the step is written, puts the field (put_field), the flags (put_flags)
//     and the one rigid object it owns (put_objects: a sphere at its block's centre, bobbing in z), then
//     ends the frame.
// So three kinds of payload travel in every frame from every rank.
//
//   POVSTREAM_ENDPOINT=tcp://HOST:PORT mpiexec -n RANKS soak_driver --prm FILE --frames N --stats DIR
//                                                                   [--block CELLS]
//
// At the end each rank writes DIR/rank-<R>.tsv: `key<TAB>value` lines with what it counted itself
// (frames begun, frames end_frame reported dropped, and which; the largest number of frames sent and not
// yet acknowledged) and the adaptor's final counts from povstream_close_stats; rank 0 writes DIR/closing
// once every rank has ended its last frame, before they close. soak.sh's checker compares them with each
// other and with the server's output. Exit 0 ok, 1 an adaptor call failed or a file could not be written, 2
// usage or parameter-file error.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "povstream/adaptor.h"  // and <mpi.h>, without its C++ bindings

namespace {

struct Options {
  std::string prm, stats;
  long frames = 1000;
  int block = 16;
};

const char* kUsage = "usage: soak_driver --prm FILE --frames N --stats DIR [--block CELLS]\n";

bool parse(int argc, char** argv, Options& o, std::string& error) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      error = a == "--prm" || a == "--frames" || a == "--stats" || a == "--block" ? a + " needs a value"
                                                                                  : "unknown argument " + a;
      return false;
    }
    const char* v = argv[++i];
    auto number = [&](long min, long max, long& dst) {
      char* end = nullptr;
      const long n = std::strtol(v, &end, 10);
      if (!*v || *end || n < min || n > max) {
        error = a + ": not an integer in " + std::to_string(min) + ".." + std::to_string(max) + ": " + v;
        return false;
      }
      dst = n;
      return true;
    };
    long n = 0;
    if (a == "--prm") {
      o.prm = v;
    } else if (a == "--stats") {
      o.stats = v;
    } else if (a == "--frames") {
      if (!number(1, 100000000, o.frames)) return false;
    } else if (a == "--block") {
      if (!number(4, 256, n)) return false;
      o.block = static_cast<int>(n);
    } else {
      error = "unknown argument " + a;
      return false;
    }
  }
  if (o.prm.empty() || o.stats.empty()) {
    error = "--prm and --stats are required";
    return false;
  }
  return true;
}

// px * py = n with px >= py and py as large as possible.
void grid(int n, int& px, int& py) {
  py = 1;
  for (int d = 1; d * d <= n; ++d)
    if (n % d == 0) py = d;
  px = n / py;
}

// The adaptor's liveness counts where its stats have them (server_alive, reconnects), else "-": the
// driver builds against either.
template <class S>
auto server_alive(const S& s, int) -> decltype(std::to_string(s.server_alive)) {
  return std::to_string(s.server_alive);
}
template <class S>
std::string server_alive(const S&, long) {
  return "-";
}
template <class S>
auto reconnects(const S& s, int) -> decltype(std::to_string(s.reconnects)) {
  return std::to_string(s.reconnects);
}
template <class S>
std::string reconnects(const S&, long) {
  return "-";
}

class Block {
 public:
  Block(int rank, int px, int b) : b_(b), n_(b + 2) {
    lo_[0] = (rank % px) * b + 1;
    lo_[1] = (rank / px) * b + 1;
    lo_[2] = 1;
    for (int a = 0; a < 3; ++a) hi_[a] = lo_[a] + b - 1;
    const auto cells = static_cast<std::size_t>(n_) * n_ * n_;
    field_.assign(cells, 0.0f);
    flags_.assign(cells, 0);
  }

  // Global cell (x, y, z), 1-based, of allocation index (i, j, k) (ghost layer at 0 and b + 1).
  void update(long step, long steps, const int domain[3]) {
    const double t = 0.05 * static_cast<double>(step);
    // The ball travels from x = 0 to x = domain[0] over the run, through the domain's centre in y and z.
    const double cx = domain[0] * (static_cast<double>(step) + 0.5) / static_cast<double>(steps);
    const double cy = 0.5 * domain[1], cz = 0.5 * domain[2], r = 0.3 * domain[2];
    for (int k = 0; k < n_; ++k)
      for (int j = 0; j < n_; ++j)
        for (int i = 0; i < n_; ++i) {
          const double x = lo_[0] - 1 + i - 0.5, y = lo_[1] - 1 + j - 0.5, z = lo_[2] - 1 + k - 0.5;
          const std::size_t at = index(i, j, k);
          field_[at] = static_cast<float>(0.5 + 0.5 * std::sin(0.2 * x + 0.13 * y + 0.07 * z - t));
          const double dx = x - cx, dy = y - cy, dz = z - cz;
          std::uint8_t f = dx * dx + dy * dy + dz * dz <= r * r ? 1 : 0;
          if (lo_[2] - 1 + k == 1) f |= 2;
          flags_[at] = f;
        }
  }

  povstream_patch field() const {
    povstream_patch p;
    povstream_patch_contiguous(&p, lo_, hi_, 1, field_.data(), POVSTREAM_FLOAT32, 1, 1);
    return p;
  }
  povstream_patch flags() const {
    povstream_patch p;
    povstream_patch_contiguous(&p, lo_, hi_, 1, flags_.data(), POVSTREAM_UINT8, 1, 1);
    return p;
  }

  // The rank's one object: a sphere at its block's centre, bobbing in z.
  povstream_object object(int rank, long step) const {
    povstream_object o{};
    o.id = static_cast<std::uint64_t>(rank) + 1;
    o.shape = POVSTREAM_SPHERE;
    o.vis_type = 3;
    o.size[0] = 0.2 * b_;
    for (int a = 0; a < 3; ++a) o.position[a] = 0.5 * (lo_[a] - 1 + hi_[a]);
    o.position[2] += 0.2 * b_ * std::sin(0.1 * static_cast<double>(step) + rank);
    o.rotation[0] = 1;
    o.velocity[2] = 0.02 * b_ * std::cos(0.1 * static_cast<double>(step) + rank);
    o.force[0] = 1e-3 * (rank + 1);
    return o;
  }

 private:
  std::size_t index(int i, int j, int k) const { return (static_cast<std::size_t>(k) * n_ + j) * n_ + i; }
  int b_, n_;
  int lo_[3], hi_[3];
  std::vector<float> field_;
  std::vector<std::uint8_t> flags_;
};

int run(const Options& o, int rank, int size) {
  int px = 1, py = 1;
  grid(size, px, py);
  const int domain[3] = {px * o.block, py * o.block, o.block};
  Block block(rank, px, o.block);

  char err[1024] = "";
  povstream_adaptor* a = povstream_open(o.prm.c_str(), MPI_COMM_WORLD, domain, nullptr, err, sizeof err);
  if (!a) {
    std::fprintf(stderr, "soak_driver rank %d: %s\n", rank, err);
    return 2;
  }
  // A failed call is reported and the loop goes on: the ranks stay in step (no rank leaves the barrier
  // behind), and the exit code says so.
  int rc = 0;
  auto failed = [&](long step, const char* call) {
    std::fprintf(stderr, "soak_driver rank %d: step %ld: %s: %s\n", rank, step, call,
                 povstream_last_error(a));
    rc = 1;
  };
  std::uint64_t produced = 0, dropped = 0;
  // Frames sent that the server had not yet acknowledged reading, at most over the run: how far its
  // ingest fell behind this rank (what ZeroMQ may hold for it); the checker's memory bound uses it.
  std::uint64_t max_lag = 0;
  std::string dropped_frames;
  MPI_Barrier(MPI_COMM_WORLD);
  const double loop_start = MPI_Wtime();
  for (long step = 0; step < o.frames; ++step) {
    block.update(step, o.frames, domain);
    MPI_Barrier(MPI_COMM_WORLD);
    const int begun = povstream_begin_frame(a, step);
    if (begun == POVSTREAM_ERROR) failed(step, "begin_frame");
    if (begun != 1) continue;
    ++produced;
    const povstream_patch field = block.field(), flags = block.flags();
    const povstream_object object = block.object(rank, step);
    if (povstream_put_field(a, "FIELD_DENS", &field) == POVSTREAM_ERROR) failed(step, "put_field");
    if (povstream_put_flags(a, "FLAG_FIELD", &flags) == POVSTREAM_ERROR) failed(step, "put_flags");
    if (povstream_put_objects(a, &object, 1) == POVSTREAM_ERROR) failed(step, "put_objects");
    povstream_frame_stats st;
    const int e = povstream_end_frame(a, &st);
    if (e == POVSTREAM_ERROR) {
      failed(step, "end_frame");
      continue;
    }
    if (st.frames_sent > st.frames_delivered)
      max_lag = std::max(max_lag, st.frames_sent - st.frames_delivered);
    if (e == POVSTREAM_DROPPED) {
      ++dropped;
      dropped_frames += (dropped_frames.empty() ? "" : ",") + std::to_string(st.frame);
    }
  }
  // Every rank is done with its frames: rank 0 says so in DIR/closing (soak.sh stops stalling the server
  // then, so that close meets a server that answers and the final counts are the server's).
  MPI_Barrier(MPI_COMM_WORLD);
  const double loop_seconds = MPI_Wtime() - loop_start;
  if (rank == 0) std::ofstream(o.stats + "/closing") << "closing\n";
  MPI_Barrier(MPI_COMM_WORLD);
  povstream_frame_stats fin{};
  povstream_close_stats(a, &fin);

  const std::string path = o.stats + "/rank-" + std::to_string(rank) + ".tsv";
  std::ofstream out(path);
  out << "rank\t" << rank << "\nranks\t" << size << "\ndomain\t" << domain[0] << ',' << domain[1] << ','
      << domain[2] << "\nproduced_counted\t" << produced << "\ndropped_counted\t" << dropped
      << "\nframes_produced\t" << fin.frames_produced << "\nframes_sent\t" << fin.frames_sent
      << "\nframes_dropped\t" << fin.frames_dropped << "\nframes_delivered\t" << fin.frames_delivered
      << "\nbytes_sent\t" << fin.bytes_sent << "\nbytes_in_flight\t" << fin.bytes_in_flight
      << "\nobjects_rejected\t" << fin.objects_rejected << "\nseconds\t" << fin.seconds << "\nmax_lag\t"
      << max_lag << "\nloop_seconds\t" << loop_seconds << "\nserver_alive\t" << server_alive(fin, 0)
      << "\nreconnects\t" << reconnects(fin, 0) << "\ndropped_frames\t"
      << (dropped_frames.empty() ? "-" : dropped_frames) << '\n';
  out.close();
  if (!out) {
    std::fprintf(stderr, "soak_driver rank %d: cannot write %s\n", rank, path.c_str());
    rc = 1;
  }
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  Options o;
  std::string error;
  int rc = 0;
  if (!parse(argc, argv, o, error)) {
    if (rank == 0) std::fprintf(stderr, "soak_driver: %s\n%s", error.c_str(), kUsage);
    rc = 2;
  } else {
    rc = run(o, rank, size);
  }
  // Every rank's exit code, not only rank 0's: mpiexec reports the first non-zero one.
  MPI_Finalize();
  return rc;
}
