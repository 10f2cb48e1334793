#pragma once
// lbm-mini's moving objects: the `inner { }` block of the report's Listing 3, with lbm-mini's motion keys.
//
//   inner {
//     gravity <0,0,-2e-5>;        // acceleration of free spheres, lattice units (default 0)
//     sphere {                    // repeatable
//       id 1;                     // the user's id: object1_position in the scene (0 .. 2^64 - 1, unique)
//       position L <'domainX'/2.0, 'domainY'/2.0, 'domainZ'/2.0>;  // centre (cells; plain values / dx)
//       radius   L 'domainZ'/8.0; // at least 1 cell
//       material {                // Listing 3: its name (informative) and the solid's density, in units
//         material myMaterial;    //   of the fluid's (rho0 = initialDensity = 1 by default)
//         density 10;
//       }
//       povvistype 1;             // its PovVisType (0 or none: the scene's default texture)
//       motion free;              // free (Newton-Euler with the hydrodynamic force, gravity, buoyancy)
//                                 //   or prescribed (default: velocity and angularVelocity held fixed)
//       velocity <0.01,0,0>;      // initial (free) or constant (prescribed), cells per step
//       angularVelocity <0,0,0>;  // radians per step, solver frame
//     }
//   }
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/config/expression.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/lbm/moving_sphere.hpp"
#include "povstream/lbm/solver.hpp"

namespace lbm_mini {

struct SphereSpec {
  povstream::lbm::MovingSphereParams physics;
  int vis_type = 0;
  std::string material;
  povstream::config::SourceLocation where;  // the sphere block
};

// The root's `inner` blocks (none: no spheres). `domain` gives 'domainX' etc. and dx; `solver` is the
// lbm block's result, against which each sphere is checked (it must fit the domain). Throws ConfigError.
std::vector<SphereSpec> read_inner_blocks(const povstream::config::Block& root,
                                          const povstream::config::Domain& domain,
                                          const povstream::lbm::Params& solver);

// The block syntax above, for --help.
const char* inner_block_help();

}  // namespace lbm_mini
