#pragma once
// The `VectorField { ... }` block of povray (internal to povstream_config; load_povray calls it).
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::config::detail {

// Types one VectorField block; `vistype_key` is set to its `povvistype` key (checked by the caller once
// every PovVisType is known). Throws ConfigError with the place and cause.
VectorFieldSpec vectorfield(const Block& b, const Domain& d, int id, const Key*& vistype_key,
                            std::vector<std::string>& warnings);

}  // namespace povstream::config::detail
