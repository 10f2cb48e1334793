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

// Copies `bytes` from a buffer of this thread's into a send buffer with the streaming stores extract()
// uses: the send buffer's lines were last read by the network thread on another CPU, and ordinary stores
// would first take each of them back. stream_fence() completes the stores before the buffer is handed over.
void stream_to_send_buffer(void* dst, const void* src, std::size_t bytes);
void stream_fence();

}  // namespace povstream::adaptor
