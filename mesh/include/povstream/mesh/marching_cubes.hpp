#pragma once
// Marching cubes on cell-centred samples into ONE welded, closed, outward-oriented triangle mesh, and its
// POV-Ray mesh2 text. Used by the server's FreeSurface stage and by `povstream mesh`; both must write the
// same bytes for the same volume, so the text is produced here and nowhere else.
//
// Geometry: sample i (0-based) along an axis is the cell with 1-based global index first_cell + i, whose
// centre is at first_cell + i - 0.5 (solver frame, cell units). Inside is value > iso; NaN and +-Inf are
// outside (gas) and counted. With outside_is_gas the volume is surrounded by one layer of gas samples, so
// the surface closes along the domain's faces (0 boundary edges, 0 non-manifold edges).
//
// Every crossed sample edge carries exactly one vertex, shared by every triangle that uses the edge. A
// vertex never sits on a sample: its edge parameter is kept within [kEdgeMargin, 1 - kEdgeMargin], so
// values exactly equal to iso give neither coincident vertices nor zero-area triangles.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace povstream::mesh {

template <class T>
struct VolumeView {                  // T = float or double
  const T* values = nullptr;         // x fastest, then y, then z
  std::array<int, 3> dims{0, 0, 0};  // samples per axis
  // Global 1-based cell index of sample 0 (its centre is at first_cell - 0.5).
  std::array<int, 3> first_cell{1, 1, 1};
};

enum class NormalSource { None, Gradient /* 3x3x3 Sobel-type of the values */, Given };

struct ExtractOptions {
  double iso = 0.5;  // inside is value > iso; NaN/Inf count as outside (gas)
  NormalSource normals = NormalSource::Gradient;
  const float* given_normals = nullptr;  // NormalSource::Given: 3 per sample, interleaved, same layout
  bool outside_is_gas = true;            // the domain's outside counts as gas: the mesh is closed
  // Worker threads (0: the hardware's). The mesh is bitwise the same for every thread count.
  int threads = 1;
};

struct Mesh {                                           // one welded, closed, outward-oriented mesh
  std::vector<std::array<double, 3>> vertices;          // solver frame (x, y, z), cell units
  std::vector<std::array<float, 3>> normals;            // unit, outward, one per vertex (empty for None)
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise seen from outside
  std::uint64_t non_finite_samples = 0;
  bool empty() const { return triangles.empty(); }
};

// The smallest edge parameter a vertex gets (and 1 - it the largest), in units of the sample spacing.
inline constexpr double kEdgeMargin = 1.0 / 1024;

// The value gas samples (outside the volume, non-finite) take in the interpolation: 0 when iso > 0 (fill
// levels: gas holds no liquid), iso - 1 otherwise.
double gas_value(double iso);

// Throws std::invalid_argument naming the cause for a bad view (no values, a dimension not in 1..2^28),
// a non-finite iso, Given normals without given_normals or threads < 0; std::length_error beyond 2^32
// vertices.
template <class T>
Mesh extract(const VolumeView<T>& volume, const ExtractOptions& options);
extern template Mesh extract<float>(const VolumeView<float>&, const ExtractOptions&);
extern template Mesh extract<double>(const VolumeView<double>&, const ExtractOptions&);

// The decimals mesh2_sdl writes by default for vertex coordinates (cell units) and normal components:
// a rounding error of at most 0.5e-4 cell per coordinate, well below marching cubes' own (h^2/8R, 1.2e-3
// cell on a sphere of radius 100 cells; docs/REPORT.md, "Marching cubes", measures digits against error,
// bytes and POV-Ray's parse time). POV-Ray keeps mesh vertices in single precision: beyond about 5
// decimals at coordinates in the hundreds, more digits change nothing it holds.
inline constexpr int kDefaultDigits = 4;
inline constexpr int kMaxDigits = 9;

// POV-Ray text: `mesh2 { vertex_vectors {...} normal_vectors {...} face_indices {...} inside_vector <...> }`
// with POV-Ray's <x, z, y>; nothing at all for an empty mesh (the caller writes no object). `modifiers`
// (the vis type's texture/interior/...) go inside the mesh2 before its closing brace. Coordinates and
// normal components are rounded to `digits` decimals (1..kMaxDigits, else std::invalid_argument), trailing
// zeros dropped; one vector or triangle per line.
std::string mesh2_sdl(const Mesh& mesh, std::string_view modifiers = {}, int digits = kDefaultDigits);

// The same text handed to `sink` in blocks of up to ~128 KiB, in order (a file written this way never
// holds the whole text in memory). Nothing for an empty mesh.
using Mesh2Sink = std::function<void(std::string_view)>;
void write_mesh2(const Mesh& mesh, std::string_view modifiers, int digits, const Mesh2Sink& sink);

// The same text in its sections, for a mesh whose parts are written in different places (the K server
// processes of the FreeSurface stage each write their slab's part into one file): the text is
//   mesh2_open(Vertices, V) + the parts' items + mesh2_open(Normals, V) + the parts' items (when the mesh has
//   normals) + mesh2_open(Faces, F) + the parts' items + mesh2_close(modifiers),
// each section's parts in vertex order (a part's triangles name vertices by their global numbers). For one
// part holding the whole mesh that is exactly write_mesh2's text.
enum class Mesh2Section { Vertices, Normals, Faces };
std::string mesh2_open(Mesh2Section section, std::uint64_t count);  // and the previous section's close
std::string mesh2_close(std::string_view modifiers);
// One part's items of a section (",\n<x,z,y>" or ",\n<a,b,c>" each), to `sink` in blocks.
void write_mesh2_items(const Mesh& part, Mesh2Section section, int digits, const Mesh2Sink& sink);

// The inside_vector mesh2_sdl writes (POV-Ray frame): not parallel to any axis or cube diagonal, so the
// inside test's ray does not run along the grid-aligned edges of the mesh.
inline constexpr std::array<double, 3> kInsideVector{0.3119, 0.5417, 0.7806};

}  // namespace povstream::mesh
