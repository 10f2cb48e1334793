#include "vectorfield.hpp"

#include <cstring>

#include "extract.hpp"
#include "log.hpp"
#include "povstream/adaptor.hpp"

namespace povstream::adaptor {
namespace {

// Gathers the samples of `samples` (a box of sample indices of `vf`) from the patch, 3 components each,
// x fastest. The values collect in a chunk in L1 that is streamed into the send buffer (extract.hpp:
// ordinary stores into it would first take its lines back from the network thread's CPU).
template <class T>
void gather(const povstream_patch& p, const config::VectorFieldSpec& vf, const config::CellBox& samples,
            std::uint8_t* out) {
  constexpr std::size_t kChunk = 1536;  // values: 6 KiB of doubles, a multiple of 3
  T chunk[kChunk];
  std::size_t used = 0;
  const T* base = static_cast<const T*>(p.data);
  const int o[3] = {p.lo[0] - p.ghost, p.lo[1] - p.ghost, p.lo[2] - p.ghost};
  auto flush = [&] {
    stream_to_send_buffer(out, chunk, used * sizeof(T));
    out += used * sizeof(T);
    used = 0;
  };
  for (int k = samples.lo[2]; k <= samples.hi[2]; ++k) {
    const std::int64_t z = vf.cell_of_sample(2, k) - o[2];
    for (int j = samples.lo[1]; j <= samples.hi[1]; ++j) {
      const std::int64_t y = vf.cell_of_sample(1, j) - o[1];
      for (int i = samples.lo[0]; i <= samples.hi[0]; ++i) {
        const std::int64_t x = vf.cell_of_sample(0, i) - o[0];
        const T* v = base + x * p.stride_x + y * p.stride_y + z * p.stride_z;
        if (used + 3 > kChunk) flush();
        chunk[used++] = v[0];
        chunk[used++] = v[p.stride_c];
        chunk[used++] = v[2 * p.stride_c];
      }
    }
  }
  flush();
  stream_fence();
}

}  // namespace

VectorFieldProducer::VectorFieldProducer(const std::vector<config::VectorFieldSpec>& vectorfields, int rank)
    : vectorfields_(vectorfields), rank_(rank), patch_numbers_(vectorfields.size(), 0) {}

bool VectorFieldProducer::needs(std::string_view field) const {
  for (const auto& v : vectorfields_)
    if (v.field == field) return true;
  return false;
}

void VectorFieldProducer::put(std::string_view field, const povstream_patch& p, const config::CellBox& block,
                              Frames& frames) {
  if (counted_frame_ != frames.number()) {
    counted_frame_ = frames.number();
    patch_numbers_.assign(vectorfields_.size(), 0);
  }
  for (const auto& vf : vectorfields_) {
    if (vf.field != field) continue;
    if (p.components != 3)
      throw AdaptorError(
          tag(rank_) + " put_field('" + std::string(field) + "'): VectorField " + std::to_string(vf.id) +
          " shows it, which needs 3 components per cell; the patch has " + std::to_string(p.components));
    const config::CellBox samples = vf.samples_in(block);
    if (samples.empty()) continue;
    PayloadSpec spec;
    spec.patch = patch_numbers_[vf.id]++;
    if (frames.dropped()) continue;
    const std::size_t size = value_size(p.type);
    Bulk values = frames.reserve(static_cast<std::size_t>(samples.cells()) * 3 * size);
    if (!values.data()) continue;
    if (p.type == POVSTREAM_FLOAT64)
      gather<double>(p, vf, samples, values.data());
    else
      gather<float>(p, vf, samples, values.data());
    spec.kind = wire::PAYLOAD_KIND_VECTORFIELD;
    spec.item = static_cast<std::uint32_t>(vf.id);
    spec.type = p.type == POVSTREAM_FLOAT64 ? wire::VALUE_TYPE_FLOAT64 : wire::VALUE_TYPE_FLOAT32;
    spec.components = 3;
    spec.box = &samples;
    frames.send(spec, std::move(values));
  }
}

}  // namespace povstream::adaptor
