#pragma once
// lbm-mini's own block of the parameter file:
//
//   lbm {
//     domain <50,50,50>;          // interior cells x, y, z (required)
//     timesteps 3000;             // default 1000; --steps overrides
//     collision trt;              // trt (default) or bgk
//     tau 0.8;                    // relaxation time (TRT: tau+), > 0.5 ...
//     viscosity 0.1;              // ... or the kinematic viscosity, nu = (tau - 1/2)/3 (not both)
//     magic 0.1875;               // TRT Lambda = (tau+ - 1/2)(tau- - 1/2), default 3/16
//     force <0,0,0>;              // body force density (Guo forcing)
//     periodic <0,0,0>;           // per axis, 0 or 1
//     boundary {                  // per non-periodic face; a face not given is noslip
//       xmin noslip;              // half-way bounce-back wall
//       ymin velocity <0,0.01,0>; // bounce-back with momentum correction, wall velocity u
//       ymax outflow;             // anti-bounce-back at fixed density, default 1 (`outflow 1.0;`)
//     }
//     obstacle { min <20,20,15>; max <30,30,35>; }   // cells, 1-based, inclusive; repeatable;
//                                 // `flag MOVING_WALL;` sets the cells' flag (default NOSLIP, 256)
//     porous {                    // a porous medium: random overlapping spheres, reproducible
//       solid 0.4;                //   fraction of the region's cells that become obstacles
//       radius 3..6;              //   sphere radii, uniform in the range (or one value)
//       seed 7;                   //   the random sequence (same seed, same medium)
//       min <1,9,1>; max <X,Y-8,Z>; // the region (default: the whole domain)
//     }
//     checkEvery 100;             // instability check (NaN, |u| > maxVelocity) every N steps
//     progressEvery 100;          // rank 0's progress line every N steps (default checkEvery)
//     maxVelocity 0.3;            // instability threshold of |u|
//     initialDensity 1;           // initial equilibrium density; also rho0 of velocity walls ...
//     initialVelocity <0,0,0>;    // ... and velocity
//     dx 1;                       // physical cell size: only for the povray block's non-`L` values
//     // A free-surface run (the breaking dam): one or more `liquid` boxes switch it on.
//     liquid { min <1,1,1>; max <24,20,36>; }   // initial liquid cells, 1-based, inclusive; repeatable
//     gravity <0,0,-1e-4>;        // acceleration, lattice units (free surface only)
//     gasDensity 1;               // rho_G, the gas pressure rho_G / 3 (default 1)
//     fillThreshold 1e-3;         // kappa: an interface cell fills above (1 + kappa) rho, empties below
//     -kappa rho
//   }
#include <cstdint>
#include <optional>
#include <string>

#include "povstream/config/parameter_file.hpp"
#include "povstream/lbm/free_surface.hpp"
#include "povstream/lbm/solver.hpp"

namespace lbm_mini {

struct RunSettings {
  povstream::lbm::Params params;
  std::int64_t timesteps = 1000;
  int check_every = 100;
  int progress_every = 100;
  double step_time = 0;  // --step-time: every time step lasts at least this long (seconds)
  // Set when the block has `liquid` boxes: the free-surface solver runs instead of Solver (its lattice,
  // collision and limits copied from `params`).
  std::optional<povstream::lbm::FreeSurfaceParams> free_surface;
};

// Throws povstream::config::ConfigError ("file:line:column: message").
RunSettings read_lbm_block(const povstream::config::Block& block);

// The pace of a larger solver (--step-time): sleeps what the step begun at `t0` (MPI_Wtime) has left of
// `step_time`. A step that was stopped (a debugger, SIGSTOP) does not make the next ones shorter.
void pace_step(double t0, double step_time);

// The block syntax above, for --help.
const char* lbm_block_help();

}  // namespace lbm_mini
