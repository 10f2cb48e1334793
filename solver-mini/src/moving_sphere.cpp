#include "povstream/lbm/moving_sphere.hpp"

#include <mpi.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace povstream::lbm {

namespace {

using L = D3Q19;
constexpr double kPi = 3.14159265358979323846;

std::array<double, 3> cross(const double a[3], const double b[3]) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

bool finite3(const std::array<double, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

void MovingSphereParams::validate(const Params& p) const {
  const std::string name = "sphere " + std::to_string(id) + ": ";
  if (!(std::isfinite(radius) && radius >= 1))
    throw std::invalid_argument(name + "radius must be at least 1 cell");
  if (!finite3(position) || !finite3(velocity) || !finite3(angular_velocity) || !finite3(gravity))
    throw std::invalid_argument(name + "position, velocity, angular velocity and gravity must be finite");
  if (motion == Motion::Free && !(std::isfinite(density) && density > 0))
    throw std::invalid_argument(name + "material density must be > 0");
  for (int a = 0; a < 3; ++a) {
    const double n = p.domain[a];
    const char axis = "xyz"[a];
    if (p.periodic[a]) {
      if (2 * radius + 2 > n)
        throw std::invalid_argument(name + "the periodic " + axis + " axis (" + std::to_string(p.domain[a]) +
                                    " cells) needs at least 2 radius + 2 cells");
    } else if (position[a] - radius < 1 || position[a] + radius > n - 1) {
      throw std::invalid_argument(
          name + "must keep one cell from the walls along " + axis +
          " (centre - radius >= 1 and centre + radius <= " + std::to_string(p.domain[a] - 1) + ")");
    }
  }
}

MovingSphere::MovingSphere(Solver& solver, const MovingSphereParams& params)
    : solver_(solver), params_(params) {
  params_.validate(solver.params());
  state_.position = params_.position;
  state_.velocity = params_.velocity;
  state_.angular_velocity = params_.angular_velocity;
  for (int a = 0; a < 3; ++a)
    if (solver.params().periodic[a]) {
      const double n = solver.params().domain[a];
      state_.position[a] -= n * std::floor(state_.position[a] / n);
    }
  cover(true, solver.populations().data());
  solver.add_moving_boundary(this);
}

double MovingSphere::wrapped(int axis, double d) const {
  if (!solver_.params().periodic[axis]) return d;
  const double n = solver_.params().domain[axis];
  return d - n * std::round(d / n);
}

void MovingSphere::near_axis(int axis, double reach, std::vector<Near>& out) const {
  out.clear();
  const BlockGeometry& b = solver_.block();
  const int n = solver_.params().domain[axis];
  const bool periodic = solver_.params().periodic[axis];
  for (int i = 0; i <= b.n[axis] + 1; ++i) {
    const int g = b.to_global(axis, i);
    if (!periodic && (g < 1 || g > n)) continue;  // a wall's ghost layer: never covered
    const double d = wrapped(axis, g - 0.5 - state_.position[axis]);
    if (std::fabs(d) <= reach) out.push_back({i, d});
  }
}

std::array<double, 3> MovingSphere::wall_velocity(const double r[3]) const {
  const auto& w = state_.angular_velocity;
  const auto& u = state_.velocity;
  return {u[0] + w[1] * r[2] - w[2] * r[1], u[1] + w[2] * r[0] - w[0] * r[2],
          u[2] + w[0] * r[1] - w[1] * r[0]};
}

bool MovingSphere::owned() const {
  const BlockGeometry& b = solver_.block();
  for (int a = 0; a < 3; ++a) {
    const double x = state_.position[a];
    const bool last = b.hi[a] == b.global[a] && x == double(b.global[a]);
    if (!((x >= b.lo[a] - 1 && x < b.hi[a]) || last)) return false;
  }
  return true;
}

void MovingSphere::before_sweep(double* f) {
  const BlockGeometry& b = solver_.block();
  const std::ptrdiff_t N = b.cells;
  const double rho0 = solver_.params().initial_density;
  for (double& v : local_) v = 0;
  // A fluid cell with a link into the sphere lies within radius + 1 of the centre along every axis.
  for (int a = 0; a < 3; ++a) near_axis(a, params_.radius + 1, near_[a]);
  std::int64_t links = 0;
  for (const Near& z : near_[2]) {
    if (z.local < 1 || z.local > b.n[2]) continue;
    for (const Near& y : near_[1]) {
      if (y.local < 1 || y.local > b.n[1]) continue;
      for (const Near& x : near_[0]) {
        if (x.local < 1 || x.local > b.n[0]) continue;
        const std::ptrdiff_t c = b.index(x.local, y.local, z.local);
        if (!solver_.static_fluid(c) || solver_.covered(c)) continue;
        for (int q = 1; q < L::Q; ++q) {
          const std::ptrdiff_t s = c - solver_.offset(q);
          if (!solver_.covered(s)) continue;
          const int qb = L::opposite(q);
          const double r[3] = {x.delta - 0.5 * L::cx[q], y.delta - 0.5 * L::cy[q], z.delta - 0.5 * L::cz[q]};
          const auto ub = wall_velocity(r);
          const double cu = L::cx[q] * ub[0] + L::cy[q] * ub[1] + L::cz[q] * ub[2];
          const double in = f[qb * N + c];
          const double out = in + 6.0 * L::w[q] * rho0 * cu;
          f[q * N + s] = out;
          const double F[3] = {-L::cx[q] * (in + out), -L::cy[q] * (in + out), -L::cz[q] * (in + out)};
          const auto T = cross(r, F);
          for (int a = 0; a < 3; ++a) {
            local_[a] += F[a];
            local_[3 + a] += T[a];
          }
          ++links;
        }
      }
    }
  }
  local_[7] = double(links);
}

void MovingSphere::after_sweep(double* dst) {
  const BlockGeometry& b = solver_.block();
  for (int a = 0; a < 6; ++a) {
    local_[a] += exchange_[a];
    exchange_[a] = 0;
  }
  std::int64_t interior = 0;
  for (std::ptrdiff_t c : cells_) {
    const int k = int(c / b.stride[2]), j = int((c % b.stride[2]) / b.stride[1]), i = int(c % b.stride[1]);
    interior += i >= 1 && i <= b.n[0] && j >= 1 && j <= b.n[1] && k >= 1 && k <= b.n[2];
  }
  local_[6] = double(interior);
  // Reduced to rank 0 and broadcast, so that every rank integrates exactly the same numbers.
  double total[8];
  MPI_Comm comm = solver_.comm().comm();
  MPI_Reduce(local_, total, 8, MPI_DOUBLE, MPI_SUM, 0, comm);
  MPI_Bcast(total, 8, MPI_DOUBLE, 0, comm);
  for (int a = 0; a < 3; ++a) {
    state_.force[a] = total[a];
    state_.torque[a] = total[3 + a];
  }
  state_.covered_cells = std::int64_t(std::llround(total[6]));
  state_.links = std::int64_t(std::llround(total[7]));
  move();
  cover(false, dst);
}

void MovingSphere::move() {
  const Params& p = solver_.params();
  auto& U = state_.velocity;
  auto& W = state_.angular_velocity;
  if (params_.motion == MovingSphereParams::Motion::Free) {
    const double R = params_.radius;
    const double V = 4.0 / 3.0 * kPi * R * R * R;
    const double m = params_.density * V, I = 0.4 * m * R * R;
    for (int a = 0; a < 3; ++a) {
      U[a] += (state_.force[a] + (params_.density - p.initial_density) * V * params_.gravity[a]) / m;
      W[a] += state_.torque[a] / I;
    }
  }
  auto& X = state_.position;
  for (int a = 0; a < 3; ++a) {
    if (p.periodic[a]) continue;
    const double next = X[a] + U[a];
    if ((U[a] < 0 && next - params_.radius < 1) || (U[a] > 0 && next + params_.radius > p.domain[a] - 1))
      U[a] = 0;  // no contact model: stop one cell before the wall
  }
  for (int a = 0; a < 3; ++a) {
    X[a] += U[a];
    if (p.periodic[a]) X[a] -= p.domain[a] * std::floor(X[a] / p.domain[a]);
  }
  // q <- dq q, dq the rotation by |W| (one time step) about W.
  const double angle = std::sqrt(W[0] * W[0] + W[1] * W[1] + W[2] * W[2]);
  if (angle > 0) {
    const double s = std::sin(0.5 * angle) / angle, dw = std::cos(0.5 * angle);
    const double dv[3] = {s * W[0], s * W[1], s * W[2]};
    auto& q = state_.rotation;
    const double v[3] = {q[1], q[2], q[3]};
    const auto c = cross(dv, v);
    const double w = dw * q[0] - (dv[0] * v[0] + dv[1] * v[1] + dv[2] * v[2]);
    std::array<double, 4> r{w, dw * v[0] + q[0] * dv[0] + c[0], dw * v[1] + q[0] * dv[1] + c[1],
                            dw * v[2] + q[0] * dv[2] + c[2]};
    const double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    for (double& e : r) e /= norm;
    q = r;
  }
}

// The cells covered at the current position: newly covered cells give their momentum to the sphere,
// uncovered ones are refilled at the wall's equilibrium and take theirs from it; every interior covered
// cell holds the wall's equilibrium. The initial call exchanges no momentum (the fluid in the sphere is
// simply removed).
void MovingSphere::cover(bool initial, double* f) {
  const BlockGeometry& b = solver_.block();
  const Params& p = solver_.params();
  const std::ptrdiff_t N = b.cells;
  const double rho0 = p.initial_density;
  const double R2 = params_.radius * params_.radius;
  for (int a = 0; a < 3; ++a) near_axis(a, params_.radius, near_[a]);

  auto interior = [&](int i, int j, int k) {
    return i >= 1 && i <= b.n[0] && j >= 1 && j <= b.n[1] && k >= 1 && k <= b.n[2];
  };
  auto wrap_global = [&](int axis, int g) {
    const int n = p.domain[axis];
    return g < 1 ? g + n : (g > n ? g - n : g);
  };
  auto set_equilibrium = [&](std::ptrdiff_t c, const double r[3]) {
    const auto ub = wall_velocity(r);
    for (int q = 0; q < L::Q; ++q) f[q * N + c] = Solver::equilibrium(q, rho0, ub[0], ub[1], ub[2]);
    return ub;
  };

  std::vector<std::ptrdiff_t> now;
  for (const Near& z : near_[2])
    for (const Near& y : near_[1])
      for (const Near& x : near_[0]) {
        if (x.delta * x.delta + y.delta * y.delta + z.delta * z.delta > R2) continue;
        const std::ptrdiff_t c = b.index(x.local, y.local, z.local);
        const bool in = interior(x.local, y.local, z.local);
        if (in ? !solver_.static_fluid(c)
               : solver_.is_obstacle(wrap_global(0, b.to_global(0, x.local)),
                                     wrap_global(1, b.to_global(1, y.local)),
                                     wrap_global(2, b.to_global(2, z.local))))
          continue;  // an obstacle box keeps its own (static) boundary
        now.push_back(c);
        const double r[3] = {x.delta, y.delta, z.delta};
        if (in && !initial && !solver_.covered(c)) {
          double j[3] = {0, 0, 0};
          for (int q = 1; q < L::Q; ++q)
            for (int a = 0; a < 3; ++a) j[a] += L::c(q, a) * f[q * N + c];
          const auto t = cross(r, j);
          for (int a = 0; a < 3; ++a) {
            exchange_[a] += j[a];
            exchange_[3 + a] += t[a];
          }
        }
        if (in) set_equilibrium(c, r);
      }
  // Marks the new set, then uncovers what is left of the old one.
  for (std::ptrdiff_t c : cells_) solver_.set_covered(c, false);
  for (std::ptrdiff_t c : now) solver_.set_covered(c, true);
  for (std::ptrdiff_t c : cells_) {
    if (solver_.covered(c)) continue;
    const int k = int(c / b.stride[2]), j = int((c % b.stride[2]) / b.stride[1]), i = int(c % b.stride[1]);
    if (!interior(i, j, k)) continue;
    double r[3];
    const int g[3] = {b.to_global(0, i), b.to_global(1, j), b.to_global(2, k)};
    for (int a = 0; a < 3; ++a) r[a] = wrapped(a, g[a] - 0.5 - state_.position[a]);
    const auto ub = set_equilibrium(c, r);
    const double m[3] = {rho0 * ub[0], rho0 * ub[1], rho0 * ub[2]};
    const auto t = cross(r, m);
    for (int a = 0; a < 3; ++a) {
      exchange_[a] -= m[a];
      exchange_[3 + a] -= t[a];
    }
  }
  cells_.swap(now);
}

}  // namespace povstream::lbm
