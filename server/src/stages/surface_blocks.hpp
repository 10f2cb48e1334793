#pragma once
// A rank's Surface block (its parts: proto SurfacePart) and what the FreeSurface stage does with one:
// check the parts against each other and the domain, decode the masks, and put the block's fill levels
// and normals into a dense box. One process puts every block into the whole domain's volume
// (surface_stage.cpp); K processes each put their blocks into the blocks' own boxes and cut those into the
// slabs of the processes that read them (surface_slabs.cpp).
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "povstream/server/run.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server::stages::surface {

// One rank's block: its parts (nullptr: not sent).
struct Block {
  int rank = 0, patch = 0;
  const Payload* part[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};
  const config::CellBox& box() const;  // the liquid mask's (a usable block's parts all have it)
};
using Blocks = std::map<std::pair<int, int>, Block>;  // by (rank, patch): the same order whatever came first

std::string block_name(const Block& b);  // "rank R surface block P"

// The frame's Surface payloads as blocks; a part sent twice or unknown is described in `problems`.
Blocks group_blocks(const CompleteFrame& frame, std::vector<std::string>& problems);

// Whether the first block with values (in rank order) has float64 ones; none without such a block.
std::optional<bool> first_values_f64(const Blocks& blocks);

// Checks a block's parts against each other and the domain; "" or why it cannot be used.
std::string check(const RunConfig& run, const Block& b, bool want_f64);

struct Masks {
  std::vector<std::uint8_t> liquid, band, marked;  // marked: the normals' band
};
// Decodes a usable block's masks and checks its records against them: "" or the problem that skips it.
std::string decode_block(const Block& b, bool with_normals, Masks& masks);

// A dense box of cells, x fastest: `dims` cells from the 1-based cell `origin`.
struct Dense {
  std::array<int, 3> origin{1, 1, 1};
  std::array<int, 3> dims{0, 0, 0};
};

// A band cell gets its value, any other cell 1 (liquid) or 0 (gas) from the liquid mask.
template <class T>
void place(const Block& b, const Masks& masks, const Dense& to, T* out);
extern template void place<float>(const Block&, const Masks&, const Dense&, float*);
extern template void place<double>(const Block&, const Masks&, const Dense&, double*);

// The marked cells' normals; the others are left as they are. Returns how many were not finite: they are
// written as (0, 0, 0), which the mesher treats as no normal (the vertex gets its triangles' average).
std::uint64_t place_normals(const Block& b, const Masks& masks, const Dense& to, float* out);

// The problems that are the whole frame's (with K processes: reported once, by process 0).
std::string ignored_problem(std::uint64_t payloads);  // a frame's payloads without a freesurface block
extern const char* const kNoFillLevels;
std::string coverage_problem(std::uint64_t covered, std::uint64_t cells);
void count_problems(std::uint64_t non_finite_samples, std::uint64_t non_finite_normals,
                    std::vector<std::string>& problems);

}  // namespace povstream::server::stages::surface
