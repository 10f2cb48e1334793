// docs/BENCHMARKS.md, "Server gone or stalled": the solver's cost per frame when the server is gone or
// stalled. A serial solver of
// one 64^3 float field (1 MiB per frame through a whole-domain DensField) that calls the adaptor every
// `period` and prints, per frame, the wall time of its adaptor calls (begin_frame, put_field, end_frame),
// whether the frame was dropped and whether the server was alive; then how long close took.
//   server_gone_driver PRM ENDPOINT FRAMES PERIOD_MS
// Lines: "frame <i> <ms> <dropped> <alive>", then "close <s> <produced> <sent> <dropped>".
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "povstream/adaptor.hpp"
#include "povstream/adaptor/comm.hpp"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s PRM ENDPOINT FRAMES PERIOD_MS\n", argv[0]);
    return 2;
  }
  using clock = std::chrono::steady_clock;
  const int n = 64, frames = std::atoi(argv[3]);
  const auto period = std::chrono::microseconds(static_cast<long long>(std::atof(argv[4]) * 1000));
  povstream::AdaptorOptions o;
  o.parameter_file = argv[1];
  o.domain = {n, n, n};
  o.endpoint = argv[2];
  std::vector<float> field(std::size_t(n + 2) * (n + 2) * (n + 2), 1.0f);
  for (std::size_t i = 0; i < field.size(); ++i) field[i] = 1.0f + 1e-3f * float(i % 97);
  const int lo[3] = {1, 1, 1}, hi[3] = {n, n, n};
  povstream_patch p;
  povstream_patch_contiguous(&p, lo, hi, 1, field.data(), POVSTREAM_FLOAT32, 1, 0);
  try {
    auto a = povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    auto next = clock::now();
    for (int f = 0; f < frames; ++f) {
      next += period;
      std::this_thread::sleep_until(next);  // the solver's step
      const auto t0 = clock::now();
      a->begin_frame(f);
      a->put_field("FIELD_DENS", p);
      povstream::FrameStats s;
      a->end_frame(&s);
      const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
      std::printf("frame %d %.4f %d %d\n", f, ms, s.dropped, s.server_alive);
      std::fflush(stdout);
    }
    const auto t0 = clock::now();
    a->close();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    const auto st = a->stats();
    std::printf("close %.3f %llu %llu %llu\n", s, static_cast<unsigned long long>(st.frames_produced),
                static_cast<unsigned long long>(st.frames_sent),
                static_cast<unsigned long long>(st.frames_dropped));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
