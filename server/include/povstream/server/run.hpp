#pragma once
// What the server knows about the run it serves: the configuration rank 0 sent, and who said hello.
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "povstream/config/povray_config.hpp"

namespace povstream::server {

// Immutable once built: shared by the ingest, writer and render threads.
struct RunConfig {
  std::uint64_t run_id = 0;
  std::uint64_t digest = 0;
  std::string parameter_path;
  std::string parameter_text;
  config::Domain domain;
  config::PovrayConfig povray;
  std::map<int, std::string> resources;  // res/resource<N>.inc contents by N
};

// Builds a RunConfig from the wire Config message's fields. Throws config::ConfigError (bad parameter
// text) or std::invalid_argument (bad domain, resource indices that the configuration does not declare).
std::shared_ptr<const RunConfig> make_run_config(std::uint64_t run_id, std::uint64_t digest,
                                                 const std::string& path, const std::string& text,
                                                 const std::array<int, 3>& domain, double dx,
                                                 std::map<int, std::string> resources);

}  // namespace povstream::server
