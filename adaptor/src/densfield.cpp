#include "densfield.hpp"

#include "extract.hpp"

namespace povstream::adaptor {

DensFieldProducer::DensFieldProducer(const std::vector<config::DensFieldSpec>& densfields)
    : densfields_(densfields), patch_numbers_(densfields.size(), 0) {}

bool DensFieldProducer::needs(std::string_view field) const {
  for (const auto& d : densfields_)
    if (d.field == field) return true;
  return false;
}

void DensFieldProducer::put(std::string_view field, const povstream_patch& p, const config::CellBox& block,
                            Frames& frames) {
  if (counted_frame_ != frames.number()) {
    counted_frame_ = frames.number();
    patch_numbers_.assign(densfields_.size(), 0);
  }
  for (const auto& df : densfields_) {
    if (df.field != field) continue;
    // With interpolation on, also the layers around the box that POV-Ray's interpolation reads
    // (`shipped`, clipped to the domain): the server builds every df3's halo from them.
    const config::CellBox box = df.shipped.intersect(block);
    if (box.empty()) continue;
    PayloadSpec spec;
    spec.patch = patch_numbers_[df.id]++;
    if (frames.dropped()) continue;
    Bulk values = frames.reserve(static_cast<std::size_t>(box.cells()) * value_size(p.type));
    if (!values.data()) continue;
    extract(p, box, values.data());
    spec.kind = wire::PAYLOAD_KIND_DENSFIELD;
    spec.item = static_cast<std::uint32_t>(df.id);
    spec.type = p.type == POVSTREAM_FLOAT64 ? wire::VALUE_TYPE_FLOAT64 : wire::VALUE_TYPE_FLOAT32;
    spec.components = 1;
    spec.box = &box;
    frames.send(spec, std::move(values));
  }
}

}  // namespace povstream::adaptor
