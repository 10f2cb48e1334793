#pragma once
// The D3Q19 lattice: 19 discrete velocities, their weights and opposites.
//
// Ordering: 0 is the rest population; 1..9 are one half of the moving set and q+9 is the opposite of q
// (c[q+9] = -c[q]), so the pairs of the TRT collision are (q, q+9) for q = 1..9.
//   1 (+1, 0, 0)   2 ( 0,+1, 0)   3 ( 0, 0,+1)            axis directions, weight 1/18
//   4 (+1,+1, 0)   5 (+1,-1, 0)   6 (+1, 0,+1)
//   7 (+1, 0,-1)   8 ( 0,+1,+1)   9 ( 0,+1,-1)            face diagonals,  weight 1/36
// Speed of sound c_s^2 = 1/3.
#include <array>

namespace povstream::lbm {

struct D3Q19 {
  static constexpr int Q = 19;
  static constexpr int half = 9;  // q and q + half are opposite, for q in 1..half
  static constexpr int cx[Q] = {0, 1, 0, 0, 1, 1, 1, 1, 0, 0, -1, 0, 0, -1, -1, -1, -1, 0, 0};
  static constexpr int cy[Q] = {0, 0, 1, 0, 1, -1, 0, 0, 1, 1, 0, -1, 0, -1, 1, 0, 0, -1, -1};
  static constexpr int cz[Q] = {0, 0, 0, 1, 0, 0, 1, -1, 1, -1, 0, 0, -1, 0, 0, -1, 1, -1, 1};
  static constexpr double w0 = 1.0 / 3.0, w1 = 1.0 / 18.0, w2 = 1.0 / 36.0;
  static constexpr double w[Q] = {w0, w1, w1, w1, w2, w2, w2, w2, w2, w2, w1, w1, w1, w2, w2, w2, w2, w2, w2};
  static constexpr double cs2 = 1.0 / 3.0;

  static constexpr int opposite(int q) { return q == 0 ? 0 : (q <= half ? q + half : q - half); }
  static constexpr int c(int q, int axis) { return axis == 0 ? cx[q] : (axis == 1 ? cy[q] : cz[q]); }
};

}  // namespace povstream::lbm
