#pragma once
// mesa_pd particles as povstream objects (Listing 3: the scene's object<id>_position, tracks, forces).
//
//   pov->addObjects(povstream::walberla::particles(blocks, ps, ss));
//
// Every particle this rank owns travels once per frame: ghosts (copies of another rank's particles) are
// left to their owner, and global particles (the same on every rank, such as the bounding half-spaces) are
// sent by rank 0 alone. Shapes: Sphere -> sphere, Box -> box, HalfSpace -> plane (through the particle's
// position, its normal as mesa_pd has it, in world coordinates). mesa_pd's other shapes (Ellipsoid,
// ConvexPolyhedron, CylindricalBoundary) have no povstream counterpart: they are left out, counted in
// ParticleOptions::skipped.
//
// The id is mesa_pd's UID, every bit of it (a rank > 0 puts its rank into the top bits: ids from 2^53 up).
// Positions and sizes are turned into cells of the forest (divided by dx); rotations, velocities, angular
// velocities and forces are mesa_pd's, the force by default the last one the integrator used (getOldForce:
// velocity Verlet keeps it, while getForce is reset after each step).
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "povstream/walberla.hpp"

#include "core/mpi/MPIManager.h"
#include "mesa_pd/data/Flags.h"
#include "mesa_pd/data/ParticleStorage.h"
#include "mesa_pd/data/ShapeStorage.h"
#include "mesa_pd/data/shape/Box.h"
#include "mesa_pd/data/shape/HalfSpace.h"
#include "mesa_pd/data/shape/Sphere.h"

namespace povstream::walberla {

struct ParticleOptions {
  using Particle = ::walberla::mesa_pd::data::Particle;
  // The force drawn (and its track's largest): by default the integrator's last one.
  std::function<::walberla::mesa_pd::Vec3(const Particle&)> force = [](const Particle& p) { return p.getOldForce(); };
  // The PovVisType id of a particle (0: povstream's default look), e.g. by its mesa_pd type.
  std::function<int(const Particle&)> visType = [](const Particle&) { return 0; };
  // Particles of a shape povstream cannot draw, in the last frame (shared by every copy of the producer).
  std::shared_ptr<std::size_t> skipped = std::make_shared<std::size_t>(0);
};

namespace detail {

// The unit quaternion turning +z into n (|n| = 1): a povstream plane's normal is its body +z axis.
inline void z_to(const ::walberla::mesa_pd::Vec3& n, double q[4]) {
  const double c = double(n[2]);  // cos of the angle between z and n
  if (c < -1.0 + 1e-12) {          // opposite: half a turn about x
    q[0] = 0, q[1] = 1, q[2] = 0, q[3] = 0;
    return;
  }
  // q = (1 + z.n, z x n) normalized
  const double w = 1.0 + c, x = -double(n[1]), y = double(n[0]);
  const double len = std::sqrt(w * w + x * x + y * y);
  q[0] = w / len, q[1] = x / len, q[2] = y / len, q[3] = 0.0;
}

}  // namespace detail

// A producer for Coupling::addObjects: the states of the particles this rank owns.
inline std::function<void(std::vector<povstream_object>&)> particles(
    std::shared_ptr<::walberla::StructuredBlockForest> blocks,
    std::shared_ptr<::walberla::mesa_pd::data::ParticleStorage> ps,
    std::shared_ptr<::walberla::mesa_pd::data::ShapeStorage> ss, ParticleOptions options = {}) {
  namespace md = ::walberla::mesa_pd::data;
  return [blocks = std::move(blocks), ps = std::move(ps), ss = std::move(ss),
          options = std::move(options)](std::vector<povstream_object>& out) {
    const double dx = double(blocks->dx());
    const bool root = ::walberla::mpi::MPIManager::instance()->rank() == 0;
    *options.skipped = 0;
    for (auto p = ps->begin(); p != ps->end(); ++p) {
      if (md::particle_flags::isSet(p->getFlags(), md::particle_flags::GHOST)) continue;
      if (md::particle_flags::isSet(p->getFlags(), md::particle_flags::GLOBAL) && !root) continue;
      const md::BaseShape& shape = *ss->shapes[p->getShapeID()];
      povstream_object o{};
      o.id = std::uint64_t(p->getUid());
      o.vis_type = options.visType(*p);
      const auto q = p->getRotation().getQuaternion();
      for (int i = 0; i < 4; ++i) o.rotation[i] = double(q[std::size_t(i)]);  // waLBerla's order: w, x, y, z
      switch (shape.getShapeType()) {
        case md::Sphere::SHAPE_TYPE:
          o.shape = POVSTREAM_SPHERE;
          o.size[0] = double(static_cast<const md::Sphere&>(shape).getRadius()) / dx;
          break;
        case md::Box::SHAPE_TYPE: {
          o.shape = POVSTREAM_BOX;
          const auto& e = static_cast<const md::Box&>(shape).getEdgeLength();
          for (int i = 0; i < 3; ++i) o.size[i] = double(e[std::size_t(i)]) / dx;
          break;
        }
        case md::HalfSpace::SHAPE_TYPE:
          o.shape = POVSTREAM_PLANE;
          detail::z_to(static_cast<const md::HalfSpace&>(shape).getNormal(), o.rotation);
          break;
        default:
          ++*options.skipped;
          continue;
      }
      const auto pos = p->getPosition(), v = p->getLinearVelocity(), w = p->getAngularVelocity();
      const auto f = options.force(*p);
      for (std::size_t i = 0; i < 3; ++i) {
        o.position[i] = double(pos[i]) / dx;
        o.velocity[i] = double(v[i]) / dx;
        o.angular_velocity[i] = double(w[i]);
        o.force[i] = double(f[i]);
      }
      out.push_back(o);
    }
  };
}

}  // namespace povstream::walberla
