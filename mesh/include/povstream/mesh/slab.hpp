#pragma once
// The mesh of a volume made slab by slab. The volume's planes (z) are split into contiguous slabs; each is
// meshed where its samples are, with its vertices numbered from a global base, and the slabs' parts laid
// one after the other are the mesh extract() makes, bit for bit. extract() is this algorithm with one slab
// (its threads are chunks of it); the server's FreeSurface stage runs one slab per server process, each
// holding only its slab's samples and the layers around it.
//
// Planes are numbered as the samples (0 .. dims[2] - 1), with outside_is_gas also the gas planes -1 and
// dims[2]. A slab owns planes [begin, end): their vertices (x- and y-edges in the plane, z-edges to the next
// plane) and the triangles of the cubes between each of them and the next. The cubes above its last plane
// reach into the next slab's first plane, whose vertices the next slab owns: this one refers to them by
// their global number, base + vertex_count() + their place in that plane.
//
// Used in four steps, each collective over the slabs when they are in different processes:
//   1. construct (classify, count): vertex_count(); the bases are the exclusive scan of the counts.
//   2. make(base): vertices, normals, triangles; inward()/outward()/unusable() are then known.
//   3. orient(flip): with Given normals, flip when the whole mesh's inward() exceed its outward().
//   4. seam_sums() to the next slab's owner; fill_unusable_normals(the previous slab's seam_sums()).
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "povstream/mesh/marching_cubes.hpp"

namespace povstream::mesh {

struct PlaneRange {
  int begin = 0, end = 0;  // [begin, end)
  bool empty() const { return end <= begin; }
  bool contains(int z) const { return z >= begin && z < end; }
};

// The planes slab `part` of `parts` owns, balanced by planes (the split of extract()'s threads); a slab owns
// none when there are more slabs than planes.
PlaneRange slab_planes(int nz, bool outside_is_gas, int part, int parts);

// The sample planes (clipped to 0 .. nz - 1) a slab reads: its own; the next two, because its last cubes
// reach into the next plane and the z-edges crossing there decide how that plane's vertices are numbered;
// with Gradient normals one below and (already included) one above, the Sobel's reach. None for a slab
// without planes.
PlaneRange slab_samples(PlaneRange planes, int nz, NormalSource normals);

// The samples a slab holds: planes [held.begin, held.end) of a volume of `dims`, x fastest; the volume's
// other planes are not read.
template <class T>
struct SlabInput {
  const T* values = nullptr;             // the first held plane's first sample
  const float* given_normals = nullptr;  // NormalSource::Given: 3 per held sample, the same layout
  std::array<int, 3> dims{0, 0, 0};      // the whole volume's
  std::array<int, 3> first_cell{1, 1, 1};
  PlaneRange held;
};

// Per vertex of the next slab's first plane, in its numbering: the sums of this slab's triangles' normals,
// which that plane's vertices without a usable normal of their own start from.
using NormalSums = std::vector<std::array<float, 3>>;

template <class T>
class SlabMesher {
 public:
  // Classifies and counts. `options.given_normals` is ignored (input.given_normals is read). Throws
  // std::invalid_argument as extract() does, and when the held planes miss some of slab_samples().
  SlabMesher(const SlabInput<T>& input, const ExtractOptions& options, PlaneRange planes);
  ~SlabMesher();
  SlabMesher(const SlabMesher&) = delete;
  SlabMesher& operator=(const SlabMesher&) = delete;

  std::uint64_t vertex_count() const;        // of the slab's planes
  std::uint64_t non_finite_samples() const;  // of the slab's planes
  // Makes the slab's part; its vertices are numbered from `vertex_base`. Throws std::length_error when the
  // numbers reach 2^32.
  void make(std::uint64_t vertex_base);
  std::uint64_t triangle_count() const;
  // How the part's normals met their edges (Given: the solver's convention is the whole mesh's majority).
  std::uint64_t outward() const;
  std::uint64_t inward() const;
  std::uint64_t unusable() const;  // vertices whose normal comes from their triangles
  void orient(bool flip);          // Given normals: flip the usable ones
  // The sums of the slab's triangles' normals (each weighted by its area) for the vertices of the next
  // slab's first plane, in their order (empty when there is none), for that slab's owner.
  NormalSums seam_sums();
  // Gives the part's vertices without a usable normal the area-weighted average of their triangles'
  // normals, starting from `from_previous` (the previous slab's seam_sums(); empty for the first slab) for
  // the slab's first plane. The additions run in the whole mesh's triangle order, so the result is bitwise
  // that of one slab.
  void fill_unusable_normals(const NormalSums& from_previous);
  // The part: vertices base .. base + vertex_count() - 1, the triangles of the slab's cubes in global
  // numbers, non_finite_samples. The mesher is spent after it.
  Mesh take();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
extern template class SlabMesher<float>;
extern template class SlabMesher<double>;

}  // namespace povstream::mesh
