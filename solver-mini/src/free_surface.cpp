#include "povstream/lbm/free_surface.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace povstream::lbm {

void FreeSurfaceParams::validate() const {
  for (int a = 0; a < 3; ++a)
    if (domain[a] < 1) throw std::invalid_argument("domain: every axis needs at least one cell");
  if (!(tau > 0.5)) throw std::invalid_argument("tau must be > 0.5 (viscosity > 0)");
  if (collision == Collision::TRT && !(magic > 0))
    throw std::invalid_argument("magic (TRT Lambda) must be > 0");
  if (!(gas_density > 0)) throw std::invalid_argument("gasDensity must be > 0");
  if (!(initial_density > 0)) throw std::invalid_argument("initialDensity must be > 0");
  if (!(threshold >= 0 && threshold < 0.5)) throw std::invalid_argument("fillThreshold must be in [0, 0.5)");
  if (!(max_velocity > 0)) throw std::invalid_argument("maxVelocity must be > 0");
  for (double g : gravity)
    if (!std::isfinite(g) || std::fabs(g) > 0.01)
      throw std::invalid_argument("gravity: each component finite and at most 0.01 (lattice units)");
  if (liquid.empty()) throw std::invalid_argument("a free-surface run needs at least one liquid box");
  for (std::size_t o = 0; o < liquid.size(); ++o)
    for (int a = 0; a < 3; ++a)
      if (liquid[o].lo[a] > liquid[o].hi[a] || liquid[o].lo[a] < 1 || liquid[o].hi[a] > domain[a])
        throw std::invalid_argument("liquid " + std::to_string(o + 1) +
                                    ": min..max must be non-empty and inside the domain (1.." +
                                    std::to_string(domain[a]) + " along axis " + "xyz"[a] + ")");
}

namespace {

using L = D3Q19;

double feq(int q, double rho, double ux, double uy, double uz) {
  return Solver::equilibrium(q, rho, ux, uy, uz);
}

bool fluid(std::uint8_t t) {
  return t == LIQUID || t == INTERFACE;
}

}  // namespace

FreeSurfaceSolver::FreeSurfaceSolver(const FreeSurfaceParams& params, Comm& comm)
    : params_(params), comm_(comm) {
  params_.validate();
  for (int a = 0; a < 3; ++a) {
    if (comm.block().global[a] != params_.domain[a])
      throw std::invalid_argument("Comm and FreeSurfaceParams disagree on the domain size");
    if (comm.periodic()[a] != params_.periodic[a])
      throw std::invalid_argument("Comm and FreeSurfaceParams disagree on periodic axes");
  }
  omega_plus_ = 1.0 / params_.tau;
  omega_minus_ =
      params_.collision == Collision::TRT ? 1.0 / (0.5 + params_.magic / (params_.tau - 0.5)) : omega_plus_;
  const BlockGeometry& b = block();
  for (int q = 0; q < L::Q; ++q) offset_[q] = L::cx[q] + b.stride[1] * L::cy[q] + b.stride[2] * L::cz[q];
  initialize();
}

void FreeSurfaceSolver::initialize() {
  const BlockGeometry& b = block();
  const auto& N = params_.domain;
  const std::size_t C = std::size_t(b.cells);
  src_.assign(C * L::Q, 0.0);
  dst_.assign(C * L::Q, 0.0);
  rho_.assign(C, params_.gas_density);
  u_.assign(3 * C, 0.0);
  mass_.assign(C, 0.0);
  eps_.assign(C, 0.0);
  share_.assign(C, 0.0);
  levels_.assign(C, 0.0);
  type_.assign(C, GAS);
  status_.assign(C, kStandard);
  cells_.clear();

  // Types from global coordinates (so the ghost layer is right without an exchange): outside the domain
  // along a non-periodic axis is wall; periodic axes wrap.
  auto liquid_at = [&](int x, int y, int z) {
    for (const CellBox3& box : params_.liquid)
      if (box.contains(x, y, z)) return true;
    return false;
  };
  auto type_at = [&](int g[3]) -> std::uint8_t {
    for (int a = 0; a < 3; ++a) {
      if (g[a] >= 1 && g[a] <= N[a]) continue;
      if (!params_.periodic[a]) return WALL;
      g[a] = g[a] < 1 ? g[a] + N[a] : g[a] - N[a];
    }
    return liquid_at(g[0], g[1], g[2]) ? LIQUID : GAS;
  };
  for (int k = 0; k <= b.n[2] + 1; ++k)
    for (int j = 0; j <= b.n[1] + 1; ++j)
      for (int i = 0; i <= b.n[0] + 1; ++i) {
        int g[3] = {b.to_global(0, i), b.to_global(1, j), b.to_global(2, k)};
        type_[std::size_t(b.index(i, j, k))] = type_at(g);
      }
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) cells_.push_back(b.index(i, j, k));

  // The liquid cells with a gas neighbour are the first interface layer, full (eps = 1): the 0.5 level
  // then lies half-way to the gas cell's centre, on the box's face, and the liquid volume is the boxes'.
  std::vector<std::uint8_t> t0 = type_;
  for (std::ptrdiff_t x : cells_) {
    if (t0[x] != LIQUID) continue;
    for (int q = 1; q < L::Q; ++q)
      if (t0[x + offset_[q]] == GAS) {
        type_[x] = INTERFACE;
        break;
      }
  }
  exchange(type_);  // the ghosts' interface cells (periodic wrap and rank borders)
  const double rho0 = params_.initial_density;
  for (std::ptrdiff_t x : cells_) {
    if (!fluid(type_[x])) continue;
    for (int q = 0; q < L::Q; ++q) src_[q * C + x] = feq(q, rho0, 0, 0, 0);
    rho_[x] = rho0;
    mass_[x] = rho0;
    eps_[x] = 1.0;
  }
  exchange(eps_);
  classify();
}

template <class T>
void FreeSurfaceSolver::exchange(std::vector<T>& field, int components) {
  // Axis by axis: axes before `a` over the whole allocation (their ghosts are filled already), axes after
  // over the interior; this fills the edge ghosts the diagonal neighbours need.
  const BlockGeometry& b = block();
  const std::size_t cell_bytes = sizeof(T) * std::size_t(components);
  unsigned char* base = reinterpret_cast<unsigned char*>(field.data());
  const MPI_Comm cart = comm_.comm();
  for (int a = 0; a < 3; ++a) {
    std::array<int, 3> from{}, to{};
    for (int o = 0; o < 3; ++o) {
      from[o] = o < a ? 0 : 1;
      to[o] = o < a ? b.n[o] + 1 : b.n[o];
    }
    std::size_t count = cell_bytes;
    for (int o = 0; o < 3; ++o)
      if (o != a) count *= std::size_t(to[o] - from[o] + 1);
    if (send_.size() < count) send_.resize(count), recv_.resize(count);
    auto walk = [&](int plane, bool pack) {
      std::array<int, 3> lo = from, hi = to;
      lo[a] = hi[a] = plane;
      std::size_t m = 0;
      for (int k = lo[2]; k <= hi[2]; ++k)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int i = lo[0]; i <= hi[0]; ++i) {
            unsigned char* p = base + std::size_t(b.index(i, j, k)) * cell_bytes;
            if (pack)
              std::memcpy(&send_[m], p, cell_bytes);
            else
              std::memcpy(p, &recv_[m], cell_bytes);
            m += cell_bytes;
          }
    };
    for (int dir : {+1, -1}) {
      const int dest = comm_.neighbor(a, dir), source = comm_.neighbor(a, -dir);
      if (dest == MPI_PROC_NULL && source == MPI_PROC_NULL) continue;
      if (dest != MPI_PROC_NULL) walk(dir > 0 ? b.n[a] : 1, true);
      MPI_Sendrecv(send_.data(), int(count), MPI_BYTE, dest, 200 + 2 * a + (dir > 0), recv_.data(),
                   int(count), MPI_BYTE, source, 200 + 2 * a + (dir > 0), cart, MPI_STATUS_IGNORE);
      if (source != MPI_PROC_NULL) walk(dir > 0 ? 0 : b.n[a] + 1, false);
    }
  }
}

void FreeSurfaceSolver::step() {
  comm_.exchange_populations(src_.data());
  sweep();
  src_.swap(dst_);
  convert();
  ++step_;
}

void FreeSurfaceSolver::classify() {
  for (std::ptrdiff_t x : cells_) {
    std::uint8_t st = kStandard;
    if (type_[x] == INTERFACE) {
      bool liquid = false, gas = false;
      for (int q = 1; q < L::Q; ++q) {
        const std::uint8_t t = type_[x + offset_[q]];
        liquid |= t == LIQUID;
        gas |= t == GAS;
      }
      st = !liquid ? kNoLiquid : (!gas ? kNoGas : kStandard);
    }
    status_[x] = st;
  }
  exchange(status_);
}

double FreeSurfaceSolver::level(std::ptrdiff_t x) const {
  return std::clamp(eps_[x], 0.0, 1.0);
}

void FreeSurfaceSolver::sweep() {
  const std::ptrdiff_t N = block().cells;
  const double* s = src_.data();
  double* d = dst_.data();
  const double wp = omega_plus_, wm = omega_minus_;
  const double sp = 1.0 - 0.5 * wp, sm = 1.0 - 0.5 * wm;  // Guo prefactors of the two parts
  const double rhoG = params_.gas_density;
  const auto& g = params_.gravity;
  for (std::ptrdiff_t x : cells_) {
    const std::uint8_t tx = type_[x];
    if (!fluid(tx)) continue;
    const double* ux_old = &u_[3 * x];
    // The interface normal, pointing from the liquid into the gas (central differences of the fill
    // levels; a wall counts as this cell's own level, so the normal has no component into a wall).
    double nrm[3] = {0, 0, 0};
    if (tx == INTERFACE) {
      const double e = level(x);
      for (int a = 0; a < 3; ++a) {
        const std::ptrdiff_t lo = x - offset_[1 + a], hi = x + offset_[1 + a];
        nrm[a] = 0.5 * ((type_[lo] == WALL ? e : level(lo)) - (type_[hi] == WALL ? e : level(hi)));
      }
    }
    double f[19];
    double dm = 0;
    f[0] = s[x];
    for (int q = 1; q < L::Q; ++q) {
      const int qb = L::opposite(q);
      const std::ptrdiff_t n = x - offset_[q];
      const std::uint8_t tn = type_[n];
      const double out = s[qb * N + x];  // what leaves x towards n
      if (tn == WALL) {
        f[q] = out;
        continue;
      }
      if (tn == LIQUID || tn == INTERFACE) {
        const double in = s[q * N + n];
        f[q] = in;
        if (tx == INTERFACE) {
          if (tn == LIQUID) {
            dm += in - out;
          } else {
            // Thuerey (2007), Table 4.1: between interface cells, one without liquid neighbours (NF) only
            // gives and one without gas neighbours (NE) only takes, which drains films and stray cells
            // into the surface. The table is antisymmetric: the neighbour books the opposite amount.
            const std::uint8_t a = status_[x], b = status_[n];
            double ex = in - out;
            if (a != b) {
              if (a == kNoLiquid || b == kNoGas)
                ex = -out;
              else
                ex = in;  // a == kNoGas or b == kNoLiquid
            }
            dm += 0.5 * (eps_[x] + eps_[n]) * ex;
          }
        }
      }
      // From gas, and (Koerner et al.) every population arriving from the gas side of the interface
      // (c_q . n < 0): reconstructed with the gas pressure, without curvature (no surface tension).
      const bool gas_side = tx == INTERFACE && L::cx[q] * nrm[0] + L::cy[q] * nrm[1] + L::cz[q] * nrm[2] < 0;
      if (tn == GAS || gas_side)
        f[q] = feq(q, rhoG, ux_old[0], ux_old[1], ux_old[2]) +
               feq(qb, rhoG, ux_old[0], ux_old[1], ux_old[2]) - out;
    }
    double rho = f[0];
    for (int q = 1; q < L::Q; ++q) rho += f[q];
    double jx = 0, jy = 0, jz = 0;
    for (int q = 1; q < L::Q; ++q) {
      jx += L::cx[q] * f[q];
      jy += L::cy[q] * f[q];
      jz += L::cz[q] * f[q];
    }
    const double Fx = rho * g[0], Fy = rho * g[1], Fz = rho * g[2];
    const double inv = 1.0 / rho;
    const double ux = (jx + 0.5 * Fx) * inv, uy = (jy + 0.5 * Fy) * inv, uz = (jz + 0.5 * Fz) * inv;
    const double usq15 = 1.5 * (ux * ux + uy * uy + uz * uz);
    const double uF = ux * Fx + uy * Fy + uz * Fz;
    double sum_eqp = 0, sum_sp = 0;
    for (int q = 1; q <= L::half; ++q) {
      const double cu = L::cx[q] * ux + L::cy[q] * uy + L::cz[q] * uz;
      const double wr = L::w[q] * rho;
      const double eqp = wr * (1.0 + 4.5 * cu * cu - usq15);
      const double eqm = wr * 3.0 * cu;
      const double fp = 0.5 * (f[q] + f[q + 9]);
      const double fm = 0.5 * (f[q] - f[q + 9]);
      const double cF = L::cx[q] * Fx + L::cy[q] * Fy + L::cz[q] * Fz;
      const double spq = L::w[q] * (9.0 * cu * cF - 3.0 * uF);
      const double dp = wp * (fp - eqp) - sp * spq;
      const double dmn = wm * (fm - eqm) - sm * L::w[q] * 3.0 * cF;
      sum_eqp += eqp;
      sum_sp += spq;
      d[q * N + x] = f[q] - dp - dmn;
      d[(q + 9) * N + x] = f[q + 9] - dp + dmn;
    }
    d[x] = f[0] - wp * (f[0] - (rho - 2.0 * sum_eqp)) + sp * (-2.0 * sum_sp);
    rho_[x] = rho;
    u_[3 * x] = ux;
    u_[3 * x + 1] = uy;
    u_[3 * x + 2] = uz;
    mass_[x] = tx == LIQUID ? rho : mass_[x] + dm;
  }
}

void FreeSurfaceSolver::convert() {
  const std::ptrdiff_t N = block().cells;
  constexpr double kIsolated = 0.1;
  const double kappa = params_.threshold;
  auto any_neighbor = [&](std::ptrdiff_t x, std::uint8_t t) {
    for (int q = 1; q < L::Q; ++q)
      if (type_[x + offset_[q]] == t) return true;
    return false;
  };

  // a. Marks.
  // Besides the thresholds, cells that cannot exchange mass any more convert (Thuerey 2007): an interface
  // cell without gas neighbours fills; one without liquid neighbours and nearly empty empties (its mass
  // goes to its interface neighbours), so films and stray cells drain instead of hanging in the air.
  for (std::ptrdiff_t x : cells_) {
    if (type_[x] != INTERFACE) continue;
    const double m = mass_[x], rho = rho_[x];
    if (m > (1.0 + kappa) * rho || (!any_neighbor(x, GAS) && m >= (1.0 - kIsolated) * rho))
      type_[x] = TO_FILL;
    else if (m < -kappa * rho || (!any_neighbor(x, LIQUID) && m < kIsolated * rho))
      type_[x] = TO_EMPTY;
    else if (!any_neighbor(x, LIQUID) && !any_neighbor(x, INTERFACE) && !any_neighbor(x, TO_FILL) &&
             !any_neighbor(x, TO_EMPTY))
      type_[x] =
          TO_EMPTY;  // a droplet of one cell cannot move on the lattice: removed, its mass counted as lost
  }
  exchange(type_);
  exchange(rho_);
  exchange(u_, 3);

  // b. Gas next to a filled cell becomes interface; an emptied cell next to a filled one stays.
  for (std::ptrdiff_t x : cells_) {
    const std::uint8_t t = type_[x];
    if (t == GAS && any_neighbor(x, TO_FILL)) {
      double rho = 0, u[3] = {0, 0, 0};
      int n = 0;
      for (int q = 1; q < L::Q; ++q) {
        const std::ptrdiff_t y = x + offset_[q];
        const std::uint8_t ty = type_[y];
        if (ty != LIQUID && ty != INTERFACE && ty != TO_FILL && ty != TO_EMPTY) continue;
        rho += rho_[y];
        for (int c = 0; c < 3; ++c) u[c] += u_[3 * y + c];
        ++n;
      }
      rho /= n;
      for (double& c : u) c /= n;
      for (int q = 0; q < L::Q; ++q) src_[q * N + x] = feq(q, rho, u[0], u[1], u[2]);
      rho_[x] = rho;
      for (int c = 0; c < 3; ++c) u_[3 * x + c] = u[c];
      mass_[x] = 0;
      type_[x] = NEW_INTERFACE;
    } else if (t == TO_EMPTY && any_neighbor(x, TO_FILL)) {
      type_[x] = INTERFACE;
    }
  }
  exchange(type_);

  // c. Liquid next to an emptied cell becomes interface.
  for (std::ptrdiff_t x : cells_)
    if (type_[x] == LIQUID && any_neighbor(x, TO_EMPTY)) type_[x] = INTERFACE;
  exchange(type_);

  // d. Excess mass, shared equally among the interface neighbours.
  auto takes_excess = [](std::uint8_t t) { return t == INTERFACE || t == NEW_INTERFACE; };
  for (std::ptrdiff_t x : cells_) {
    const std::uint8_t t = type_[x];
    share_[x] = 0;
    if (t != TO_FILL && t != TO_EMPTY) continue;
    const double excess = t == TO_FILL ? mass_[x] - rho_[x] : mass_[x];
    int n = 0;
    for (int q = 1; q < L::Q; ++q) n += takes_excess(type_[x + offset_[q]]);
    if (n > 0)
      share_[x] = excess / n;
    else
      mass_lost_ += excess;
  }
  exchange(share_);
  for (std::ptrdiff_t x : cells_) {
    if (!takes_excess(type_[x])) continue;
    double add = 0;
    for (int q = 1; q < L::Q; ++q) {
      const std::ptrdiff_t y = x + offset_[q];
      if (type_[y] == TO_FILL || type_[y] == TO_EMPTY) add += share_[y];
    }
    mass_[x] += add;
  }
  for (std::ptrdiff_t x : cells_) {
    switch (type_[x]) {
      case TO_FILL:
        type_[x] = LIQUID;
        break;
      case TO_EMPTY:
        type_[x] = GAS;
        mass_[x] = 0;
        rho_[x] = params_.gas_density;
        u_[3 * x] = u_[3 * x + 1] = u_[3 * x + 2] = 0;
        break;
      case NEW_INTERFACE:
        type_[x] = INTERFACE;
        break;
      default:
        break;
    }
    const std::uint8_t t = type_[x];
    if (t == LIQUID) mass_[x] = rho_[x];
    eps_[x] = t == LIQUID ? 1.0 : (t == INTERFACE ? mass_[x] / rho_[x] : 0.0);
  }
  exchange(type_);
  exchange(eps_);
  classify();
}

const std::vector<double>& FreeSurfaceSolver::fill_levels() {
  for (std::ptrdiff_t x : cells_) levels_[x] = std::clamp(eps_[x], 0.0, 1.0);
  return levels_;
}

std::vector<double> FreeSurfaceSolver::gather_fill_levels() {
  return comm_.gather(fill_levels().data(), 1);
}

std::vector<double> FreeSurfaceSolver::gather_types() const {
  std::vector<double> t(type_.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = type_[i];
  return comm_.gather(t.data(), 1);
}

FreeSurfaceDiagnostics FreeSurfaceSolver::diagnostics() const {
  double sums[5] = {0, 0, 0, 0, mass_lost_};
  double umax = 0, rmin = std::numeric_limits<double>::infinity(), rmax = -rmin;
  for (std::ptrdiff_t x : cells_) {
    const std::uint8_t t = type_[x];
    if (!fluid(t)) continue;
    sums[0] += mass_[x];
    sums[1] += t == LIQUID ? 1.0 : std::clamp(eps_[x], 0.0, 1.0);
    sums[2] += t == LIQUID;
    sums[3] += t == INTERFACE;
    const double* u = &u_[3 * x];
    umax = std::max(umax, std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
    rmin = std::min(rmin, rho_[x]);
    rmax = std::max(rmax, rho_[x]);
  }
  comm_.sum_in_place(sums, 5);
  FreeSurfaceDiagnostics d;
  d.mass = sums[0];
  d.volume = sums[1];
  d.liquid_cells = std::int64_t(sums[2]);
  d.interface_cells = std::int64_t(sums[3]);
  d.mass_lost = sums[4];
  d.max_speed = comm_.max(umax);
  d.max_density = comm_.max(rmax);
  d.min_density = -comm_.max(-rmin);
  return d;
}

std::optional<Instability> FreeSurfaceSolver::check() const {
  const BlockGeometry& b = block();
  const auto& G = b.global;
  const std::int64_t none = std::numeric_limits<std::int64_t>::max();
  std::int64_t first = none;
  double found[2] = {0, 0};
  for (std::ptrdiff_t x : cells_) {
    if (!fluid(type_[x])) continue;
    const double* u = &u_[3 * x];
    const double speed = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    const double rho = rho_[x];
    if (std::isfinite(rho) && rho > 0 && std::isfinite(speed) && speed <= params_.max_velocity &&
        std::isfinite(mass_[x]))
      continue;
    const int i = int(x % b.stride[1]), j = int((x / b.stride[1]) % (b.n[1] + 2)), k = int(x / b.stride[2]);
    first = (b.to_global(0, i) - 1) +
            std::int64_t(G[0]) * ((b.to_global(1, j) - 1) + std::int64_t(G[1]) * (b.to_global(2, k) - 1));
    found[0] = rho;
    found[1] = speed;
    break;  // cells_ is in global order within the block, so the first is this block's smallest index
  }
  const std::int64_t worst = comm_.min(first);
  if (worst == none) return std::nullopt;
  if (first != worst) found[0] = found[1] = 0;
  comm_.sum_in_place(found, 2);
  Instability r;
  r.step = step_;
  r.cell = {int(worst % G[0]) + 1, int((worst / G[0]) % G[1]) + 1,
            int(worst / (std::int64_t(G[0]) * G[1])) + 1};
  r.density = found[0];
  r.speed = found[1];
  char buf[160];
  if (!std::isfinite(r.density) || !(r.density > 0))
    std::snprintf(buf, sizeof buf, "rho = %g (not finite or not positive)", r.density);
  else if (!std::isfinite(r.speed))
    std::snprintf(buf, sizeof buf, "|u| = %g (not finite), rho = %.6g", r.speed, r.density);
  else
    std::snprintf(buf, sizeof buf, "|u| = %.6g > %g (rho = %.6g)", r.speed, params_.max_velocity, r.density);
  r.what = buf;
  return r;
}

template void FreeSurfaceSolver::exchange<double>(std::vector<double>&, int);
template void FreeSurfaceSolver::exchange<std::uint8_t>(std::vector<std::uint8_t>&, int);

}  // namespace povstream::lbm
