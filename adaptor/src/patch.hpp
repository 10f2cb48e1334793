#pragma once
// A solver's block as put_field hands it over (povstream_patch), checked once for every producer fed by
// fields, before anything reads it.
#include <array>
#include <string_view>

#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

// The block's interior box. Throws AdaptorError ("[povstream adaptor rank R] put_field('F'): why").
config::CellBox validate_patch(std::string_view field, const povstream_patch& patch,
                               const std::array<int, 3>& domain, int rank);

// The same for put_flags: unsigned integer flags, one component.
config::CellBox validate_flag_patch(std::string_view field, const povstream_patch& patch,
                                    const std::array<int, 3>& domain, int rank);

// The same for put_fill_levels: `what` is "fill" or "normals"; floating point, `components` (1 or 3).
config::CellBox validate_fill_patch(const char* what, const povstream_patch& patch, int components,
                                    const std::array<int, 3>& domain, int rank);

}  // namespace povstream::adaptor
