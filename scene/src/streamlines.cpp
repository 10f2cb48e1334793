#include "povstream/scene/streamlines.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace povstream::scene {
namespace {

using Vec = std::array<double, 3>;

// How close a shortened step comes to the boundary it stops at, in cells. The box is found finely enough
// that snapping the end onto the face moves it by no more than rounding does; walls and stagnation are
// fuzzy by nature (a wall is half a sample wide at worst), so 1e-6 is plenty and saves iterations.
constexpr double kBoxTolerance = 1e-9;
constexpr double kStopTolerance = 1e-6;
// An end this close to a face it failed across is put on the face (the bisection leaves it within
// kBoxTolerance: an RK4 step's end moves by at most the change in its length, its stages being unit).
constexpr double kSnapDistance = 1e-7;
constexpr int kMaxBisections = 200;  // a bound the tolerances reach long before, whatever the step
constexpr int kExtraSteps = 64;

bool is_empty(const VectorGrid& g) {
  return g.n[0] <= 0 || g.n[1] <= 0 || g.n[2] <= 0;
}

void check_grid(const VectorGrid& g) {
  if (!(std::isfinite(g.spacing) && g.spacing > 0))
    throw std::invalid_argument("VectorGrid: spacing must be finite and > 0");
  for (double o : g.origin)
    if (!std::isfinite(o)) throw std::invalid_argument("VectorGrid: origin must be finite");
  const std::size_t samples = is_empty(g) ? 0
                                          : static_cast<std::size_t>(g.n[0]) * static_cast<std::size_t>(g.n[1]) *
                                                static_cast<std::size_t>(g.n[2]);
  if (g.values.size() != 3 * samples)
    throw std::invalid_argument("VectorGrid: values must hold 3 numbers per sample");
}

bool solid_values(const double* v) {
  if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) return true;
  return v[0] == 0 && v[1] == 0 && v[2] == 0;
}

// The grid's coordinate of p along axis a, in samples, clamped to the box (NaN was ruled out before).
double grid_coordinate(const VectorGrid& g, const Vec& p, int a) {
  const double x = (p[a] - g.origin[a]) / g.spacing;
  return std::clamp(x, 0.0, static_cast<double>(g.n[a] - 1));
}

bool finite(const Vec& p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// interpolate() without the checks: g is valid and not empty, p finite.
Vec trilinear(const VectorGrid& g, const Vec& p) {
  int base[3];
  double t[3];
  int last[3];  // 0 along an axis of one sample: its only sample, weight 1
  for (int a = 0; a < 3; ++a) {
    if (g.n[a] == 1) {
      base[a] = 0, t[a] = 0, last[a] = 0;
      continue;
    }
    const double x = grid_coordinate(g, p, a);
    const int i = std::min(static_cast<int>(std::floor(x)), g.n[a] - 2);
    base[a] = i, t[a] = x - i, last[a] = 1;
  }
  Vec u{0, 0, 0};
  for (int dk = 0; dk <= last[2]; ++dk)
    for (int dj = 0; dj <= last[1]; ++dj)
      for (int di = 0; di <= last[0]; ++di) {
        const std::size_t index =
            static_cast<std::size_t>(base[0] + di) +
            static_cast<std::size_t>(g.n[0]) *
                (static_cast<std::size_t>(base[1] + dj) +
                 static_cast<std::size_t>(g.n[1]) * static_cast<std::size_t>(base[2] + dk));
        const double* v = g.values.data() + 3 * index;
        if (solid_values(v)) continue;  // no-slip: a wall's velocity is 0
        // Products of weights in [0, 1]: a sum of such terms cannot overflow where the samples do not.
        const double w = (di ? t[0] : 1 - t[0]) * (dj ? t[1] : 1 - t[1]) * (dk ? t[2] : 1 - t[2]);
        for (int c = 0; c < 3; ++c) u[c] += w * v[c];
      }
  return u;
}

// The field as the integrator sees it at one point: its speed and the unit direction of travel.
struct Probe {
  double speed = 0;
  Vec direction{0, 0, 0};
};

enum class Outcome { Ok, Box, Wall, Stagnation };

struct Attempt {
  Outcome outcome = Outcome::Ok;
  Vec x{0, 0, 0};  // the step's end (also when it left the box: the face it crossed is read from it)
  Probe probe;     // at x, when Ok
};

StreamStop stop_of(Outcome o) {
  switch (o) {
    case Outcome::Box: return StreamStop::Box;
    case Outcome::Wall: return StreamStop::Wall;
    case Outcome::Stagnation: return StreamStop::Stagnation;
    case Outcome::Ok: break;
  }
  return StreamStop::Length;
}

double dot(const Vec& a, const Vec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

Vec along(const Vec& x, double h, const Vec& k) {
  return {x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2]};
}

// One grid, one set of options: everything one direction of one line needs.
class Tracer {
 public:
  Tracer(const VectorGrid& grid, const StreamlineOptions& options) : g_(grid), o_(options) {
    for (int a = 0; a < 3; ++a) {
      flat_[a] = g_.n[a] == 1;
      lo_[a] = g_.origin[a];
      hi_[a] = g_.origin[a] + g_.spacing * (g_.n[a] - 1);
    }
  }

  Streamline line(const Vec& seed) const {
    Streamline line;
    if (!finite(seed) || !in_box(seed) || in_wall(seed)) return line;
    const Probe at_seed = probe(seed, 1);
    std::vector<Vec> back_points, forward_points;
    std::vector<double> back_speeds, forward_speeds;
    const bool stagnant = !moving(at_seed);
    if (o_.direction != StreamDirection::Forward)
      line.backward_stop = stagnant ? StreamStop::Stagnation : trace(seed, -1, back_points, back_speeds);
    if (o_.direction != StreamDirection::Backward)
      line.forward_stop = stagnant ? StreamStop::Stagnation : trace(seed, 1, forward_points, forward_speeds);
    line.points.assign(back_points.rbegin(), back_points.rend());
    line.speed.assign(back_speeds.rbegin(), back_speeds.rend());
    line.seed_index = line.points.size();
    line.points.push_back(seed);
    line.speed.push_back(at_seed.speed);
    line.points.insert(line.points.end(), forward_points.begin(), forward_points.end());
    line.speed.insert(line.speed.end(), forward_speeds.begin(), forward_speeds.end());
    return line;
  }

 private:
  bool in_box(const Vec& p) const {
    for (int a = 0; a < 3; ++a)
      if (flat_[a] ? p[a] != lo_[a] : !(p[a] >= lo_[a] && p[a] <= hi_[a])) return false;
    return true;
  }

  bool in_wall(const Vec& p) const {
    int s[3];
    for (int a = 0; a < 3; ++a)
      s[a] = flat_[a] ? 0 : static_cast<int>(std::floor(grid_coordinate(g_, p, a) + 0.5));
    return g_.solid(s[0], s[1], s[2]);
  }

  bool moving(const Probe& p) const { return p.speed > o_.stop_speed && p.speed > 0; }

  // `sign` -1 integrates against the field.
  Probe probe(const Vec& p, double sign) const {
    Vec u = trilinear(g_, p);
    for (int a = 0; a < 3; ++a)
      if (flat_[a]) u[a] = 0;
    // Scaled by the largest component, so that neither tiny nor huge velocities under- or overflow.
    const double m = std::max({std::abs(u[0]), std::abs(u[1]), std::abs(u[2])});
    Probe r;
    if (m == 0) return r;
    const Vec v{u[0] / m, u[1] / m, u[2] / m};
    const double norm = std::sqrt(dot(v, v));
    r.speed = std::min(m * norm, std::numeric_limits<double>::max());
    for (int c = 0; c < 3; ++c) r.direction[c] = sign * v[c] / norm;
    return r;
  }

  // A stage's point and field; false when it ends the step (the outcome says why).
  bool stage(const Vec& p, double sign, const Vec& k1, Probe& s, Outcome& why) const {
    if (in_wall(p)) {
      why = Outcome::Wall;
      return false;
    }
    s = probe(p, sign);
    if (!moving(s) || dot(s.direction, k1) < 0) {
      why = Outcome::Stagnation;
      return false;
    }
    return true;
  }

  // One RK4 step of length h from x, whose direction k1 is known.
  Attempt attempt(const Vec& x, const Vec& k1, double h, double sign) const {
    Attempt r;
    Probe s2, s3, s4;
    if (!stage(along(x, 0.5 * h, k1), sign, k1, s2, r.outcome) ||
        !stage(along(x, 0.5 * h, s2.direction), sign, k1, s3, r.outcome) ||
        !stage(along(x, h, s3.direction), sign, k1, s4, r.outcome))
      return r;
    const Vec &k2 = s2.direction, &k3 = s3.direction, &k4 = s4.direction;
    for (int c = 0; c < 3; ++c) r.x[c] = x[c] + h / 6 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]);
    if (!in_box(r.x))
      r.outcome = Outcome::Box;
    else
      stage(r.x, sign, k1, r.probe, r.outcome);
    return r;
  }

  // The end of a shortened step put on the face(s) the failed step crossed, when it is that close.
  void snap_to_faces(Vec& x, const Vec& outside) const {
    for (int a = 0; a < 3; ++a) {
      if (flat_[a]) continue;
      if (outside[a] < lo_[a] && x[a] - lo_[a] <= kSnapDistance) x[a] = lo_[a];
      if (outside[a] > hi_[a] && hi_[a] - x[a] <= kSnapDistance) x[a] = hi_[a];
    }
  }

  // One direction from the seed; appends its points (seed excluded) in the order they are reached.
  StreamStop trace(const Vec& seed, double sign, std::vector<Vec>& points, std::vector<double>& speeds) const {
    Vec x = seed;
    Vec k1 = probe(seed, sign).direction;
    const double max_steps = std::ceil(o_.max_length / o_.step) + kExtraSteps;
    double s = 0;  // arc length so far: k * step, never a running sum, so that max_length is met exactly
    for (double k = 1; k <= max_steps; ++k) {
      if (s >= o_.max_length) return StreamStop::Length;
      const double s_next = std::min(o_.max_length, k * o_.step);
      const double h = s_next - s;
      Attempt a = attempt(x, k1, h, sign);
      if (a.outcome == Outcome::Ok) {
        points.push_back(a.x);
        speeds.push_back(a.probe.speed);
        x = a.x, k1 = a.probe.direction, s = s_next;
        continue;
      }
      // The longest step that still succeeds, between 0 (x itself) and the one that failed.
      double ok = 0, failed = h;
      Attempt last_ok, last_failed = a;
      for (int i = 0; i < kMaxBisections; ++i) {
        const double tolerance = last_failed.outcome == Outcome::Box ? kBoxTolerance : kStopTolerance;
        if (failed - ok <= tolerance) break;
        const double mid = 0.5 * (ok + failed);
        Attempt m = attempt(x, k1, mid, sign);
        (m.outcome == Outcome::Ok ? ok : failed) = mid;
        (m.outcome == Outcome::Ok ? last_ok : last_failed) = m;
      }
      if (ok > 0) {
        if (last_failed.outcome == Outcome::Box) {
          snap_to_faces(last_ok.x, last_failed.x);
          last_ok.probe = probe(last_ok.x, sign);
        }
        points.push_back(last_ok.x);
        speeds.push_back(last_ok.probe.speed);
      }
      return stop_of(last_failed.outcome);
    }
    return StreamStop::Length;
  }

  const VectorGrid& g_;
  const StreamlineOptions& o_;
  std::array<bool, 3> flat_{};
  Vec lo_{}, hi_{};
};

void check_options(const StreamlineOptions& o) {
  if (!(std::isfinite(o.step) && o.step > 0))
    throw std::invalid_argument("streamlines: step must be finite and > 0");
  if (!(std::isfinite(o.max_length) && o.max_length >= 0))
    throw std::invalid_argument("streamlines: max_length must be finite and >= 0");
  if (!(std::isfinite(o.stop_speed) && o.stop_speed >= 0))
    throw std::invalid_argument("streamlines: stop_speed must be finite and >= 0");
}

}  // namespace

bool VectorGrid::solid(int i, int j, int k) const {
  const std::size_t index = static_cast<std::size_t>(i) +
                            static_cast<std::size_t>(n[0]) *
                                (static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(k));
  return solid_values(values.data() + 3 * index);
}

const char* stop_name(StreamStop s) {
  switch (s) {
    case StreamStop::Box: return "box";
    case StreamStop::Wall: return "wall";
    case StreamStop::Stagnation: return "stagnation";
    case StreamStop::Length: return "length";
  }
  return "length";
}

std::array<double, 3> interpolate(const VectorGrid& grid, const std::array<double, 3>& p) {
  check_grid(grid);
  if (is_empty(grid) || !finite(p)) return {0, 0, 0};
  return trilinear(grid, p);
}

std::vector<Streamline> integrate_streamlines(const VectorGrid& grid,
                                              const std::vector<std::array<double, 3>>& seeds,
                                              const StreamlineOptions& options, int threads) {
  check_grid(grid);
  check_options(options);
  std::vector<Streamline> lines(seeds.size());
  if (is_empty(grid)) return lines;
  const Tracer tracer(grid, options);
  // Lines are independent and each is computed by the same code whichever thread takes it: the result
  // does not depend on the thread count or on which thread took which line.
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < seeds.size(); i = next++) lines[i] = tracer.line(seeds[i]);
  };
  const std::size_t helpers =
      threads > 1 && seeds.size() > 1 ? std::min(static_cast<std::size_t>(threads), seeds.size()) - 1 : 0;
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(helpers);
  for (std::size_t t = 0; t < helpers; ++t) {
    try {
      pool.emplace_back([&, t] {
        try {
          work();
        } catch (...) {
          errors[t] = std::current_exception();
        }
      });
    } catch (const std::system_error&) {
      break;  // no more threads to be had: the ones running (and this one) take every line
    }
  }
  std::exception_ptr own;
  try {
    work();
  } catch (...) {
    own = std::current_exception();
  }
  for (auto& th : pool) th.join();
  if (own) std::rethrow_exception(own);
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
  return lines;
}

}  // namespace povstream::scene
