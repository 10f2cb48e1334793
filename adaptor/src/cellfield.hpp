#pragma once
// The producer of PAYLOAD_KIND_CELLFIELD: a put_flags goes to every CellField that shows the flag field;
// one pass over the cells of the CellField's box inside the block computes each flag's selection mask
// ((f & value) == value), which travels encoded (povstream/wire/cell_mask.hpp), one payload per CellField,
// flag and block.
//
// Geometry is mostly static, so a mask is sent whole only when it differs from the last one sent for the
// same (CellField, flag, patch), when its box changed, or when POVSTREAM_FULL_MASK_EVERY frames have passed
// since (so a server that attaches during a run has every mask within that many frames), or after the rank
// said Hello again (resend_whole: a restarted or replacing server). Otherwise the
// payload says `unchanged` with the mask's digest and no bulk; the server's ingest puts its last mask of
// that piece into the frame.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "frames.hpp"
#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

class CellFieldProducer {
 public:
  CellFieldProducer(const std::vector<config::CellFieldSpec>& cellfields, int rank);

  bool needs(std::string_view field) const;
  // The solver's name for the flag `bits` of its flag field `field` (Adaptor::name_flag). Throws
  // AdaptorError for an empty field or name, bits 0, a name given other bits before, or a field whose first
  // put_flags has been made (its CellFields' flags were resolved then).
  void name_flag(std::string_view field, std::string_view name, std::uint64_t bits);
  // `block` is the patch's interior (validate_flag_patch). The first put of a field resolves the flags of
  // its CellFields (config::resolve_flag against the names given by name_flag) and closes its naming.
  // Throws AdaptorError, before anything is sent, if a flag cannot be resolved, if two flags of one
  // CellField resolve to the same bits, or if a CellField fed by `field` has a flag value with bits that
  // `patch.type` cannot hold: no cell could ever carry it, which is a configuration error, not an empty
  // selection.
  void put(std::string_view field, const povstream_patch& patch, const config::CellBox& block,
           Frames& frames);
  // The next mask of every piece goes whole: the server lost what it had (a new server instance).
  void resend_whole() { sent_.clear(); }

 private:
  struct Sent {
    config::CellBox box;
    std::uint64_t digest = 0;
    std::uint64_t frame = 0;  // when it was last sent whole
  };
  struct FieldNames {
    std::vector<config::SolverFlag> flags;  // in the order named
    bool put = false;                       // its first put_flags was made: naming is closed
  };
  void resolve(const config::CellFieldSpec& cf);
  void check_flag_widths(std::string_view field, povstream_value_type type) const;

  const std::vector<config::CellFieldSpec>& cellfields_;
  const int rank_;
  std::map<std::string, FieldNames, std::less<>> names_;  // per flag field
  // Per CellField, the bits of each flag (flag index); empty until its field's first put resolved them.
  std::vector<std::vector<std::uint32_t>> values_;
  // Patch numbers per CellField, counted per frame over every intersecting block, as for DensFields.
  std::vector<std::uint32_t> patch_numbers_;
  std::uint64_t counted_frame_ = ~std::uint64_t(0);
  std::map<std::tuple<int, std::size_t, std::uint32_t>, Sent> sent_;  // (CellField, flag, patch)
  std::vector<std::uint8_t> masks_;    // scratch: one mask per flag of the CellField, box.cells() each
  std::vector<std::uint8_t> encoded_;  // scratch: one encoded mask
};

// Fills masks[k * n + i] (n = box.cells(), i x fastest) with whether cell i of `box` carries values[k]:
// (f & values[k]) == values[k]. `box` lies inside the patch's interior. A value with bits the patch's type
// cannot hold selects no cell (put refuses such values before it gets here).
void select_flags(const povstream_patch& patch, const config::CellBox& box, const std::uint32_t* values,
                  std::size_t flags, std::uint8_t* masks);

}  // namespace povstream::adaptor
