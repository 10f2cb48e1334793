#pragma once
// lbm-mini's time loop for a free-surface run (an `lbm { }` block with `liquid { }` boxes): the breaking
// dam. Streams the fill levels of every rank's block (and FIELD_DENS / FIELD_VELOCITY if the scene asks).
#include <string>

#include "lbm_block.hpp"

namespace lbm_mini {

struct FreeSurfaceRun {
  std::string parameter_file;
  std::string dump_prefix;  // --dump-fields: PREFIX.rho, PREFIX.u and PREFIX.fill
  bool has_povray = false;
  bool has_freesurface = false;  // the file's top-level `freesurface { }` block: stream the fill levels
};

// Collective over MPI_COMM_WORLD. Returns lbm-mini's exit code (0, 1 runtime, 2 usage/config, 3 unstable).
int run_free_surface(const FreeSurfaceRun& run, const RunSettings& settings);

}  // namespace lbm_mini
