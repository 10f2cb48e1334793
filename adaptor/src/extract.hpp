#pragma once
// Copies the cells of a box out of a solver's strided block into a contiguous x-fastest buffer.
// Vector fields become their Euclidean norm: a DensField only ever shows |v| (the report's Eq. 1 takes
// the norm), so shipping one value instead of three cuts the bytes on the wire by 3.
#include <cstddef>

#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

std::size_t value_size(povstream_value_type t);

// `box` must lie inside the patch's interior. `out` holds box.cells() values of patch.type.
void extract(const povstream_patch& patch, const config::CellBox& box, void* out);

}  // namespace povstream::adaptor
