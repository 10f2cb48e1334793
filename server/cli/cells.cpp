// povstream cells: a raw voxel file (a flag field, a segmented micro-CT scan) to a POV-Ray include of
// boxes, with the server's CellField builder, in the server's world coordinates.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <vector>

#include "commands.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/cellfield.hpp"
#include "povstream/scene/df3_tool.hpp"

namespace povstream::cli {

namespace {

// A usage error: the command line itself is wrong (exit code 2).
struct Usage : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

std::vector<std::uint32_t> parse_flags(const std::string& text, std::uint64_t max) {
  std::vector<std::uint32_t> v;
  std::size_t i = 0;
  while (i <= text.size()) {
    const std::size_t j = std::min(text.find(',', i), text.size());
    const std::string item = text.substr(i, j - i);
    char* end = nullptr;
    errno = 0;
    const unsigned long long x = std::strtoull(item.c_str(), &end, 0);
    if (item.empty() || *end != '\0' || errno != 0 || item[0] == '-' || x > max)
      throw Usage("--flag: '" + item + "' is not a value 0.." + std::to_string(max) + " in '" + text + "'");
    v.push_back(static_cast<std::uint32_t>(x));
    i = j + 1;
  }
  return v;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A cell is selected when its value is one of `flags` (bits: when it has every bit of one of them set, the
// server's rule for waLBerla's bit flags).
template <class T>
void select(const std::string& raw, const std::vector<std::uint32_t>& flags, bool bits, std::uint8_t* mask) {
  const std::size_t n = raw.size() / sizeof(T);
  const unsigned char* p = reinterpret_cast<const unsigned char*>(raw.data());
  for (std::size_t c = 0; c < n; ++c) {
    std::uint32_t v = 0;
    for (std::size_t b = 0; b < sizeof(T); ++b) v |= std::uint32_t(p[c * sizeof(T) + b]) << (8 * b);
    std::uint8_t s = 0;
    for (const auto f : flags) s |= bits ? (v & f) == f : v == f;
    mask[c] = s;
  }
}

int run_cells(const std::string& in, const std::string& dims_text, const std::string& type,
              const std::string& flag_text, const std::string& out, const std::string& merge, bool wireframe,
              bool bits) {
  std::array<int, 3> dims;
  std::size_t vsize;
  std::vector<std::uint32_t> flags;
  try {
    dims = scene::parse_dims(dims_text);
    if (type == "u8")
      vsize = 1;
    else if (type == "u16")
      vsize = 2;
    else if (type == "u32")
      vsize = 4;
    else
      throw Usage("--type must be u8, u16 or u32, not '" + type + "'");
    flags = parse_flags(flag_text, vsize == 4 ? 0xffffffffull : (1ull << (8 * vsize)) - 1);
  } catch (const std::invalid_argument& e) {
    std::cerr << "povstream cells: error: " << e.what() << "\n";
    return 2;
  }

  // A file of another size than --dims and --type say is a usage error (nothing was done), as for df3 and
  // mesh; checked before reading it all.
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  if (const auto size = std::filesystem::file_size(in); size != n * vsize)
    throw UsageError("--in: " + in + " has " + std::to_string(size) + " bytes; --dims " + dims_text + " of " +
                     type + " needs " + std::to_string(n * vsize));
  const auto t_read = std::chrono::steady_clock::now();
  const std::string raw = scene::read_file(in);
  const double read_s = seconds_since(t_read);

  // The reference the builder is measured against: one copy of the raw flag field.
  std::vector<char> copy(raw.size());
  const auto t_copy = std::chrono::steady_clock::now();
  std::memcpy(copy.data(), raw.data(), raw.size());
  const double copy_s = seconds_since(t_copy);
  copy = {};

  config::PovrayConfig cfg;
  config::CellFieldSpec cf;
  cf.box.lo = {1, 1, 1};
  cf.box.hi = dims;
  cf.merge = merge == "on";
  config::CellFlagSpec f;
  f.value = flags[0];
  f.wireframe = wireframe;
  cf.flags.push_back(f);

  const auto t_build = std::chrono::steady_clock::now();
  std::vector<std::uint8_t> mask(n);
  if (vsize == 1)
    select<std::uint8_t>(raw, flags, bits, mask.data());
  else if (vsize == 2)
    select<std::uint16_t>(raw, flags, bits, mask.data());
  else
    select<std::uint32_t>(raw, flags, bits, mask.data());
  const scene::CellGeometry g =
      scene::build_cell_geometry(mask.data(), cf.box, scene::cell_build_options(cfg, cf, 0));
  std::string text = "// povstream cells --in " + in + " --dims " + dims_text + " --type " + type +
                     " --flag " + flag_text + " --merge " + merge + (wireframe ? " --wireframe" : "") +
                     (bits ? " --bits" : "") + "\n";
  text +=
      "// Cells in the server's world coordinates: cell i covers [i-1, i]; waLBerla <x,y,z> is POV-Ray "
      "<x,z,y>.\n";
  text += scene::cellfield_declarations(cfg, cf);
  text += scene::cellfield_frame_inc(cf, 0, g, mask.data(), cf.box);
  const double build_s = seconds_since(t_build);

  scene::write_file_atomic(out, text.data(), text.size());
  const std::size_t edges = wireframe ? scene::cell_edges(mask.data(), cf.box).size() : 0;
  std::printf("%s: %zu objects (%zu boxes%s) for %zu of %zu cells, %zu enclosed cells left out; %zu bytes\n",
              out.c_str(), g.boxes.size() + edges, g.boxes.size(),
              wireframe ? (", " + std::to_string(edges) + " wireframe cylinders").c_str() : "", g.cells, n,
              g.hidden, text.size());
  std::printf(
      "time: build %.3f s (selection, boxes and SDL text), read %.3f s, memcpy of the raw field %.4f s\n",
      build_s, read_s, copy_s);
  return 0;
}

}  // namespace

Command add_cells(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "cells",
      "Turn a raw voxel file (flags or labels, x fastest, little-endian) into a POV-Ray include of the cells "
      "that carry given values, merged into few boxes as the server's CellFields are");
  struct Opts {
    std::string in, out, dims, type = "u8", flags, merge = "on";
    bool wireframe = false, bits = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--in", o->in, "raw voxel file, x fastest, little-endian")
      ->required()
      ->check(regular_file());
  sub->add_option("--dims", o->dims, "dimensions X,Y,Z")->required();
  sub->add_option("--type", o->type, "u8, u16 or u32")->capture_default_str();
  sub->add_option("--flag", o->flags, "V[,V...]: the cells whose value is one of these (see --bits)")
      ->required();
  sub->add_option("--out", o->out, "include file to write (atomically)")->required();
  sub->add_option("--merge", o->merge, "on: merge cells into large boxes; off: one box per cell")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  sub->add_flag("--wireframe", o->wireframe, "also draw every selected cell's edges");
  sub->add_flag("--bits", o->bits,
                "select the cells that have every bit of a V set (bit flags, as the server's CellFields), "
                "not the cells whose value is V");
  return {sub, [o] {
            return run_cells(o->in, o->dims, o->type, o->flags, o->out, o->merge, o->wireframe, o->bits);
          }};
}

}  // namespace povstream::cli
