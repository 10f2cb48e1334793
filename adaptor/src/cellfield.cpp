#include "cellfield.hpp"

#include <cstring>

#include "log.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::adaptor {
namespace {

static_assert(POVSTREAM_FULL_MASK_EVERY == wire::kFullMaskEvery,
              "the period the server names in its messages");

template <class T>
void select_typed(const povstream_patch& p, const config::CellBox& box, const std::uint32_t* values,
                  std::size_t flags, std::uint8_t* masks) {
  const auto s = box.size();
  const std::size_t n = static_cast<std::size_t>(box.cells());
  const T* base = static_cast<const T*>(p.data);
  const std::ptrdiff_t sx = p.stride_x, sy = p.stride_y, sz = p.stride_z;
  std::size_t row = 0;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y, row += s[0]) {
      const T* src = base + (box.lo[0] - p.lo[0] + p.ghost) * sx + (y - p.lo[1] + p.ghost) * sy +
                     (z - p.lo[2] + p.ghost) * sz;
      // Flag by flag over a row that stays in cache: the inner loop vectorizes for unit strides.
      for (std::size_t k = 0; k < flags; ++k) {
        const T v = static_cast<T>(values[k]);
        std::uint8_t* out = masks + k * n + row;
        if (values[k] > T(~T(0))) {  // bits the field's type cannot hold
          std::memset(out, 0, s[0]);
        } else if (sx == 1) {
          for (int i = 0; i < s[0]; ++i) out[i] = (src[i] & v) == v;
        } else {
          for (int i = 0; i < s[0]; ++i) out[i] = (src[i * sx] & v) == v;
        }
      }
    }
}

}  // namespace

void select_flags(const povstream_patch& p, const config::CellBox& box, const std::uint32_t* values,
                  std::size_t flags, std::uint8_t* masks) {
  switch (p.type) {
    case POVSTREAM_UINT8:
      return select_typed<std::uint8_t>(p, box, values, flags, masks);
    case POVSTREAM_UINT16:
      return select_typed<std::uint16_t>(p, box, values, flags, masks);
    default:
      return select_typed<std::uint32_t>(p, box, values, flags, masks);
  }
}

CellFieldProducer::CellFieldProducer(const std::vector<config::CellFieldSpec>& cellfields, int rank)
    : cellfields_(cellfields),
      rank_(rank),
      values_(cellfields.size()),
      patch_numbers_(cellfields.size(), 0) {}

void CellFieldProducer::name_flag(std::string_view field, std::string_view name, std::uint64_t bits) {
  const std::string call =
      "name_flag('" + std::string(field) + "', '" + std::string(name) + "', " + std::to_string(bits) + ")";
  if (field.empty()) throw AdaptorError(tag(rank_) + " " + call + ": the flag field's name is empty");
  if (config::canonical_name(name).empty())
    throw AdaptorError(tag(rank_) + " " + call + ": the flag's name is empty");
  if (bits == 0)
    throw AdaptorError(tag(rank_) + " " + call +
                       ": a flag's bits are never 0 ((f & 0) == 0 would select every cell)");
  auto it = names_.find(field);
  if (it == names_.end()) it = names_.emplace(std::string(field), FieldNames{}).first;
  FieldNames& n = it->second;
  if (n.put)
    throw AdaptorError(tag(rank_) + " " + call + ": the flag field " + std::string(field) +
                       " was already put (put_flags): name its flags after open and before its first "
                       "put_flags, when its CellFields' flags are resolved");
  const std::string canonical = config::canonical_name(name);
  for (const config::SolverFlag& f : n.flags) {
    if (config::canonical_name(f.name) != canonical) continue;
    if (f.bits == bits) return;  // named again alike
    throw AdaptorError(tag(rank_) + " " + call + ": " + f.name + " is already " + std::to_string(f.bits) +
                       " in " + std::string(field));
  }
  n.flags.push_back({std::string(name), bits});
}

void CellFieldProducer::resolve(const config::CellFieldSpec& cf) {
  static const std::vector<config::SolverFlag> none;
  const auto it = names_.find(cf.field);
  const std::vector<config::SolverFlag>& declared = it == names_.end() ? none : it->second.flags;
  std::vector<std::uint32_t> values(cf.flags.size());
  for (std::size_t k = 0; k < cf.flags.size(); ++k) {
    const config::CellFlagSpec& f = cf.flags[k];
    const std::string what = tag(rank_) + " put_flags('" + cf.field + "'): CellField " +
                             std::to_string(cf.id) + " (" + cf.where.str() + ") flag " + std::to_string(k) +
                             " (" + f.where.str() + ") value " + f.value_text();
    std::string why;
    const std::uint64_t v = config::resolve_flag(f, cf.field, declared, why);
    if (v == 0) throw AdaptorError(what + ": " + why);
    if (v > 0xffffffffu)
      throw AdaptorError(
          what + " is " + std::to_string(v) +
          ", which needs a 64-bit (u64) flag field; povstream takes u8, u16 and u32 flag fields");
    values[k] = static_cast<std::uint32_t>(v);
    for (std::size_t j = 0; j < k; ++j)
      if (values[j] == values[k])
        throw AdaptorError(what + " is " + std::to_string(v) + ", as is flag " + std::to_string(j) + " (" +
                           cf.flags[j].where.str() + ") value " + cf.flags[j].value_text() +
                           ": two flags of a CellField select the same cells");
  }
  values_[cf.id] = std::move(values);
}

bool CellFieldProducer::needs(std::string_view field) const {
  for (const auto& c : cellfields_)
    if (c.field == field) return true;
  return false;
}

void CellFieldProducer::check_flag_widths(std::string_view field, povstream_value_type type) const {
  const std::uint32_t widest = type == POVSTREAM_UINT8 ? 0xffu : type == POVSTREAM_UINT16 ? 0xffffu : ~0u;
  for (const auto& cf : cellfields_) {
    if (cf.field != field) continue;
    for (std::size_t k = 0; k < cf.flags.size(); ++k) {
      const std::uint32_t value = values_[cf.id][k];
      if (value <= widest) continue;
      const config::CellFlagSpec& f = cf.flags[k];
      throw AdaptorError(tag(rank_) + " put_flags('" + std::string(field) + "'): CellField " +
                         std::to_string(cf.id) + " (" + cf.where.str() + ") flag " + std::to_string(k) +
                         " has value " + (f.name.empty() ? "" : f.name + " = ") + std::to_string(value) +
                         ", which needs a " + config::flag_types_that_hold(value) +
                         " flag field; this one is " +
                         (type == POVSTREAM_UINT8 ? "u8 (POVSTREAM_UINT8)" : "u16 (POVSTREAM_UINT16)") +
                         ", so no cell could carry it");
    }
  }
}

void CellFieldProducer::put(std::string_view field, const povstream_patch& p, const config::CellBox& block,
                            Frames& frames) {
  auto named = names_.find(field);
  if (named == names_.end()) named = names_.emplace(std::string(field), FieldNames{}).first;
  if (!named->second.put) {
    for (const auto& cf : cellfields_)  // throws before naming is closed: the next put tries again
      if (cf.field == field) resolve(cf);
    named->second.put = true;
  }
  check_flag_widths(field, p.type);
  if (counted_frame_ != frames.number()) {
    counted_frame_ = frames.number();
    patch_numbers_.assign(cellfields_.size(), 0);
  }
  for (const auto& cf : cellfields_) {
    if (cf.field != field) continue;
    const config::CellBox box = cf.box.intersect(block);
    if (box.empty()) continue;
    const std::uint32_t patch = patch_numbers_[cf.id]++;
    if (frames.dropped()) continue;
    const std::size_t n = static_cast<std::size_t>(box.cells()), flags = cf.flags.size();
    std::uint32_t values[64];
    std::vector<std::uint32_t> many;
    std::uint32_t* v = values;
    if (flags > 64) {
      many.resize(flags);
      v = many.data();
    }
    for (std::size_t k = 0; k < flags; ++k) v[k] = values_[cf.id][k];
    masks_.resize(n * flags);
    select_flags(p, box, v, flags, masks_.data());

    for (std::size_t k = 0; k < flags; ++k) {
      const wire::Encoding e = wire::encode_cell_mask(masks_.data() + k * n, n, encoded_);
      const std::uint64_t digest = wire::cell_mask_digest(e, encoded_.data(), encoded_.size());
      const auto key = std::make_tuple(cf.id, k, patch);
      auto it = sent_.find(key);
      const bool whole = it == sent_.end() || it->second.digest != digest || !(it->second.box == box) ||
                         frames.number() - it->second.frame >= POVSTREAM_FULL_MASK_EVERY;
      Bulk bytes = frames.reserve(whole ? encoded_.size() : 0);
      if (!bytes.data()) break;  // the frame is dropped: the next frame sends what this one would have
      if (whole) std::memcpy(bytes.data(), encoded_.data(), encoded_.size());
      PayloadSpec spec;
      spec.kind = wire::PAYLOAD_KIND_CELLFIELD;
      spec.item = static_cast<std::uint32_t>(cf.id);
      spec.sub = static_cast<std::uint32_t>(k);
      spec.patch = patch;
      spec.type = wire::VALUE_TYPE_UINT8;
      spec.components = 1;
      spec.box = &box;
      spec.encoding = e;
      spec.mask.digest = digest;
      spec.mask.unchanged = !whole;
      frames.send(spec, std::move(bytes));
      if (whole) sent_[key] = Sent{box, digest, frames.number()};
    }
  }
}

}  // namespace povstream::adaptor
