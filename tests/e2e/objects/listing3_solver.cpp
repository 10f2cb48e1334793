// A small MPI program that plays a coupled rigid-body solver for Listing 3: it reads the object block
// (`inner { sphere { id; position; radius; povvistype; } }`) from its parameter file and puts object
// states through the public adaptor API, nine frames, on 2 ranks that split the domain in x.
//   - Listing 3's sphere moves along x through the domain, x = x0 - 20 + 6 f, owned by the rank whose block
//     holds its centre: rank 0, then rank 1. In frame 3 the rank that does not own it also reports it (a
//     shadow copy): the server keeps the lower rank's record.
//   - Its force points along +y, zero in frame 2; its quaternion turns about z and is 0.08 % off unit
//     length (within the tolerance: normalized on the rank).
//   - Object 2 (a box) vanishes in frames 3 and 4 and returns.
//   - Frame 1: rank 0 also puts an object with a NaN position and one with an infinite force, in the same
//     call: both are rejected on the rank and counted, the valid ones travel.
// Writes nothing itself; exits 1 if the adaptor's counts are not what it sent.
//   mpiexec -n 2 listing3_solver FILE.prm
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <povstream/adaptor.hpp>
#include <vector>

#include "povstream/config/expression.hpp"
#include "povstream/config/parameter_file.hpp"

namespace {

struct Sphere {
  std::uint64_t id = 0;
  povstream::config::Vec3 position;
  double radius = 0;
  int vis_type = 0;
};

// The object block of Listing 3: every `sphere` of every `inner` block.
std::vector<Sphere> read_spheres(const std::string& path, const povstream::config::Domain& d) {
  const auto file = povstream::config::ParameterFile::load(path);
  std::vector<Sphere> out;
  for (const auto* inner : file.root().find_blocks("inner"))
    for (const auto* s : inner->find_blocks("sphere")) {
      Sphere sp;
      auto need = [&](const char* key) {
        const auto* k = s->find_key(key);
        if (!k) throw povstream::config::ConfigError(s->where, std::string("sphere without `") + key + "`");
        return k->value;
      };
      sp.id = povstream::config::eval_id(need("id"), d);  // any uint64, exactly
      sp.position = povstream::config::eval_vector(need("position"), d, true);
      sp.radius = povstream::config::eval_number(need("radius"), d, true);
      sp.vis_type = static_cast<int>(povstream::config::eval_integer(need("povvistype"), d));
      out.push_back(sp);
    }
  return out;
}

povstream_object object(std::uint64_t id, int shape, int vis) {
  povstream_object o{};
  o.id = id;
  o.shape = shape;
  o.vis_type = vis;
  o.rotation[0] = 1;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc != 2 || size != 2) {
    if (rank == 0) std::fprintf(stderr, "usage: mpiexec -n 2 listing3_solver FILE.prm\n");
    MPI_Finalize();
    return 2;
  }
  constexpr int N[3] = {64, 32, 16};
  const double border = N[0] / 2.0;  // rank 0 holds x in [0, 32], rank 1 x in [32, 64]
  const auto owner = [&](double x) { return x < border ? 0 : 1; };
  int rc = 0;
  try {
    povstream::config::Domain domain;
    domain.cells = {N[0], N[1], N[2]};
    const auto spheres = read_spheres(argv[1], domain);
    if (spheres.size() != 1) throw std::runtime_error("Listing 3 has one sphere");
    const Sphere& s = spheres[0];

    povstream::AdaptorOptions options;
    options.parameter_file = argv[1];
    options.domain = {N[0], N[1], N[2]};
    auto vis = povstream::Adaptor::open(options, povstream::adaptor::make_mpi_comm(MPI_COMM_WORLD));
    const double forces[9] = {2, 3, 0, 4, 3, 2, 3, 1, 2};
    const double inf = std::numeric_limits<double>::infinity();
    std::size_t rejected_here = 0;
    for (int f = 0; f < 9; ++f) {
      if (!vis->begin_frame(f)) continue;
      std::vector<povstream_object> mine;
      povstream_object o = object(s.id, POVSTREAM_SPHERE, s.vis_type);
      o.size[0] = s.radius;
      o.position[0] = s.position.x - 20 + 6 * f;
      o.position[1] = s.position.y;
      o.position[2] = s.position.z;
      o.velocity[0] = 6;
      o.force[1] = forces[f];
      const double half = 0.1 * f, scale = 1.0008;
      o.rotation[0] = scale * std::cos(half);
      o.rotation[3] = scale * std::sin(half);
      if (owner(o.position[0]) == rank || (f == 3 && rank == 1)) mine.push_back(o);
      if (rank == 0 && (f < 3 || f > 4)) {
        povstream_object b = object(2, POVSTREAM_BOX, 2);
        b.size[0] = 4, b.size[1] = 3, b.size[2] = 2;
        b.position[0] = 16, b.position[1] = 26, b.position[2] = 8;
        mine.push_back(b);
      }
      if (rank == 0 && f == 1) {
        povstream_object bad = object(3, POVSTREAM_SPHERE, 1);
        bad.size[0] = 1;
        bad.position[0] = std::nan(""), bad.position[1] = 4, bad.position[2] = 4;
        mine.push_back(bad);
        bad.id = 4;
        bad.position[0] = 4;
        bad.force[2] = inf;
        mine.push_back(bad);
      }
      const std::size_t rejected = vis->put_objects(mine.data(), mine.size());
      if (rejected)
        std::fprintf(stderr, "listing3_solver rank %d frame %d: %s\n", rank, f,
                     vis->last_objects_error().c_str());
      rejected_here += rejected;
      vis->end_frame();
    }
    vis->close();
    const auto st = vis->stats();
    const std::size_t want = rank == 0 ? 2 : 0;
    if (st.frames_delivered != 9 || st.objects_rejected != want || rejected_here != want) {
      std::fprintf(stderr,
                   "listing3_solver rank %d: %llu frames delivered, %llu objects rejected (want 9, %zu)\n",
                   rank, static_cast<unsigned long long>(st.frames_delivered),
                   static_cast<unsigned long long>(st.objects_rejected), want);
      rc = 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "listing3_solver rank %d: %s\n", rank, e.what());
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}
