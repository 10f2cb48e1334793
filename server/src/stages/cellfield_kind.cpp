// The CellField kind on the wire: a rank's selection mask of one flag (Payload::sub: the flag's index in
// its CellField) over a box inside the CellField's, encoded (wire/cell_mask.hpp). Geometry is static:
// the adaptor sends a piece whose mask did not change as `unchanged` (no bytes, the mask's digest), and
// ingest puts the last whole mask of that piece into the frame, so the stage always sees whole masks.
#include <iterator>
#include <map>
#include <tuple>

#include "../decode.hpp"
#include "../kind.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::server::kinds_builtin {
namespace {

std::string shape(std::uint32_t flag, Shape* out) {
  if (flag > kMaxIndex) return "for flag " + std::to_string(flag);
  *out = Shape::Mask;
  return "";
}

std::string placement(const RunConfig& run, const Payload& p) {
  const auto& cfs = run.povray.cellfields;
  if (p.item < 0 || static_cast<std::size_t>(p.item) >= cfs.size())
    return "a payload for CellField " + std::to_string(p.item) + ", the configuration has " +
           std::to_string(cfs.size());
  const config::CellFieldSpec& cf = cfs[static_cast<std::size_t>(p.item)];
  if (p.sub < 0 || static_cast<std::size_t>(p.sub) >= cf.flags.size())
    return "a payload for flag " + std::to_string(p.sub) + " of CellField " + std::to_string(p.item) +
           ", which has " + std::to_string(cf.flags.size());
  if (!cf.box.contains(p.box))
    return "CellField " + std::to_string(p.item) + " payload box " + p.box.str() +
           " is not inside the CellField's " + cf.box.str();
  return "";
}

// The last whole mask of each piece, capped per rank (pieces) and per run (bytes), so that a peer cannot
// fill it without bound.
class MaskStore : public KindIngest {
 public:
  std::string take(const wire::Payload& w, zmq::message_t&& bulk, Payload& p) override {
    const Key key{p.rank, p.item, p.sub, p.patch};
    if (!w.unchanged()) {
      const auto it = masks_.find(key);
      const std::uint64_t before = it != masks_.end() && it->second.bulk ? it->second.bulk->size() : 0;
      const auto pieces = std::distance(masks_.lower_bound(Key{p.rank, -1, -1, -1}),
                                        masks_.lower_bound(Key{p.rank + 1, -1, -1, -1}));
      if (it == masks_.end() && static_cast<std::size_t>(pieces) >= kMaxMasksPerRank)
        return "rank " + std::to_string(p.rank) + " has " + std::to_string(kMaxMasksPerRank) +
               " CellField pieces stored, the most a rank may have";
      if (bytes_ - before + bulk.size() > kMaxMaskBytes)
        return "the run's stored CellField masks would exceed " + std::to_string(kMaxMaskBytes) + " bytes";
      bytes_ += bulk.size() - before;
      const Mask& m = masks_[key] =
          Mask{p.box, p.encoding, w.digest(), std::make_shared<zmq::message_t>(std::move(bulk))};
      p.bulk = m.bulk;
      return "";
    }
    // An unchanged piece never stored creates no entry: only whole masks (capped above) fill the store.
    const auto it = masks_.find(key);
    const Mask* m = it != masks_.end() ? &it->second : nullptr;
    if (!m || !m->bulk || m->digest != w.digest() || !(m->box == p.box)) {
      const std::string have = !m || !m->bulk ? "none (the server attached after it was sent?)"
                                              : "one of digest " + hex(m->digest) + " over " + m->box.str();
      return "rank " + std::to_string(p.rank) + "'s CellField " + std::to_string(p.item) + " flag " +
             std::to_string(p.sub) + " patch " + std::to_string(p.patch) + " is unchanged from mask " +
             hex(w.digest()) + " over " + p.box.str() + ", and the last mask this server has is " + have +
             "; the adaptor sends it whole again within " + std::to_string(wire::kFullMaskEvery) + " frames";
    }
    p.encoding = m->encoding;
    p.bulk = m->bulk;
    return "";
  }

 private:
  struct Mask {
    config::CellBox box;
    int encoding = 0;
    std::uint64_t digest = 0;
    std::shared_ptr<zmq::message_t> bulk;
  };
  using Key = std::tuple<int, int, int, int>;  // rank, CellField, flag, patch
  std::map<Key, Mask> masks_;
  std::uint64_t bytes_ = 0;  // of every mask kept
};

std::unique_ptr<KindIngest> make_store() { return std::make_unique<MaskStore>(); }

}  // namespace

const Kind& cellfield() {
  static const Kind k{PayloadKind::CellField, wire::PAYLOAD_KIND_CELLFIELD, "CellField", shape, true,
                      placement, nullptr, make_store,
                      [](const RunConfig& r) { return r.povray.cellfields.size(); }};
  return k;
}

}  // namespace povstream::server::kinds_builtin
