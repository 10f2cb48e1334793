#pragma once
// User resource files live on the solver's filesystem; rank 0 reads them at open so the server needs
// nothing but an endpoint and an output directory.
#include <string>
#include <vector>

#include "povstream.pb.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

// Reads every user resource (relative paths: first from the working directory, then from the
// parameter file's directory). Throws AdaptorError naming the resource's place and the paths tried.
std::vector<wire::Resource> read_resources(const config::PovrayConfig& cfg,
                                           const std::string& parameter_file);

// Reads a whole file; throws std::runtime_error naming it.
std::string read_file(const std::string& path);

}  // namespace povstream::adaptor
