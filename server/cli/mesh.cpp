// `povstream mesh`: a raw volume -> the mesh2 the server's FreeSurface stage writes for it.
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "commands.hpp"
#include "povstream/mesh/marching_cubes.hpp"
#include "povstream/mesh/simplify.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3_tool.hpp"

namespace povstream::cli {
namespace fs = std::filesystem;

namespace {

template <typename F>
auto option(const char* name, F&& parse) {
  try {
    return parse();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(name) + ": " + e.what());
  }
}

template <class T>
std::vector<T> read_raw(const std::string& path, std::size_t count) {
  std::vector<T> v(count);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  in.read(reinterpret_cast<char*>(v.data()), std::streamsize(count * sizeof(T)));
  if (in.gcount() != std::streamsize(count * sizeof(T)))
    throw std::runtime_error(path + ": read " + std::to_string(in.gcount()) + " of " +
                             std::to_string(count * sizeof(T)) + " bytes");
#if __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  for (auto& x : v) {
    auto* b = reinterpret_cast<unsigned char*>(&x);
    std::reverse(b, b + sizeof(T));
  }
#endif
  return v;
}

// A file mapped read-only. Meshing the mapping instead of a copy: zeroing and filling a buffer of the
// volume (64 MB for 256^3 float32) was half of `povstream mesh`'s time on a 256^3 sphere.
class Mapped {
 public:
  Mapped(const std::string& path, std::size_t size) : size_(size) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    data_ = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    const int err = errno;
    ::close(fd);
    if (data_ == MAP_FAILED) throw std::runtime_error(path + ": cannot map: " + std::strerror(err));
  }
  Mapped(const Mapped&) = delete;
  Mapped& operator=(const Mapped&) = delete;
  ~Mapped() { ::munmap(data_, size_); }
  const void* data() const { return data_; }

 private:
  void* data_ = nullptr;
  std::size_t size_;
};

template <class T>
mesh::Mesh mesh_file(const std::string& path, const std::array<int, 3>& dims, const mesh::ExtractOptions& o) {
  const std::size_t count = std::size_t(dims[0]) * dims[1] * dims[2];
  mesh::VolumeView<T> v;
  v.dims = dims;
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  const Mapped file(path, count * sizeof(T));  // the caller checked the file's size
  v.values = static_cast<const T*>(file.data());
  return mesh::extract(v, o);
#else
  const auto values = read_raw<T>(path, count);
  v.values = values.data();
  return mesh::extract(v, o);
#endif
}

// The mesh2 text written block by block, atomically: the text of a large mesh (hundreds of MB) is never
// held whole in memory. Returns the bytes written.
std::size_t write_include(const std::string& path, const mesh::Mesh& m, int digits) {
  std::size_t bytes = 0;
  scene::AtomicFile file(path);
  mesh::write_mesh2(m, {}, digits, [&](std::string_view block) {
    file.write(block.data(), block.size());
    bytes += block.size();
  });
  file.commit();
  return bytes;
}

}  // namespace

Command add_mesh(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "mesh", "Mesh a raw volume (marching cubes) into the POV-Ray mesh2 the server writes for it");
  sub->footer(
      "Sample i (from 1) along each axis is cell i, centred at i - 0.5; the mesh2 is in POV-Ray's <x, z, "
      "y>.\n"
      "Inside is value > ISO; NaN and Inf are gas; the volume's outside is gas, so the mesh is closed.\n"
      "A volume with no surface writes an empty file (no mesh2: POV-Ray rejects an empty one).");
  struct Opts {
    int digits = mesh::kDefaultDigits;
    std::string in, out, dims, type = "f32", normals = "gradient";
    double iso = 0.5;
    int threads = 1;
    double simplify = 0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--in", o->in, "raw little-endian volume, x fastest")->required()->check(regular_file());
  sub->add_option("--dims", o->dims, "dimensions X,Y,Z")->required();
  sub->add_option("--type", o->type, "f32 or f64")->capture_default_str();
  sub->add_option("--iso", o->iso, "threshold: inside is value > ISO (finite)")->capture_default_str();
  sub->add_option("--normals", o->normals, "vertex normals: gradient (3x3x3 Sobel) or none")
      ->check(CLI::IsMember({"gradient", "none"}))
      ->capture_default_str();
  sub->add_option("--digits", o->digits,
                  "decimals of vertex coordinates (cell units) and normals: a rounding error of at most "
                  "0.5*10^-DIGITS cell; the default keeps it well below marching cubes' own (about h^2/8R, "
                  "R the surface's radius of curvature in cells)")
      ->check(int_range(1, mesh::kMaxDigits))
      ->capture_default_str();
  sub->add_option("--threads", o->threads, "worker threads (the mesh is the same for any number)")
      ->check(int_range(1, kMaxWorkers))
      ->capture_default_str();
  sub->add_option("--simplify", o->simplify,
                  "simplify (quadric edge collapse) within D cells of the marching-cubes surface, both ways; "
                  "0: off")
      ->capture_default_str();
  sub->add_option("--out", o->out,
                  "mesh2 include file to write (atomically; missing directories are created)")
      ->required()
      ->check(not_empty("name the .inc file"));
  return {sub, [o] {
            const auto dims = option("--dims", [&] { return scene::parse_dims(o->dims); });
            const auto type = option("--type", [&] { return scene::parse_value_type(o->type); });
            if (!std::isfinite(o->iso))
              throw UsageError("--iso: must be finite, got " + std::to_string(o->iso));
            if (fs::is_directory(o->out))
              throw UsageError("--out: " + o->out + " is a directory; name the .inc file");
            const std::size_t width = type == scene::ValueType::Float32 ? 4 : 8;
            const std::uint64_t expect =
                std::uint64_t(dims[0]) * std::uint64_t(dims[1]) * std::uint64_t(dims[2]) * width;
            if (const auto size = fs::file_size(o->in); size != expect)
              throw UsageError("--in: " + o->in + " has " + std::to_string(size) + " bytes; --dims " +
                               o->dims + " of " + o->type + " needs " + std::to_string(expect));
            if (!std::isfinite(o->simplify) || o->simplify < 0)
              throw UsageError("--simplify: must be a distance >= 0 in cells, got " + std::to_string(o->simplify));
            mesh::ExtractOptions opt;
            opt.iso = o->iso;
            opt.normals = o->normals == "none" ? mesh::NormalSource::None : mesh::NormalSource::Gradient;
            opt.threads = o->threads;
            auto m = type == scene::ValueType::Float32 ? mesh_file<float>(o->in, dims, opt)
                                                       : mesh_file<double>(o->in, dims, opt);
            mesh::SimplifyStats simplified;
            if (o->simplify > 0) {
              mesh::SimplifyOptions so;
              so.max_distance = o->simplify;
              m = mesh::simplify(m, so, &simplified);
            }
            const std::size_t bytes = write_include(o->out, m, o->digits);
            if (m.empty())
              std::printf(
                  "%s: no surface (no sample above %g): no mesh2 written; %llu non-finite samples as gas\n",
                  o->out.c_str(), o->iso, static_cast<unsigned long long>(m.non_finite_samples));
            else
              std::printf("%s: %zu vertices, %zu triangles, %zu bytes; %llu non-finite samples as gas\n",
                          o->out.c_str(), m.vertices.size(), m.triangles.size(), bytes,
                          static_cast<unsigned long long>(m.non_finite_samples));
            if (o->simplify > 0 && !m.empty())
              std::printf("%s: simplified within %g cells: %zu of %zu triangles kept\n", o->out.c_str(),
                          o->simplify, simplified.triangles_out, simplified.triangles_in);
            return kExitOk;
          }};
}

}  // namespace povstream::cli
