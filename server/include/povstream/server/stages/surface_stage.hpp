#pragma once
// The FreeSurface stage (the `freesurface` block, report Listing 12): a frame's Surface payloads (each
// rank's blocks as a band: proto SurfacePart) are put back into ONE fill-level volume of the whole domain,
// which is meshed once (povstream::mesh), so the mesh does not depend on the decomposition. It writes
// dat/FreeSurface_<frame>.inc: one welded mesh2 (smoothsurface), or in glyph mode a cone per surface point
// along its normal; nothing is drawn when the surface is empty. Globals.inc's section selects the frame's
// file by `timestep` (scene/freesurface.hpp). Meshing is the expensive part: it runs on a writer thread,
// never on the ingest thread. With K server processes (frame.processes()) each meshes a slab of the domain
// and the include is written together, the same bytes (src/stages/surface_slabs.hpp); the functions below
// are the one-process path.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/mesh/marching_cubes.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server::stages {

// The frame's fill levels over the whole domain, as the mesher reads them.
struct FillVolume {
  std::array<int, 3> dims{0, 0, 0};
  bool f64 = false;  // the ranks' value type (float32 otherwise)
  std::vector<float> f32_values;
  std::vector<double> f64_values;
  std::vector<float> normals;  // 3 per cell, when every block carried the solver's normals
  std::uint64_t blocks = 0;
  std::uint64_t cells_covered = 0;       // summed over the blocks
  std::uint64_t non_finite_normals = 0;  // written as (0, 0, 0): no normal
};

// Rebuilds the volume from the frame's Surface payloads: a band cell gets its value, any other cell 1
// (liquid) or 0 (gas) from the block's liquid mask, cells of no block 0. Invalid blocks are skipped and
// described in `problems`.
FillVolume rebuild_fill_levels(const RunConfig& run, const CompleteFrame& frame,
                               std::vector<std::string>& problems);

// The volume's mesh at `iso`: the solver's normals when the volume has them, else the 3x3x3 gradient.
mesh::Mesh mesh_fill_levels(const FillVolume& volume, double iso);

class SurfaceStage : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::Surface; }
  std::string globals_section(const RunConfig& run) const override;
  std::vector<SceneFile> static_files(const RunConfig& run) const override;
  void write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
             WrittenFrame& out) const override;
};

}  // namespace povstream::server::stages
