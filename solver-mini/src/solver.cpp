#include "povstream/lbm/solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace povstream::lbm {

const char* face_name(int face) {
  static const char* names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  return face >= 0 && face < 6 ? names[face] : "?";
}

void Params::validate() const {
  for (int a = 0; a < 3; ++a)
    if (domain[a] < 1) throw std::invalid_argument("domain: every axis needs at least one cell");
  if (!(tau > 0.5)) throw std::invalid_argument("tau must be > 0.5 (viscosity > 0)");
  if (collision == Collision::TRT && !(magic > 0))
    throw std::invalid_argument("magic (TRT Lambda) must be > 0");
  if (!(max_velocity > 0)) throw std::invalid_argument("maxVelocity must be > 0");
  if (!(initial_density > 0)) throw std::invalid_argument("initial density must be > 0");
  for (int f = 0; f < 6; ++f) {
    const bool per = periodic[f / 2];
    if (!per && faces[f].kind == FaceCondition::Kind::Periodic)
      throw std::invalid_argument(std::string("boundary ") + face_name(f) +
                                  " is periodic but the axis is not (set periodic <...>)");
    if (!per && faces[f].kind == FaceCondition::Kind::Outflow && !(faces[f].density > 0))
      throw std::invalid_argument(std::string("boundary ") + face_name(f) + ": outflow density must be > 0");
  }
  for (std::size_t o = 0; o < obstacles.size(); ++o)
    for (int a = 0; a < 3; ++a)
      if (obstacles[o].lo[a] > obstacles[o].hi[a] || obstacles[o].lo[a] < 1 || obstacles[o].hi[a] > domain[a])
        throw std::invalid_argument("obstacle " + std::to_string(o + 1) +
                                    ": min..max must be non-empty and inside the domain (1.." +
                                    std::to_string(domain[a]) + " along axis " + "xyz"[a] + ")");
}

std::string Instability::message() const {
  std::ostringstream s;
  s.precision(6);
  s << "instability at step " << step << " in cell <" << cell[0] << "," << cell[1] << "," << cell[2]
    << ">: " << what;
  return s.str();
}

double Solver::equilibrium(int q, double rho, double ux, double uy, double uz) {
  const double cu = L::cx[q] * ux + L::cy[q] * uy + L::cz[q] * uz;
  const double usq = ux * ux + uy * uy + uz * uz;
  return L::w[q] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
}

Solver::Solver(const Params& params, Comm& comm) : params_(params), comm_(comm) {
  params_.validate();
  for (int a = 0; a < 3; ++a)
    if (comm.block().global[a] != params_.domain[a])
      throw std::invalid_argument("Comm and Params disagree on the domain size");
  for (int a = 0; a < 3; ++a)
    if (comm.periodic()[a] != params_.periodic[a])
      throw std::invalid_argument("Comm and Params disagree on periodic axes");
  for (int f = 0; f < 6; ++f)
    if (params_.periodic[f / 2]) params_.faces[f].kind = FaceCondition::Kind::Periodic;

  omega_plus_ = 1.0 / params_.tau;
  if (params_.collision == Collision::TRT) {
    const double tau_minus = 0.5 + params_.magic / (params_.tau - 0.5);
    omega_minus_ = 1.0 / tau_minus;
  } else {
    omega_minus_ = omega_plus_;
  }

  const BlockGeometry& b = block();
  for (int q = 0; q < L::Q; ++q) offset_[q] = L::cx[q] + b.stride[1] * L::cy[q] + b.stride[2] * L::cz[q];

  const std::size_t N = std::size_t(b.cells);
  src_.resize(N * L::Q);
  rho_.assign(N, 0.0);
  u_.assign(3 * N, 0.0);
  const auto& u0 = params_.initial_velocity;
  for (int q = 0; q < L::Q; ++q) {
    const double feq = equilibrium(q, params_.initial_density, u0[0], u0[1], u0[2]);
    std::fill(src_.begin() + q * N, src_.begin() + (q + 1) * N, feq);
  }
  dst_ = src_;
  build_geometry();
  compute_macroscopic();
}

bool Solver::is_obstacle(int x, int y, int z) const {
  const auto& N = params_.domain;
  if (x < 1 || y < 1 || z < 1 || x > N[0] || y > N[1] || z > N[2]) return false;
  return solid_[(std::size_t(z - 1) * N[1] + (y - 1)) * N[0] + (x - 1)] != 0;
}

void Solver::build_geometry() {
  using K = FaceCondition::Kind;
  const BlockGeometry& b = block();
  const auto& N = params_.domain;

  rules_.clear();
  for (int f = 0; f < 6; ++f)
    rules_.push_back({params_.faces[f].kind, params_.faces[f].velocity, params_.faces[f].density});
  rules_.push_back({K::NoSlip, {0, 0, 0}, 1.0});  // rule 6: obstacle surfaces
  const int obstacle_rule = 6;
  for (int f = 0; f < 6; ++f)
    if (rules_[f].kind == K::Velocity) rules_[f].density = params_.initial_density;

  // The obstacles of the whole domain, once: boxes and spheres rasterized over their bounding boxes, so
  // the geometry costs their volume, not cells x obstacles.
  solid_.assign(std::size_t(N[0]) * N[1] * N[2], 0);
  auto solid = [&](int x, int y, int z) -> std::uint16_t& {
    return solid_[(std::size_t(z - 1) * N[1] + (y - 1)) * N[0] + (x - 1)];
  };
  for (const auto& o : params_.obstacles)
    for (int z = o.lo[2]; z <= o.hi[2]; ++z)
      for (int y = o.lo[1]; y <= o.hi[1]; ++y)
        for (int x = o.lo[0]; x <= o.hi[0]; ++x) solid(x, y, z) = o.flag ? o.flag : NOSLIP;
  for (const auto& sp : params_.spheres) {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max({1, sp.within.lo[a], int(std::floor(sp.center[a] - sp.radius))});
      hi[a] = std::min({N[a], sp.within.hi[a], int(std::ceil(sp.center[a] + sp.radius)) + 1});
    }
    const double r2 = sp.radius * sp.radius;
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const double dx = x - 0.5 - sp.center[0], dy = y - 0.5 - sp.center[1], dz = z - 0.5 - sp.center[2];
          if (dx * dx + dy * dy + dz * dz <= r2) solid(x, y, z) = NOSLIP;
        }
  }
  obstacle_cells_ = 0;
  for (std::uint16_t c : solid_) obstacle_cells_ += c != 0;

  fluid_.assign(std::size_t(b.cells), 0);
  runs_.clear();
  links_.clear();
  auto priority = [](K k) { return k == K::NoSlip ? 0 : (k == K::Velocity ? 1 : 2); };

  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j) {
      std::ptrdiff_t run_begin = -1;
      for (int i = 1; i <= b.n[0] + 1; ++i) {
        const std::ptrdiff_t idx = b.index(i, j, k);
        const bool fluid =
            i <= b.n[0] && !is_obstacle(b.to_global(0, i), b.to_global(1, j), b.to_global(2, k));
        if (fluid) {
          fluid_[idx] = 1;
          if (run_begin < 0) run_begin = idx;
        } else if (run_begin >= 0) {
          runs_.push_back({run_begin, idx});
          run_begin = -1;
        }
        if (!fluid) continue;
        const int g[3] = {b.to_global(0, i), b.to_global(1, j), b.to_global(2, k)};
        for (int q = 1; q < L::Q; ++q) {
          int s[3] = {g[0] - L::cx[q], g[1] - L::cy[q], g[2] - L::cz[q]};
          int rule = -1;
          for (int a = 0; a < 3; ++a) {
            if (s[a] >= 1 && s[a] <= N[a]) continue;
            if (params_.periodic[a]) {
              s[a] = s[a] < 1 ? s[a] + N[a] : s[a] - N[a];
              continue;
            }
            const int face = 2 * a + (s[a] > N[a] ? 1 : 0);
            // An edge of two walls: no-slip wins over velocity, velocity over outflow.
            if (rule < 0 || priority(rules_[face].kind) < priority(rules_[rule].kind)) rule = face;
          }
          if (rule < 0 && is_obstacle(s[0], s[1], s[2])) rule = obstacle_rule;
          if (rule >= 0) links_.push_back({idx, q, rule});
        }
      }
    }

  // The flag field: interior cells fluid or obstacle, ghost cells outside the domain their face's flag.
  auto face_flag = [&](int f) -> std::uint16_t {
    switch (rules_[f].kind) {
      case K::NoSlip:
        return NOSLIP;
      case K::Velocity:
        return VELOCITY;
      case K::Outflow:
        return OUTFLOW;
      default:
        return 0;
    }
  };
  flags_.assign(std::size_t(b.cells), 0);
  for (int k = 0; k <= b.n[2] + 1; ++k)
    for (int j = 0; j <= b.n[1] + 1; ++j)
      for (int i = 0; i <= b.n[0] + 1; ++i) {
        const int g[3] = {b.to_global(0, i), b.to_global(1, j), b.to_global(2, k)};
        std::uint16_t f = 0;
        bool inside = true;
        for (int a = 0; a < 3; ++a)
          if (g[a] < 1 || g[a] > N[a]) {
            inside = false;
            if (!params_.periodic[a]) f |= face_flag(2 * a + (g[a] > N[a] ? 1 : 0));
          }
        if (inside) {
          const std::uint16_t o = solid_[(std::size_t(g[2] - 1) * N[1] + (g[1] - 1)) * N[0] + (g[0] - 1)];
          f = o ? o : FLUID;
        }
        flags_[std::size_t(b.index(i, j, k))] = f;
      }
}

void Solver::apply_boundaries() {
  using K = FaceCondition::Kind;
  const std::ptrdiff_t N = block().cells;
  double* f = src_.data();
  const auto& F = params_.force;
  for (const Link& l : links_) {
    const int q = l.q, qb = L::opposite(q);
    const std::ptrdiff_t x = l.cell, s = l.cell - offset_[q];
    const Rule& r = rules_[l.rule];
    switch (r.kind) {
      case K::NoSlip:
        f[q * N + s] = f[qb * N + x];
        break;
      case K::Velocity: {
        // Moving-wall bounce-back: f_q(x, t+1) = f*_qbar(x, t) + 2 w_q rho_w (c_q . u_w) / c_s^2.
        const double cu = L::cx[q] * r.velocity[0] + L::cy[q] * r.velocity[1] + L::cz[q] * r.velocity[2];
        f[q * N + s] = f[qb * N + x] + 6.0 * L::w[q] * r.density * cu;
        break;
      }
      case K::Outflow: {
        // Anti-bounce-back at fixed density rho_w, with the wall velocity taken from cell x:
        // f_q(x, t+1) = -f*_qbar(x, t) + 2 w_q rho_w (1 + 9/2 (c_q . u_w)^2 - 3/2 u_w^2).
        double rho = 0, jx = 0, jy = 0, jz = 0;
        for (int p = 0; p < L::Q; ++p) {
          const double v = f[p * N + x];
          rho += v;
          jx += L::cx[p] * v;
          jy += L::cy[p] * v;
          jz += L::cz[p] * v;
        }
        const double ux = (jx - 0.5 * F[0]) / rho, uy = (jy - 0.5 * F[1]) / rho, uz = (jz - 0.5 * F[2]) / rho;
        const double cu = L::cx[q] * ux + L::cy[q] * uy + L::cz[q] * uz;
        const double usq = ux * ux + uy * uy + uz * uz;
        f[q * N + s] = -f[qb * N + x] + 2.0 * L::w[q] * r.density * (1.0 + 4.5 * cu * cu - 1.5 * usq);
        break;
      }
      case K::Periodic:
        break;  // never a link
    }
  }
}

template <bool Forced>
void Solver::sweep() {
  const std::ptrdiff_t N = block().cells;
  const double* __restrict s = src_.data();
  double* __restrict d = dst_.data();
  const double wp = omega_plus_, wm = omega_minus_;
  const double Fx = params_.force[0], Fy = params_.force[1], Fz = params_.force[2];
  const double sp = 1.0 - 0.5 * wp, sm = 1.0 - 0.5 * wm;  // Guo prefactors of the two parts
  const double* in[19];
  for (int q = 0; q < 19; ++q) in[q] = s + q * N - offset_[q];
  double* out[19];
  for (int q = 0; q < 19; ++q) out[q] = d + q * N;
  constexpr int cx[10] = {0, 1, 0, 0, 1, 1, 1, 1, 0, 0};
  constexpr int cy[10] = {0, 0, 1, 0, 1, -1, 0, 0, 1, 1};
  constexpr int cz[10] = {0, 0, 0, 1, 0, 0, 1, -1, 1, -1};
  constexpr double w[10] = {1.0 / 3,  1.0 / 18, 1.0 / 18, 1.0 / 18, 1.0 / 36,
                            1.0 / 36, 1.0 / 36, 1.0 / 36, 1.0 / 36, 1.0 / 36};

  for (const Run& run : runs_) {
#pragma GCC ivdep
    for (std::ptrdiff_t i = run.begin; i < run.end; ++i) {
      double f[19];
#pragma GCC unroll 19
      for (int q = 0; q < 19; ++q) f[q] = in[q][i];
      double rho = f[0];
#pragma GCC unroll 18
      for (int q = 1; q < 19; ++q) rho += f[q];
      double dq[10];
#pragma GCC unroll 9
      for (int q = 1; q < 10; ++q) dq[q] = f[q] - f[q + 9];
      const double jx = dq[1] + dq[4] + dq[5] + dq[6] + dq[7];
      const double jy = dq[2] + dq[4] - dq[5] + dq[8] + dq[9];
      const double jz = dq[3] + dq[6] - dq[7] + dq[8] - dq[9];
      const double inv = 1.0 / rho;
      const double ux = Forced ? (jx + 0.5 * Fx) * inv : jx * inv;
      const double uy = Forced ? (jy + 0.5 * Fy) * inv : jy * inv;
      const double uz = Forced ? (jz + 0.5 * Fz) * inv : jz * inv;
      const double usq15 = 1.5 * (ux * ux + uy * uy + uz * uz);
      const double uF = Forced ? ux * Fx + uy * Fy + uz * Fz : 0.0;

      // The moving pairs first; the rest population's equilibrium (and Guo term) is what the pairs
      // leave of rho (of 0): sum f_eq == rho and sum S == 0 then hold up to unbiased round-off. With
      // the rounded weights (1/3 + 6/18 + 12/36 != 1 in floating point) the plain formula would leak
      // a systematic ~1e-16 of the mass per collision.
      double sum_eqp = 0, sum_sp = 0;
#pragma GCC unroll 9
      for (int q = 1; q < 10; ++q) {
        const double cu = cx[q] * ux + cy[q] * uy + cz[q] * uz;
        const double wr = w[q] * rho;
        const double eqp = wr * (1.0 + 4.5 * cu * cu - usq15);
        const double eqm = wr * 3.0 * cu;
        const double fp = 0.5 * (f[q] + f[q + 9]);
        const double fm = 0.5 * (f[q] - f[q + 9]);
        double dp = wp * (fp - eqp);
        double dm = wm * (fm - eqm);
        sum_eqp += eqp;
        if (Forced) {
          const double cF = cx[q] * Fx + cy[q] * Fy + cz[q] * Fz;
          const double spq = w[q] * (9.0 * cu * cF - 3.0 * uF);
          sum_sp += spq;
          dp -= sp * spq;
          dm -= sm * w[q] * 3.0 * cF;
        }
        out[q][i] = f[q] - dp - dm;
        out[q + 9][i] = f[q + 9] - dp + dm;
      }
      double f0 = f[0] - wp * (f[0] - (rho - 2.0 * sum_eqp));
      if (Forced) f0 += sp * (-2.0 * sum_sp);
      out[0][i] = f0;
    }
  }
}

void Solver::set_covered(std::ptrdiff_t cell, bool covered) {
  if (covered_.empty()) {
    if (!covered) return;
    covered_.assign(std::size_t(block().cells), 0);
    static_flags_ = flags_;
  }
  covered_[std::size_t(cell)] = covered ? 1 : 0;
  flags_[std::size_t(cell)] = covered ? std::uint16_t(VELOCITY) : static_flags_[std::size_t(cell)];
}

void Solver::step() {
  comm_.exchange_populations(src_.data());
  apply_boundaries();
  for (MovingBoundary* m : moving_) m->before_sweep(src_.data());
  const auto& F = params_.force;
  if (F[0] != 0 || F[1] != 0 || F[2] != 0)
    sweep<true>();
  else
    sweep<false>();
  for (MovingBoundary* m : moving_) m->after_sweep(dst_.data());
  src_.swap(dst_);
  ++step_;
}

void Solver::compute_macroscopic() {
  const BlockGeometry& b = block();
  const std::ptrdiff_t N = b.cells;
  const double* f = src_.data();
  const auto& F = params_.force;
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const std::ptrdiff_t x = b.index(i, j, k);
        if (!live(x)) {
          rho_[x] = params_.initial_density;
          u_[3 * x] = u_[3 * x + 1] = u_[3 * x + 2] = 0.0;
          continue;
        }
        double rho = 0, jx = 0, jy = 0, jz = 0;
        for (int q = 0; q < L::Q; ++q) {
          const double v = f[q * N + x];
          rho += v;
          jx += L::cx[q] * v;
          jy += L::cy[q] * v;
          jz += L::cz[q] * v;
        }
        // src holds post-collision populations: their momentum is j + F, so u = (j* - F/2) / rho.
        rho_[x] = rho;
        u_[3 * x] = (jx - 0.5 * F[0]) / rho;
        u_[3 * x + 1] = (jy - 0.5 * F[1]) / rho;
        u_[3 * x + 2] = (jz - 0.5 * F[2]) / rho;
      }
}

Diagnostics Solver::diagnostics() const {
  const BlockGeometry& b = block();
  double mass = 0, umax = 0;
  double rmin = std::numeric_limits<double>::infinity(), rmax = -rmin;
  std::int64_t cells = 0;
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const std::ptrdiff_t x = b.index(i, j, k);
        if (!live(x)) continue;
        mass += rho_[x];
        rmin = std::min(rmin, rho_[x]);
        rmax = std::max(rmax, rho_[x]);
        const double* u = &u_[3 * x];
        umax = std::max(umax, std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
        ++cells;
      }
  double sums[2] = {mass, double(cells)};
  comm_.sum_in_place(sums, 2);
  Diagnostics d;
  d.mass = sums[0];
  d.fluid_cells = std::int64_t(sums[1]);
  d.max_speed = comm_.max(umax);
  d.max_density = comm_.max(rmax);
  d.min_density = -comm_.max(-rmin);
  return d;
}

std::optional<Instability> Solver::check() const {
  const BlockGeometry& b = block();
  const auto& G = b.global;
  const std::int64_t none = std::numeric_limits<std::int64_t>::max();
  std::int64_t first = none;
  double found[2] = {0, 0};
  for (int k = 1; k <= b.n[2] && first == none; ++k)
    for (int j = 1; j <= b.n[1] && first == none; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const std::ptrdiff_t x = b.index(i, j, k);
        if (!live(x)) continue;
        const double* u = &u_[3 * x];
        const double speed = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        const double rho = rho_[x];
        if (std::isfinite(rho) && std::isfinite(speed) && speed <= params_.max_velocity) continue;
        first = (b.to_global(0, i) - 1) +
                std::int64_t(G[0]) * ((b.to_global(1, j) - 1) + std::int64_t(G[1]) * (b.to_global(2, k) - 1));
        found[0] = rho;
        found[1] = speed;
        break;
      }
  const std::int64_t worst = comm_.min(first);
  if (worst == none) return std::nullopt;
  if (first != worst) found[0] = found[1] = 0;  // only the owner contributes (NaN survives the sum)
  comm_.sum_in_place(found, 2);
  Instability r;
  r.step = step_;
  r.cell = {int(worst % G[0]) + 1, int((worst / G[0]) % G[1]) + 1,
            int(worst / (std::int64_t(G[0]) * G[1])) + 1};
  r.density = found[0];
  r.speed = found[1];
  char buf[160];
  if (!std::isfinite(r.density))
    std::snprintf(buf, sizeof buf, "rho = %g (not finite)", r.density);
  else if (!std::isfinite(r.speed))
    std::snprintf(buf, sizeof buf, "|u| = %g (not finite), rho = %.6g", r.speed, r.density);
  else
    std::snprintf(buf, sizeof buf, "|u| = %.6g > %g (rho = %.6g)", r.speed, params_.max_velocity, r.density);
  r.what = buf;
  return r;
}

template void Solver::sweep<true>();
template void Solver::sweep<false>();

}  // namespace povstream::lbm
