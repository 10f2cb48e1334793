#pragma once
// lbm-mini's time loop for a run of one fluid (an `lbm { }` block without `liquid { }` boxes): walls,
// inflow, outflow, obstacles and moving spheres (`inner { sphere { } }`). Streams FIELD_DENS,
// FIELD_VELOCITY and FLAG_FIELD as the scene asks, and the spheres' states.
#include <string>
#include <vector>

#include "inner_block.hpp"
#include "lbm_block.hpp"

namespace lbm_mini {

struct FlowRun {
  std::string parameter_file;
  std::string dump_prefix;  // --dump-fields: PREFIX.rho and PREFIX.u
  bool has_povray = false;
};

// Collective over MPI_COMM_WORLD. Returns lbm-mini's exit code (run_common.hpp).
int run_flow(const FlowRun& run, const RunSettings& settings, const std::vector<SphereSpec>& spheres);

}  // namespace lbm_mini
