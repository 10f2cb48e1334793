#pragma once
// The producer of PAYLOAD_KIND_DENSFIELD: a put_field goes to every DensField that shows the field; the
// cells of the DensField's box (grown by the layers its interpolation needs) inside the block are copied out
// (extract.hpp: a vector field as its norm, the one value a DensField shows), one payload per DensField and
// block.
#include <string_view>
#include <vector>

#include "frames.hpp"
#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

class DensFieldProducer {
 public:
  explicit DensFieldProducer(const std::vector<config::DensFieldSpec>& densfields);

  bool needs(std::string_view field) const;
  // `block` is the patch's interior (validate_patch).
  void put(std::string_view field, const povstream_patch& patch, const config::CellBox& block,
           Frames& frames);

 private:
  const std::vector<config::DensFieldSpec>& densfields_;
  // Patch numbers per DensField, counted per frame over every intersecting block, sent or not, so they
  // stay stable over the frames of a run.
  std::vector<std::uint32_t> patch_numbers_;
  std::uint64_t counted_frame_ = ~std::uint64_t(0);
};

}  // namespace povstream::adaptor
