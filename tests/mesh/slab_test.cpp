// The mesh made slab by slab (slab.hpp), each slab holding only the samples it reads, laid end to end: the
// mesh extract() makes, bit for bit, for any number of slabs (also more slabs than planes), on fields with
// vertices whose normals come from their triangles at the seams, the solver's normals, values exactly at
// the iso level on a seam plane, and an open volume.
#include "povstream/mesh/slab.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "check.hpp"
#include "fields.hpp"

namespace povstream::mesh {
namespace {

template <class V>
bool same_bits(const V& a, const V& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

// The parts of `parts` slabs, in order, as K processes would make them (each its own SlabMesher over its
// held planes only; the counts, bases and sums handed on as the server's stage does).
template <class T>
Mesh by_slabs(const std::vector<T>& v, std::array<int, 3> d, const ExtractOptions& o, int parts,
              const std::vector<float>* normals = nullptr) {
  const std::size_t plane = std::size_t(d[0]) * d[1];
  std::vector<std::unique_ptr<SlabMesher<T>>> slabs;
  std::vector<std::vector<T>> held(parts);
  std::vector<std::vector<float>> held_normals(parts);
  for (int p = 0; p < parts; ++p) {
    const PlaneRange planes = slab_planes(d[2], o.outside_is_gas, p, parts);
    SlabInput<T> in;
    in.dims = d;
    in.held = slab_samples(planes, d[2], o.normals);
    // A copy of the held planes only: reading beyond them would read outside the copy.
    held[p].assign(v.begin() + std::ptrdiff_t(plane * in.held.begin), v.begin() + std::ptrdiff_t(plane * in.held.end));
    in.values = held[p].empty() ? nullptr : held[p].data();
    if (normals) {
      held_normals[p].assign(normals->begin() + std::ptrdiff_t(3 * plane * in.held.begin),
                             normals->begin() + std::ptrdiff_t(3 * plane * in.held.end));
      in.given_normals = held_normals[p].empty() ? nullptr : held_normals[p].data();
    }
    slabs.push_back(std::make_unique<SlabMesher<T>>(in, o, planes));
  }
  std::uint64_t base = 0, triangles = 0, inward = 0, outward = 0;
  for (auto& s : slabs) {
    s->make(base);
    base += s->vertex_count();
    triangles += s->triangle_count();
    inward += s->inward();
    outward += s->outward();
  }
  Mesh whole;
  for (auto& s : slabs) whole.non_finite_samples += s->non_finite_samples();
  if (triangles == 0) return whole;
  // Every slab's sums first, as processes exchange them: none waits for another's normals.
  std::vector<NormalSums> sums(parts);
  for (int p = 0; p < parts; ++p) sums[p] = slabs[p]->seam_sums();
  NormalSums previous;
  for (int p = 0; p < parts; ++p) {
    if (o.normals == NormalSource::None) break;
    if (slab_planes(d[2], o.outside_is_gas, p, parts).empty()) continue;  // the next slab owns its seam
    slabs[p]->orient(o.normals == NormalSource::Given && inward > outward);
    slabs[p]->fill_unusable_normals(previous);
    previous = sums[p];
  }
  for (auto& s : slabs) {
    Mesh m = s->take();
    whole.vertices.insert(whole.vertices.end(), m.vertices.begin(), m.vertices.end());
    whole.normals.insert(whole.normals.end(), m.normals.begin(), m.normals.end());
    whole.triangles.insert(whole.triangles.end(), m.triangles.begin(), m.triangles.end());
  }
  return whole;
}

template <class T>
void expect_slabs_make_the_mesh(const std::vector<T>& v, std::array<int, 3> d, ExtractOptions o,
                                const std::vector<float>* normals = nullptr) {
  if (normals) o.normals = NormalSource::Given, o.given_normals = normals->data();
  const Mesh want = extract(test::view(v, d), o);
  ASSERT_FALSE(want.empty());
  for (int parts : {1, 2, 3, 4, 7, d[2] + 2, d[2] + 5}) {
    const Mesh got = by_slabs(v, d, o, parts, normals);
    EXPECT_TRUE(same_bits(got.vertices, want.vertices)) << parts << " slabs";
    EXPECT_TRUE(same_bits(got.normals, want.normals)) << parts << " slabs";
    EXPECT_TRUE(same_bits(got.triangles, want.triangles)) << parts << " slabs";
    EXPECT_EQ(got.non_finite_samples, want.non_finite_samples) << parts << " slabs";
  }
}

TEST(Slabs, MakeTheMeshOfASphere) {
  const std::array<int, 3> d{21, 17, 19};
  expect_slabs_make_the_mesh(test::sphere_fill(d, {10.3, 8.1, 9.7}, 6.2), d, {});
}

// Chaotic values: many one-cell features, whose vertices get their triangles' normals, on every seam.
TEST(Slabs, MakeTheMeshOfNoiseWithNormalsFromTriangles) {
  const std::array<int, 3> d{13, 11, 16};
  std::vector<float> v(std::size_t(d[0]) * d[1] * d[2]);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = float(std::sin(0.7 * double(i)) * 0.5 + 0.5);
  v[100] = std::numeric_limits<float>::quiet_NaN();
  v[900] = std::numeric_limits<float>::infinity();
  expect_slabs_make_the_mesh(v, d, {});
  ExtractOptions none;
  none.normals = NormalSource::None;
  expect_slabs_make_the_mesh(v, d, none);
  ExtractOptions open;
  open.outside_is_gas = false;
  expect_slabs_make_the_mesh(v, d, open);
}

// One-cell sheets in z (a vanishing gradient across them) lying on seam planes, values exactly at iso on
// a whole plane, and the solver's normals pointing inward (the majority flips them).
TEST(Slabs, MakeTheMeshOfSheetsAndPlanesAtTheIsoLevelWithGivenNormals) {
  const std::array<int, 3> d{9, 8, 12};
  std::vector<double> v(std::size_t(d[0]) * d[1] * d[2], 0.0);
  std::vector<float> n(3 * v.size(), 0.f);
  auto at = [&](int x, int y, int z) { return (std::size_t(z) * d[1] + y) * d[0] + x; };
  for (int z = 0; z < d[2]; ++z)
    for (int y = 1; y < d[1] - 1; ++y)
      for (int x = 1; x < d[0] - 1; ++x) {
        double f = z < 4 ? 1.0 : z == 4 ? 0.5 : 0.0;   // the iso level exactly on plane 4
        if (z == 7 || z == 9) f = x % 3 ? 1.0 : 0.7;  // sheets one cell thick
        v[at(x, y, z)] = f;
        const double s = std::sin(0.3 * double(at(x, y, z)));
        n[3 * at(x, y, z) + 2] = float(z < 6 ? 1.0 : -0.8 + 0.1 * s);  // mostly inward
        n[3 * at(x, y, z) + 0] = float(0.2 * s);
      }
  expect_slabs_make_the_mesh(v, d, {});
  expect_slabs_make_the_mesh(v, d, {}, &n);
}

TEST(Slabs, AnEmptyVolumeHasNoMeshInAnySplit) {
  const std::array<int, 3> d{5, 4, 6};
  const std::vector<float> v(std::size_t(d[0]) * d[1] * d[2], 0.f);
  for (int parts : {1, 3, 9}) EXPECT_TRUE(by_slabs(v, d, {}, parts).empty()) << parts;
}

TEST(Slabs, RefuseASlabThatDoesNotHoldWhatItReads) {
  const std::array<int, 3> d{4, 4, 10};
  const std::vector<float> v(std::size_t(d[0]) * d[1] * d[2], 0.f);
  SlabInput<float> in;
  in.values = v.data();
  in.dims = d;
  in.held = {2, 5};
  EXPECT_THROW(SlabMesher<float>(in, {}, {3, 6}), std::invalid_argument);  // reads 2..8
  in.held = {2, 8};
  EXPECT_NO_THROW(SlabMesher<float>(in, {}, {3, 6}));
  EXPECT_THROW(SlabMesher<float>(in, {}, {-2, 6}), std::invalid_argument);
}

TEST(Slabs, SplitThePlanesAsTheThreadsDo) {
  for (int nz : {1, 5, 64})
    for (int parts : {1, 2, 3, 70}) {
      int next = -1;
      for (int p = 0; p < parts; ++p) {
        const PlaneRange r = slab_planes(nz, true, p, parts);
        EXPECT_EQ(r.begin, next);
        next = r.end;
      }
      EXPECT_EQ(next, nz + 1);
    }
  EXPECT_EQ(slab_samples({3, 6}, 10, NormalSource::Gradient).begin, 2);
  EXPECT_EQ(slab_samples({3, 6}, 10, NormalSource::Given).begin, 3);
  EXPECT_EQ(slab_samples({3, 6}, 10, NormalSource::Given).end, 8);
  EXPECT_EQ(slab_samples({8, 11}, 10, NormalSource::Given).end, 10);
  EXPECT_TRUE(slab_samples({4, 4}, 10, NormalSource::Gradient).empty());
}

}  // namespace
}  // namespace povstream::mesh
