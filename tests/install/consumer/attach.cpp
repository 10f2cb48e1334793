// A toy serial solver attached with the C++ API (no MPI at run time: adaptor::SerialComm). A 16^3 block
// of float densities is written every `spacing` steps. Exit 0 only if every written frame was sent.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <povstream/adaptor.hpp>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: attach_cxx FILE.prm STEPS\n");
    return 2;
  }
  const long steps = std::atol(argv[2]);
  constexpr int n = 16;
  std::vector<float> rho((n + 2) * (n + 2) * (n + 2), 1.0f);  // one ghost layer
  try {
    povstream::AdaptorOptions options;
    options.parameter_file = argv[1];
    options.domain = {n, n, n};
    auto vis = povstream::Adaptor::open(options, std::make_unique<povstream::adaptor::SerialComm>());
    vis->name_flag("FLAG_FIELD", "NoSlip", 2);  // the solver's bits for a CellField's `value NOSLIP`
    const int lo[3] = {1, 1, 1}, hi[3] = {n, n, n};
    povstream_patch patch;
    povstream_patch_contiguous(&patch, lo, hi, 1, rho.data(), POVSTREAM_FLOAT32, 1, 1);
    for (long step = 0; step < steps; ++step) {
      for (std::size_t i = 0; i < rho.size(); ++i) rho[i] = 1.0f + 0.001f * float((i + step) % 5);
      if (vis->begin_frame(step)) {
        vis->put_field("FIELD_DENS", patch);
        vis->end_frame();
      }
    }
    vis->close();
    const auto st = vis->stats();
    if (st.frames_produced == 0 || st.frames_sent != st.frames_produced) {
      std::fprintf(stderr, "attach_cxx: %llu frames produced, %llu sent\n",
                   static_cast<unsigned long long>(st.frames_produced),
                   static_cast<unsigned long long>(st.frames_sent));
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "attach_cxx: %s\n", e.what());
    return 1;
  }
  return 0;
}
