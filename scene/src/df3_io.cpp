// df3 files: header, atomic write, validated read.
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3.hpp"

namespace povstream::scene {

namespace {

std::string dims_text(const std::array<int, 3>& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

std::uint64_t voxel_count(const std::array<int, 3>& d) {
  return std::uint64_t(d[0]) * std::uint64_t(d[1]) * std::uint64_t(d[2]);
}

}  // namespace

std::uint32_t Df3::at(int x, int y, int z) const {
  if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2])
    throw std::out_of_range("df3 voxel (" + std::to_string(x) + "," + std::to_string(y) + "," +
                            std::to_string(z) + ") outside " + dims_text(dims));
  const std::size_t i =
      (std::size_t(z) * std::size_t(dims[1]) + std::size_t(y)) * std::size_t(dims[0]) + std::size_t(x);
  const std::uint8_t* p = voxels.data() + i * std::size_t(precision);
  std::uint32_t v = 0;
  for (int b = 0; b < precision; ++b) v = (v << 8) | p[b];
  return v;
}

std::array<std::uint8_t, 6> df3_header(const std::array<int, 3>& dims) {
  std::array<std::uint8_t, 6> h{};
  for (int i = 0; i < 3; ++i) {
    if (dims[i] < 1 || dims[i] > 65535)
      throw std::invalid_argument("df3 dimensions must be 1..65535, not " + dims_text(dims));
    h[2 * i] = static_cast<std::uint8_t>(dims[i] >> 8);
    h[2 * i + 1] = static_cast<std::uint8_t>(dims[i] & 0xFF);
  }
  return h;
}

void write_df3(const std::string& path, const std::array<int, 3>& dims, int precision,
               const std::uint8_t* voxels) {
  if (precision != 1 && precision != 2 && precision != 4)
    throw std::invalid_argument("df3 precision must be 1, 2 or 4 bytes, not " + std::to_string(precision) +
                                " (" + path + ")");
  const auto header = df3_header(dims);
  AtomicFile f(path);
  f.write(header.data(), header.size());
  f.write(voxels, voxel_count(dims) * std::uint64_t(precision));
  f.commit();
}

Df3 read_df3(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("cannot open df3 file " + path);
  const std::streamoff size = in.tellg();
  in.seekg(0);
  if (size < 6)
    throw std::runtime_error("df3 file " + path + " is truncated: " + std::to_string(size) +
                             " bytes, shorter than the 6-byte header");
  std::uint8_t h[6];
  in.read(reinterpret_cast<char*>(h), 6);
  Df3 d;
  for (int i = 0; i < 3; ++i) d.dims[i] = (int(h[2 * i]) << 8) | int(h[2 * i + 1]);
  const std::uint64_t n = voxel_count(d.dims);
  if (n == 0)
    throw std::runtime_error("df3 file " + path + " has a zero dimension in its header (" +
                             dims_text(d.dims) + ")");
  const std::uint64_t body = std::uint64_t(size) - 6;
  if (body == n)
    d.precision = 1;
  else if (body == 2 * n)
    d.precision = 2;
  else if (body == 4 * n)
    d.precision = 4;
  else
    throw std::runtime_error("df3 file " + path + " is inconsistent: header " + dims_text(d.dims) +
                             " needs " + std::to_string(n) + ", " + std::to_string(2 * n) + " or " +
                             std::to_string(4 * n) + " voxel bytes (1, 2 or 4 per voxel), the file has " +
                             std::to_string(body) + (body < 4 * n ? " (truncated?)" : " (trailing data?)"));
  d.voxels.resize(body);
  in.read(reinterpret_cast<char*>(d.voxels.data()), std::streamsize(body));
  if (!in) throw std::runtime_error("cannot read df3 file " + path);
  return d;
}

}  // namespace povstream::scene
