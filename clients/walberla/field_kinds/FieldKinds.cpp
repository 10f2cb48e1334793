// povstream's own check of the kinds of GhostLayerField the coupling reads in place (not one of waLBerla's
// apps): float and double, scalar, F = 3 components and Vector3, fzyx and zyxf, 0 to 3 ghost layers,
// several blocks per rank. Each field holds v(x, y, z) = x + 100 y + 10000 z (global cell, from 0) in its
// first component and 0 in the others, so every DensField shows v, and POV-Ray can check it at every cell.
#include <memory>

#include "blockforest/Initialization.h"
#include "core/Environment.h"
#include "field/AddToStorage.h"
#include "field/GhostLayerField.h"

#include "povstream/walberla.hpp"

namespace {
using namespace walberla;

template <class Field_T> BlockDataID add(const std::shared_ptr<StructuredBlockForest>& blocks, field::Layout layout,
                                         uint_t ghosts) {
  const BlockDataID id = field::addToStorage<Field_T>(blocks, "field", typename Field_T::value_type(), layout, ghosts);
  for (auto& block : *blocks) {
    auto* f = block.template getData<Field_T>(id);
    const CellInterval bb = blocks->getBlockCellBB(block);
    WALBERLA_FOR_ALL_CELLS_XYZ(f, {
      const double v = double(bb.xMin() + x) + 100.0 * double(bb.yMin() + y) + 10000.0 * double(bb.zMin() + z);
      if constexpr (std::is_same_v<typename Field_T::value_type, Vector3<float>>) f->get(x, y, z) = Vector3<float>(float(v), 0, 0);
      else f->get(x, y, z, 0) = typename Field_T::value_type(v);
    })
  }
  return id;
}
}  // namespace

int main(int argc, char** argv) {
  Environment env(argc, argv);
  auto blocks = blockforest::createUniformBlockGridFromConfig(env.config());
  auto pov = std::make_shared<povstream::walberla::Coupling>(blocks, povstream::walberla::parameterFile(argc, argv));
  pov->addField<GhostLayerField<double, 1>>("FIELD_D_FZYX_0", add<GhostLayerField<double, 1>>(blocks, field::fzyx, 0))
      .addField<GhostLayerField<float, 1>>("FIELD_F_ZYXF_2", add<GhostLayerField<float, 1>>(blocks, field::zyxf, 2))
      .addField<GhostLayerField<double, 3>>("FIELD_D3_ZYXF_1", add<GhostLayerField<double, 3>>(blocks, field::zyxf, 1))
      .addField<GhostLayerField<float, 3>>("FIELD_F3_FZYX_3", add<GhostLayerField<float, 3>>(blocks, field::fzyx, 3))
      .addField<GhostLayerField<Vector3<float>, 1>>("FIELD_V3_ZYXF_2",
                                                    add<GhostLayerField<Vector3<float>, 1>>(blocks, field::zyxf, 2));
  pov->write(0);
  return 0;
}
