#pragma once
// povstream for waLBerla applications: header-only, templates over waLBerla's own types, so povstream
// never links waLBerla and waLBerla never needs povstream. Include it after waLBerla's headers.
//
//   auto pov = std::make_shared<povstream::walberla::Coupling>(blocks, povstream::walberla::parameterFile(argc, argv));
//   pov->addDensityAndVelocity<PdfField_T>("FIELD_DENSITY", "FIELD_VELOCITY", pdfFieldId,
//                                          povstream::walberla::Fluid<FlagField_T>{flagFieldId, fluidFlagUID})
//       .addFlagField<FlagField_T>("FLAG_FIELD", flagFieldId);  // the constructor is collective
//   povstream::walberla::addToTimeloop(timeloop, pov);  // a frame after every `spacing`-th time step
//
// What travels, per local block (`for (auto& block : *blocks)`, placed by getBlockCellBB):
//   addField       a scalar or vector GhostLayerField (float or double, Vector3 or F components, fzyx or
//                  zyxf, any ghost width), read in place through its strides;
//   addDensity /
//   addVelocity /
//   addDensityAndVelocity  density and velocity (its norm) of a PDF field, as its lattice model computes
//                  them, optionally only in the fluid cells;
//   addFlagField   a FlagField, its flags named as waLBerla registered them (CellField `value NoSlip`);
//   addFillLevels  free-surface fill levels, with the app's interface normals if it has them;
//   addObjects     rigid objects (povstream/walberla/mesa_pd.hpp makes them from mesa_pd particles).
// A frame's step is the number of time steps done: written after time step t (counted from 0), it is step
// t + 1, the state waLBerla's VTK output (a function before each time step, lbm::VTKOutput and the
// free-surface apps) writes as its file t + 1. Call write(0) before the loop for the initial state.
//
// The run's geometry comes from the forest: domain = its cells, dx = its cell size (the parameter file
// may repeat dx; they must agree), ranks = MPIManager's communicator (Cartesian and reordered, or not).
// Refused with a clear error: a refined forest, cells that are not cubes, a domain whose AABB does not
// start at the origin.
//
// Errors: open (the constructor) throws povstream::AdaptorError for a parameter file povstream cannot use.
// Later, a put that fails (a field that does not fit, a flag name the file asks for that the solver never
// registered) is logged once and ends streaming; the simulation runs on. close() runs before
// MPI_Finalize whatever the order of destruction (an attribute on MPI_COMM_SELF, which MPI_Finalize
// deletes first).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "povstream/adaptor.hpp"

#include "blockforest/StructuredBlockForest.h"
#include "core/cell/CellInterval.h"
#include "core/logging/Logging.h"
#include "core/math/Vector3.h"
#include "core/mpi/MPIManager.h"
#include "domain_decomposition/BlockDataID.h"
#include "field/FlagField.h"
#include "field/GhostLayerField.h"

// waLBerla's logging macros name `walberla::` unqualified, which inside povstream::walberla would mean this
// namespace: they are called from here, before it opens.
namespace povstream::walberla_log {
inline void warning(const std::string& message) { WALBERLA_LOG_WARNING(message); }
inline void info_on_root(const std::string& message) { WALBERLA_LOG_INFO_ON_ROOT(message); }
inline void info(const std::string& message) { WALBERLA_LOG_INFO(message); }
}  // namespace povstream::walberla_log

namespace povstream::walberla {

namespace detail {

template <class T> struct Element {  // what a field stores per component
  using type = T;
  static constexpr int components = 1;
};
template <class T> struct Element<::walberla::Vector3<T>> {
  using type = T;
  static constexpr int components = 3;
};

template <class T> constexpr povstream_value_type value_type() {
  if constexpr (std::is_same_v<T, float>) return POVSTREAM_FLOAT32;
  else if constexpr (std::is_same_v<T, double>) return POVSTREAM_FLOAT64;
  else if constexpr (std::is_same_v<T, std::uint8_t>) return POVSTREAM_UINT8;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return POVSTREAM_UINT16;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return POVSTREAM_UINT32;
  else static_assert(sizeof(T) == 0, "povstream takes float or double fields and u8, u16 or u32 flag fields");
}

// The block's interior in povstream's global cells (1-based, inclusive); waLBerla's are 0-based.
inline void place(povstream_patch& p, const ::walberla::CellInterval& bb) {
  p.lo[0] = int(bb.xMin()) + 1, p.lo[1] = int(bb.yMin()) + 1, p.lo[2] = int(bb.zMin()) + 1;
  p.hi[0] = int(bb.xMax()) + 1, p.hi[1] = int(bb.yMax()) + 1, p.hi[2] = int(bb.zMax()) + 1;
}

// A GhostLayerField as it lies in memory: no copy, any layout, padding and ghost width.
template <class Field_T> povstream_patch patch_of(const Field_T& f, const ::walberla::CellInterval& bb) {
  using E = Element<typename Field_T::value_type>;
  static_assert(E::components == 1 || Field_T::F_SIZE == 1, "a field of Vector3 has one Vector3 per cell");
  const auto gl = ::walberla::cell_idx_c(f.nrOfGhostLayers());
  povstream_patch p{};
  place(p, bb);
  p.ghost = int(gl);
  p.data = f.dataAt(-gl, -gl, -gl, 0);
  p.type = value_type<typename E::type>();
  p.components = E::components * int(Field_T::F_SIZE);
  // Strides in Field_T's elements; a Vector3 element is E::components values.
  p.stride_x = f.xStride() * E::components;
  p.stride_y = f.yStride() * E::components;
  p.stride_z = f.zStride() * E::components;
  p.stride_c = E::components == 1 ? f.fStride() : 1;
  return p;
}

}  // namespace detail

// The parameter file on waLBerla's command line, found by waLBerla's rule (config/Create.cpp): the first
// argument that is not a `-Block.key value` pair. Those pairs change waLBerla's reading of the file, not
// povstream's: the povray block is read as the file has it.
inline std::string parameterFile(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (i < argc - 1 && argv[i][0] == '-') ++i;
    else return argv[i];
  }
  throw AdaptorError("povstream: no parameter file on the command line");
}

// The fluid cells of a flag field, for the PDF-derived quantities: cells without `flag` show `outside`.
template <class FlagField_T> struct Fluid {
  ::walberla::ConstBlockDataID flagField;
  ::walberla::FlagUID flag;
  std::optional<double> outside;  // what the other cells show (unset: density 1, velocity 0)

  // Per block: which interior cells are fluid.
  auto in(const ::walberla::IBlock& block) const {
    const auto* flags = block.template getData<FlagField_T>(flagField);
    if (!flags->flagExists(flag))
      throw AdaptorError("povstream: the flag field has no flag '" + flag.getIdentifier() + "' to tell fluid cells by");
    return [flags, mask = flags->getFlag(flag)](auto x, auto y, auto z) { return flags->isFlagSet(x, y, z, mask); };
  }
};

namespace detail {
struct AllCells {
  auto in(const ::walberla::IBlock&) const {
    return [](auto, auto, auto) { return true; };
  }
};
}  // namespace detail

class Coupling {
 public:
  using Forest = ::walberla::StructuredBlockForest;

  // Opens povstream on every rank of MPIManager's communicator (collective: construct it on all ranks,
  // once the blocks exist). endpoint "" -> $POVSTREAM_ENDPOINT -> the povray block's `server`.
  //
  // The scene's unit: a value of the povray block without `L` is divided by dx, the forest's cell size, or
  // `physicalDx` when the forest counts in cells (dx 1) while the parameter file speaks in metres (as
  // waLBerla's FluidizedBed does, with its own `dx` in SI units).
  Coupling(std::shared_ptr<Forest> blocks, const std::string& parameterFile,
           std::optional<double> physicalDx = std::nullopt, const std::string& endpoint = "")
      : blocks_(std::move(blocks)) {
    check_forest();
    AdaptorOptions o;
    o.parameter_file = parameterFile;
    o.domain = {int(blocks_->getNumberOfXCells()), int(blocks_->getNumberOfYCells()),
                int(blocks_->getNumberOfZCells())};
    o.dx = physicalDx ? *physicalDx : double(blocks_->dx());
    o.endpoint = endpoint;
    adaptor_ = Adaptor::open(o, adaptor::make_mpi_comm(::walberla::mpi::MPIManager::instance()->comm()));
    close_before_finalize();
  }
  ~Coupling() { close(); }
  Coupling(const Coupling&) = delete;
  Coupling& operator=(const Coupling&) = delete;

  // A scalar or vector GhostLayerField, handed over in place (vectors are shown as their norm).
  template <class Field_T> Coupling& addField(const std::string& name, ::walberla::ConstBlockDataID id) {
    puts_.push_back([this, name, id] {
      if (!adaptor_->needs_field(name)) return;
      for (auto& block : *blocks_) {
        const auto* f = block.template getData<Field_T>(id);
        const povstream_patch p = detail::patch_of(*f, blocks_->getBlockCellBB(block));
        adaptor_->put_field(name, p);
      }
    });
    return *this;
  }

  // The density of a PDF field (lbm::PdfField<LatticeModel>), in the lattice model's units.
  template <class PdfField_T> Coupling& addDensity(const std::string& name, ::walberla::ConstBlockDataID id) {
    return add_derived<PdfField_T>({name, ""}, id, detail::AllCells{}, {0.0, 0.0});
  }
  // The same only in the cells that carry `fluid` (waLBerla's DomainFilter): the others show `outside`.
  // PDFs inside walls and obstacles are whatever the boundary handling left there, even NaN.
  template <class PdfField_T, class FlagField_T>
  Coupling& addDensity(const std::string& name, ::walberla::ConstBlockDataID id, const Fluid<FlagField_T>& fluid) {
    return add_derived<PdfField_T>({name, ""}, id, fluid, {fluid.outside.value_or(1.0), 0.0});
  }

  // The velocity of a PDF field, as its lattice model computes it: its norm |u|, what a DensField shows.
  template <class PdfField_T> Coupling& addVelocity(const std::string& name, ::walberla::ConstBlockDataID id) {
    return add_derived<PdfField_T>({"", name}, id, detail::AllCells{}, {0.0, 0.0});
  }
  template <class PdfField_T, class FlagField_T>
  Coupling& addVelocity(const std::string& name, ::walberla::ConstBlockDataID id, const Fluid<FlagField_T>& fluid) {
    return add_derived<PdfField_T>({"", name}, id, fluid, {0.0, fluid.outside.value_or(0.0)});
  }

  // Both in one pass over the PDFs (each cell's PDFs are read once: half the time of the two calls).
  // Outside the fluid: density `fluid.outside` (unset: 1), velocity 0.
  template <class PdfField_T, class FlagField_T>
  Coupling& addDensityAndVelocity(const std::string& density, const std::string& velocity,
                                  ::walberla::ConstBlockDataID id, const Fluid<FlagField_T>& fluid) {
    return add_derived<PdfField_T>({density, velocity}, id, fluid, {fluid.outside.value_or(1.0), 0.0});
  }
  template <class PdfField_T>
  Coupling& addDensityAndVelocity(const std::string& density, const std::string& velocity,
                                  ::walberla::ConstBlockDataID id) {
    return add_derived<PdfField_T>({density, velocity}, id, detail::AllCells{}, {0.0, 0.0});
  }

  // A FlagField. Its flags are named to povstream as waLBerla registered them (FlagUID -> its bits), so a
  // CellField's `value NoSlip;` (or NOSLIP: names compare case-insensitively) selects waLBerla's NoSlip
  // cells whatever bit they got.
  template <class FlagField_T> Coupling& addFlagField(const std::string& name, ::walberla::ConstBlockDataID id) {
    puts_.push_back([this, name, id, named = false]() mutable {
      if (!adaptor_->needs_field(name)) return;
      for (auto& block : *blocks_) {
        const auto* f = block.template getData<FlagField_T>(id);
        if (!named) {  // every block registers the same flags in the same order
          std::vector<::walberla::FlagUID> uids;
          f->getAllRegisteredFlags(uids);
          std::string said;
          for (const auto& uid : uids) {
            const auto bits = std::uint64_t(f->getFlag(uid));
            adaptor_->name_flag(name, uid.getIdentifier(), bits);
            said += (said.empty() ? "" : ", ") + uid.getIdentifier() + " " + std::to_string(bits);
          }
          walberla_log::info_on_root("povstream: flag field " + name + ": " + said);
          named = true;
        }
        adaptor_->put_flags(name, detail::patch_of(*f, blocks_->getBlockCellBB(block)));
      }
    });
    return *this;
  }

  // Free-surface fill levels (0 gas .. 1 liquid) for the `freesurface` block, and optionally the app's
  // interface normals (a Vector3 field of the same blocks).
  template <class FillField_T, class NormalField_T = FillField_T>
  Coupling& addFillLevels(::walberla::ConstBlockDataID fill,
                          std::optional<::walberla::ConstBlockDataID> normals = std::nullopt) {
    puts_.push_back([this, fill, normals] {
      for (auto& block : *blocks_) {
        const auto bb = blocks_->getBlockCellBB(block);
        const povstream_patch f = detail::patch_of(*block.template getData<FillField_T>(fill), bb);
        if (normals) {
          const povstream_patch n = detail::patch_of(*block.template getData<NormalField_T>(*normals), bb);
          adaptor_->put_fill_levels(f, &n);
        } else {
          adaptor_->put_fill_levels(f);
        }
      }
    });
    return *this;
  }

  // Rigid objects: `produce` fills the states of the objects this rank owns (in cells, the solver's frame;
  // see povstream_object). povstream/walberla/mesa_pd.hpp has the producer for mesa_pd particles.
  Coupling& addObjects(std::function<void(std::vector<povstream_object>&)> produce) {
    puts_.push_back([this, produce = std::move(produce)] {
      objects_.clear();
      produce(objects_);
      if (adaptor_->put_objects(objects_.data(), objects_.size()) > 0)
        walberla_log::warning("povstream: " + adaptor_->last_objects_error());
    });
    return *this;
  }

  // Writes a frame for `step` if it is one (every `spacing` steps); a no-op once streaming has ended.
  void write(std::int64_t step) {
    if (!adaptor_ || failed_) return;
    try {
      if (!adaptor_->begin_frame(step)) return;
      note_block_moves(step);
      for (auto& put : puts_) {
        if (adaptor_->frame_dropped()) break;
        put();
      }
      adaptor_->end_frame();
    } catch (const std::exception& e) {
      failed_ = true;  // the simulation matters more than its pictures
      walberla_log::warning("povstream: streaming ends at step " + std::to_string(step) + ": " + e.what());
    }
  }

  // Flushes and says goodbye (bounded by the povray block's close_timeout). Idempotent.
  void close() {
    if (!adaptor_) return;
    forget_finalize_hook();
    adaptor_->close();
    adaptor_.reset();
  }

  Adaptor& adaptor() { return *adaptor_; }
  // Frames in which this rank's blocks were not those of its previous frame (load balancing moved some).
  std::uint64_t framesWithMovedBlocks() const { return moved_frames_; }
  bool streaming() const { return adaptor_ && !failed_; }

 private:
  // Density and |u| of a PDF field per interior cell into scratch planes, handed over block by block;
  // names[0] density, names[1] velocity ("" or a field the scene does not show: not computed).
  template <class PdfField_T, class Cells>
  Coupling& add_derived(std::array<std::string, 2> names, ::walberla::ConstBlockDataID id, Cells cells,
                        std::array<double, 2> outside) {
    puts_.push_back([this, names, id, cells, outside] {
      const bool want_rho = !names[0].empty() && adaptor_->needs_field(names[0]);
      const bool want_u = !names[1].empty() && adaptor_->needs_field(names[1]);
      if (!want_rho && !want_u) return;  // the scene shows neither: nothing to compute
      for (auto& block : *blocks_) {
        const auto* pdf = block.template getData<PdfField_T>(id);
        const auto bb = blocks_->getBlockCellBB(block);
        const std::size_t n = pdf->xSize() * pdf->ySize() * pdf->zSize();
        scratch_.resize(2 * n);
        double* rho = scratch_.data();
        double* speed = rho + n;
        const auto fluid = cells.in(block);
        std::size_t c = 0;
        for (::walberla::cell_idx_t z = 0; z < ::walberla::cell_idx_c(pdf->zSize()); ++z)
          for (::walberla::cell_idx_t y = 0; y < ::walberla::cell_idx_c(pdf->ySize()); ++y)
            for (::walberla::cell_idx_t x = 0; x < ::walberla::cell_idx_c(pdf->xSize()); ++x, ++c) {
              if (!fluid(x, y, z)) {
                rho[c] = outside[0], speed[c] = outside[1];
              } else if (want_u) {
                ::walberla::Vector3<::walberla::real_t> u;
                rho[c] = double(pdf->getDensityAndVelocity(u, x, y, z));
                speed[c] = std::sqrt(double(u[0]) * double(u[0]) + double(u[1]) * double(u[1]) +
                                     double(u[2]) * double(u[2]));
              } else {
                rho[c] = double(pdf->getDensity(x, y, z));
              }
            }
        povstream_patch at{};
        detail::place(at, bb);
        povstream_patch p{};
        if (want_rho) {
          povstream_patch_contiguous(&p, at.lo, at.hi, 0, rho, POVSTREAM_FLOAT64, 1, 1);
          adaptor_->put_field(names[0], p);
        }
        if (want_u && !adaptor_->frame_dropped()) {
          povstream_patch_contiguous(&p, at.lo, at.hi, 0, speed, POVSTREAM_FLOAT64, 1, 1);
          adaptor_->put_field(names[1], p);
        }
      }
    });
    return *this;
  }

  void check_forest() const {
    const auto& d = blocks_->getDomain();
    if (blocks_->getNumberOfLevels() > 1)
      throw AdaptorError("povstream: a refined block forest (" + std::to_string(blocks_->getNumberOfLevels()) +
                         " levels) cannot be streamed: povstream's scene is one uniform grid");
    if (blocks_->dx() != blocks_->dy() || blocks_->dx() != blocks_->dz())
      throw AdaptorError("povstream: cells are not cubes (dx, dy, dz = " + std::to_string(blocks_->dx()) + ", " +
                         std::to_string(blocks_->dy()) + ", " + std::to_string(blocks_->dz()) +
                         "): the scene's DensFields need one cell size");
    if (d.xMin() != 0 || d.yMin() != 0 || d.zMin() != 0)
      throw AdaptorError("povstream: the domain's AABB starts at <" + std::to_string(d.xMin()) + ", " +
                         std::to_string(d.yMin()) + ", " + std::to_string(d.zMin()) +
                         ">, not at the origin: povstream places cell i at [(i-1) dx, i dx]");
  }

  // MPI_Finalize deletes MPI_COMM_SELF's attributes before anything else: close there if still open
  // (walberla::Environment finalizes in its destructor, which may run before this object's).
  static int on_finalize(MPI_Comm, int, void* self, void*) {
    auto* c = static_cast<Coupling*>(self);
    if (c->keyval_ == MPI_KEYVAL_INVALID) return MPI_SUCCESS;  // close() is deleting the attribute
    c->keyval_ = MPI_KEYVAL_INVALID;
    c->close();
    return MPI_SUCCESS;
  }
  void close_before_finalize() {
    MPI_Comm_create_keyval(MPI_COMM_NULL_COPY_FN, &Coupling::on_finalize, &keyval_, nullptr);
    MPI_Comm_set_attr(MPI_COMM_SELF, keyval_, this);
  }
  void forget_finalize_hook() {
    if (keyval_ == MPI_KEYVAL_INVALID) return;
    int finalized = 0;
    MPI_Finalized(&finalized);
    const int keyval = keyval_;
    keyval_ = MPI_KEYVAL_INVALID;
    if (finalized) return;
    MPI_Comm_delete_attr(MPI_COMM_SELF, keyval);
    int kv = keyval;
    MPI_Comm_free_keyval(&kv);
  }

  // Load balancing moves blocks between ranks; each frame hands over the blocks the rank holds then.
  // Said (waLBerla's log, INFO) when they changed, so a run's log shows which frames came after a move.
  void note_block_moves(std::int64_t step) {
    std::vector<std::array<::walberla::cell_idx_t, 3>> now;
    for (auto& block : *blocks_) {
      const auto bb = blocks_->getBlockCellBB(block);
      now.push_back({bb.xMin(), bb.yMin(), bb.zMin()});
    }
    std::sort(now.begin(), now.end());
    if (frames_ > 0 && now != held_) {
      std::size_t stayed = 0;
      for (const auto& b : now) stayed += std::binary_search(held_.begin(), held_.end(), b);
      ++moved_frames_;
      walberla_log::info("povstream: step " + std::to_string(step) + ": this rank holds " +
                         std::to_string(now.size()) + " blocks, " + std::to_string(now.size() - stayed) +
                         " arrived and " + std::to_string(held_.size() - stayed) + " left since its last frame");
    }
    held_ = std::move(now);
    ++frames_;
  }

  std::shared_ptr<Forest> blocks_;
  std::vector<std::array<::walberla::cell_idx_t, 3>> held_;
  std::uint64_t frames_ = 0, moved_frames_ = 0;
  std::unique_ptr<Adaptor> adaptor_;
  std::vector<std::function<void()>> puts_;
  std::vector<double> scratch_;
  std::vector<povstream_object> objects_;
  bool failed_ = false;
  int keyval_ = MPI_KEYVAL_INVALID;
};

// After every time step (Timeloop::addFuncAfterTimeStep): write(steps done). The time loop keeps the
// coupling alive; it is closed when the last owner lets go, or at MPI_Finalize.
template <class Timeloop_T>
void addToTimeloop(Timeloop_T& timeloop, const std::shared_ptr<Coupling>& coupling,
                   const std::string& name = "povstream") {
  timeloop.addFuncAfterTimeStep(
      [coupling, &timeloop] { coupling->write(std::int64_t(timeloop.getCurrentTimeStep()) + 1); }, name);
}

}  // namespace povstream::walberla
