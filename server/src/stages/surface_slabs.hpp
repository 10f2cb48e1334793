#pragma once
// The FreeSurface stage when K > 1 server processes write a frame together (frame.processes()), each
// holding only its share of the ranks' blocks. Nothing gathers the fill levels: each process owns a slab
// of the domain's planes (z, balanced by planes: povstream::mesh::slab_planes), receives from the others
// (alltoall) the cells of their blocks that its slab reads (its planes, the two above, with gradient normals
// one below) as dense boxes, meshes its slab with vertices numbered from the exclusive scan of the counts,
// and writes its part of the mesh2's sections into the one include (Comm::write_file) at offsets from the
// parts' sizes. The include is byte for byte the one a single process writes. Only `simplify` (global by
// nature) gathers the mesh, to process 0, which simplifies it and writes the include alone.
#include <string>

#include "povstream/server/stage.hpp"

namespace povstream::server::stages::surface {

void write_slabs(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir, WrittenFrame& w);

}  // namespace povstream::server::stages::surface
