#pragma once
// The producer of PAYLOAD_KIND_VECTORFIELD: a put_field goes to every VectorField that shows the field;
// the block's cells on the VectorField's sample lattice (every stride-th cell of its box, counted from the
// box's first cell, so all ranks sample the same cells) are copied out with their 3 components, one
// payload per VectorField and block. The server assembles the lattice from every rank's samples, so what
// it draws (glyphs, streamlines across rank borders) does not depend on the decomposition.
#include <string_view>
#include <vector>

#include "frames.hpp"
#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

class VectorFieldProducer {
 public:
  VectorFieldProducer(const std::vector<config::VectorFieldSpec>& vectorfields, int rank);

  bool needs(std::string_view field) const;
  // `block` is the patch's interior (validate_patch). Throws AdaptorError when a VectorField shows `field`
  // and the patch does not have 3 components.
  void put(std::string_view field, const povstream_patch& patch, const config::CellBox& block,
           Frames& frames);

 private:
  const std::vector<config::VectorFieldSpec>& vectorfields_;
  int rank_;
  // Patch numbers per VectorField, counted per frame over every block that holds samples, sent or not.
  std::vector<std::uint32_t> patch_numbers_;
  std::uint64_t counted_frame_ = ~std::uint64_t(0);
};

}  // namespace povstream::adaptor
