// Table 3: df3 quantization, speed against error.
//
// For each input and precision p = 1, 2, 4 bytes: the Quantizer (scene/df3.hpp, what the server and
// `povstream df3` run) turns n values into n*p big-endian bytes; in the same loop, in shuffled order, a
// memcpy copies the n input values into a preallocated buffer. Rates count input values and input bytes.
// The error is measured once per case (untimed): the largest |decode(code) - v| over the values inside the
// range, against the bound (hi - lo) / (2 (2^(8p) - 1)) that df3.hpp promises.
// Inputs:
//   uniform_f32/f64   256^3 values uniform over [lo, hi] = [-1, 3], 1% replaced by values up to 10% of the
//                     range outside it (clamped, counted)
//   smooth_f64        256^3 of 0.5 + 0.5 sin(2 pi x/L) cos(2 pi y/L) sin(2 pi z/L + 1), range 0..1
//   fuel_f32          the real CFD volume fuel-64.txt (64^3 ints 0..255) as float32, range 0..255, when
//                     the file is there (POVSTREAM_FUEL64, default ../shared/data/fuel-64.txt: optional)
//   fuel_generated_f32  otherwise, a generated volume like it: a turbulent jet of integers 0..255 along x
//                     through a 64^3 box, zero outside it (about 6 % of the voxels are not)
// A second benchmark, RowsInVolume, measures how a 64^3 patch of rows is quantized into a wider stitched
// volume: row by row through run() (what server/src/frame_writer.cpp's quantize_into does) against run_box().
#include <cstring>
#include <memory>
#include <stdexcept>

#include "bench_common.hpp"
#include "povstream/scene/df3.hpp"

namespace pb = povstream::bench;
using povstream::scene::Quantizer;
using povstream::scene::ValueType;

namespace {

struct Input {
  Input(std::string name_, ValueType type_, double lo_, double hi_)
      : name(std::move(name_)), type(type_), lo(lo_), hi(hi_) {}
  std::string name;
  ValueType type;
  double lo, hi;
  std::size_t n = 0;
  std::vector<std::uint8_t> bytes;  // n values of `type`
  double value(std::size_t i) const {
    if (type == ValueType::Float32) {
      float f;
      std::memcpy(&f, bytes.data() + 4 * i, 4);
      return f;
    }
    double d;
    std::memcpy(&d, bytes.data() + 8 * i, 8);
    return d;
  }
};

template <class T>
std::vector<std::uint8_t> to_bytes(const std::vector<T>& v) {
  std::vector<std::uint8_t> b(v.size() * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

constexpr std::size_t kL = 256;

template <class T>
Input uniform(const char* name, ValueType type) {
  Input in(name, type, -1.0, 3.0);
  in.n = kL * kL * kL;
  std::vector<T> v(in.n);
  pb::Rng rng(7);
  const double w = in.hi - in.lo;
  for (auto& x : v) {
    const double u = rng.uniform();
    if (u < 0.005)
      x = static_cast<T>(in.lo - 0.1 * w * rng.uniform());
    else if (u < 0.01)
      x = static_cast<T>(in.hi + 0.1 * w * rng.uniform());
    else
      x = static_cast<T>(rng.uniform(in.lo, in.hi));
  }
  in.bytes = to_bytes(v);
  return in;
}

Input smooth() {
  Input in("smooth_f64", ValueType::Float64, 0.0, 1.0);
  in.n = kL * kL * kL;
  std::vector<double> sx(kL), cy(kL), sz(kL), v(in.n);
  const double k = 2 * M_PI / kL;
  for (std::size_t i = 0; i < kL; ++i)
    sx[i] = std::sin(k * i), cy[i] = std::cos(k * i), sz[i] = std::sin(k * i + 1);
  for (std::size_t z = 0; z < kL; ++z)
    for (std::size_t y = 0; y < kL; ++y)
      for (std::size_t x = 0; x < kL; ++x) v[(z * kL + y) * kL + x] = 0.5 + 0.5 * sx[x] * cy[y] * sz[z];
  in.bytes = to_bytes(v);
  return in;
}

// The fuel volume: the file named by POVSTREAM_FUEL64 (which must then exist; `generated` asks for the
// generated volume), else the default file if it exists, else none (the generated volume is used instead).
bool generated_fuel_requested() {
  const char* env = std::getenv("POVSTREAM_FUEL64");
  return env && std::string(env) == "generated";
}
std::string fuel_path() {
  const char* env = std::getenv("POVSTREAM_FUEL64");
  if (generated_fuel_requested()) return "";
  if (env && *env) return env;
  std::error_code ec;
  return std::filesystem::is_regular_file(POVSTREAM_FUEL64, ec) ? POVSTREAM_FUEL64 : "";
}

// fuel-64.txt: first line "X Y Z", then X*Y*Z integers 0..255, x fastest.
Input fuel(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path + " (POVSTREAM_FUEL64)");
  std::size_t dx = 0, dy = 0, dz = 0;
  f >> dx >> dy >> dz;
  Input in("fuel_f32", ValueType::Float32, 0.0, 255.0);
  in.n = dx * dy * dz;
  std::vector<float> v(in.n);
  for (auto& x : v) {
    int i;
    if (!(f >> i)) throw std::runtime_error(path + ": fewer values than " + std::to_string(in.n));
    x = static_cast<float>(i);
  }
  in.bytes = to_bytes(v);
  return in;
}

// Smooth value noise in [0, 1): hashed lattice values, interpolated with smoothstep weights.
double lattice(std::int64_t i, std::int64_t j, std::int64_t k) {
  pb::Rng r(static_cast<std::uint64_t>(i * 73856093) ^ static_cast<std::uint64_t>(j * 19349663) ^
            static_cast<std::uint64_t>(k * 83492791));
  return r.uniform();
}
double value_noise(double x, double y, double z) {
  const double fi = std::floor(x), fj = std::floor(y), fk = std::floor(z);
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double w[3] = {smooth(x - fi), smooth(y - fj), smooth(z - fk)};
  const auto i = static_cast<std::int64_t>(fi), j = static_cast<std::int64_t>(fj),
             k = static_cast<std::int64_t>(fk);
  double sum = 0;
  for (int c = 0; c < 8; ++c) {
    const int a = c & 1, b = (c >> 1) & 1, d = c >> 2;
    sum +=
        (a ? w[0] : 1 - w[0]) * (b ? w[1] : 1 - w[1]) * (d ? w[2] : 1 - w[2]) * lattice(i + a, j + b, k + d);
  }
  return sum;
}

// The stand-in for fuel-64.txt: the same shape and kind of values (64^3 integers 0..255, x fastest, mostly
// zero) from a jet along x that wanders, widens downstream and is modulated by three octaves of noise.
// What matters for the quantizer is the value type, the count and the range; the jet makes the codes of
// every precision vary as a real volume's do.
std::vector<int> generated_fuel_values() {
  constexpr int kN = 64;
  std::vector<int> v(std::size_t(kN) * kN * kN);
  std::size_t idx = 0;
  for (int z = 0; z < kN; ++z)
    for (int y = 0; y < kN; ++y)
      for (int x = 0; x < kN; ++x, ++idx) {
        const double t = 0.5 * value_noise(x / 8.0, y / 8.0, z / 8.0) +
                         0.3 * value_noise(x / 4.0 + 17, y / 4.0, z / 4.0) +
                         0.2 * value_noise(x / 2.0, y / 2.0 + 31, z / 2.0);
        const double cy = 31.5 + 4 * std::sin(x / 9.0), cz = 31.5 + 3 * std::cos(x / 11.0);
        const double radius = (6 + 7 * x / 63.0) * (0.6 + 0.8 * t);
        const double s = std::hypot(y - cy, z - cz) / radius;
        const double value = s >= 1 ? 0 : 600 * std::pow(1 - s, 2.5) * (0.2 + 0.8 * t) * std::exp(-x / 150.0);
        v[idx] = std::clamp(static_cast<int>(value), 0, 255);
      }
  return v;
}

Input generated_fuel() {
  const std::vector<int> values = generated_fuel_values();
  Input in("fuel_generated_f32", ValueType::Float32, 0.0, 255.0);
  in.n = values.size();
  std::vector<float> v(values.begin(), values.end());
  in.bytes = to_bytes(v);
  return in;
}

// The generated volume in fuel-64.txt's format, for run-benchmarks.sh's `povstream df3` timing.
void write_generated_fuel(const std::string& path) {
  std::ofstream out(path);
  out << "64 64 64 \n";
  const std::vector<int> values = generated_fuel_values();
  for (std::size_t i = 0; i < values.size(); ++i) out << values[i] << (i % 64 == 63 ? "\n" : " ");
  if (!out) throw std::runtime_error("cannot write " + path);
}

const Input& input(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Input>> cache;
  auto& slot = cache[name];
  if (!slot) {
    if (name == "uniform_f32")
      slot = std::make_unique<Input>(uniform<float>("uniform_f32", ValueType::Float32));
    else if (name == "uniform_f64")
      slot = std::make_unique<Input>(uniform<double>("uniform_f64", ValueType::Float64));
    else if (name == "smooth_f64")
      slot = std::make_unique<Input>(smooth());
    else if (name == "fuel_generated_f32")
      slot = std::make_unique<Input>(generated_fuel());
    else
      slot = std::make_unique<Input>(fuel(fuel_path()));
  }
  return *slot;
}

struct Error {
  double max_err = 0, bound = 0;
  double clamped = 0;  // fraction of values outside the range
  double over = 0;     // in-range values whose error exceeds the bound (by floating-point rounding)
};

Error measure_error(const Input& in, const Quantizer& q, const std::vector<std::uint8_t>& codes) {
  Error e;
  const int p = q.precision();
  e.bound = (q.hi() - q.lo()) / (2.0 * static_cast<double>(q.max_code()));
  std::size_t outside = 0;
  for (std::size_t i = 0; i < in.n; ++i) {
    const double v = in.value(i);
    if (!(v >= q.lo() && v <= q.hi())) {
      ++outside;
      continue;
    }
    std::uint32_t c = 0;
    for (int b = 0; b < p; ++b) c = (c << 8) | codes[i * p + b];
    const double err = std::fabs(q.decode(c) - v);
    e.max_err = std::max(e.max_err, err);
    e.over += err > e.bound;
  }
  e.clamped = static_cast<double>(outside) / static_cast<double>(in.n);
  return e;
}

void BM_Quantize(benchmark::State& state, std::string name, int precision) {
  const Input* in_ptr;
  try {
    in_ptr = &input(name);
  } catch (const std::exception& e) {
    return state.SkipWithError((std::string("skipped: ") + e.what()).c_str());
  }
  const Input& in = *in_ptr;
  const Quantizer q(in.lo, in.hi, precision);
  std::vector<std::uint8_t> codes(in.n * precision, 1), copy(in.bytes.size(), 1);
  const auto stats = q.run(in.bytes.data(), in.type, in.n, codes.data());
  const Error err = measure_error(in, q, codes);

  double t_q = 0, t_m = 0;
  std::uint64_t it = 0;
  auto quantize = [&] {
    const auto t0 = pb::Clock::now();
    q.run(in.bytes.data(), in.type, in.n, codes.data());
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  auto memcpy_ = [&] {
    const auto t0 = pb::Clock::now();
    std::memcpy(copy.data(), in.bytes.data(), in.bytes.size());
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  pb::Order<2> order;
  for (auto _ : state) {
    double tq = 0;
    for (int op : order.next()) {
      if (op == 0)
        tq = quantize();
      else
        t_m += memcpy_();
    }
    ++it;
    t_q += tq;
    state.SetIterationTime(tq);
  }
  const double n = static_cast<double>(in.n) * static_cast<double>(it);
  const double in_bytes = static_cast<double>(in.bytes.size()) * static_cast<double>(it);
  state.counters["values_M"] = in.n / 1e6;
  state.counters["bytes_per_value"] =
      (6.0 + static_cast<double>(in.n) * precision) / static_cast<double>(in.n);
  state.counters["q_Gvps"] = n / t_q / 1e9;
  state.counters["q_GBps"] = in_bytes / t_q / 1e9;
  state.counters["memcpy_GBps"] = in_bytes / t_m / 1e9;
  state.counters["x_memcpy"] = t_m / t_q;  // quantizer speed / memcpy speed
  state.counters["max_err"] = err.max_err;
  state.counters["bound"] = err.bound;
  state.counters["err_over_bound"] = err.bound > 0 ? err.max_err / err.bound : 0;
  state.counters["over_bound"] = err.over;
  state.counters["clamped_pct"] =
      100.0 * static_cast<double>(stats.below + stats.above) / static_cast<double>(in.n);
  state.SetBytesProcessed(static_cast<std::int64_t>(in_bytes));
}

// A 64^3 float64 patch (one rank's block) quantized into a seamless volume `vol_x` wide (other ranks' patches
// fill the rest): row by row with run(), as FrameWriter did before it called run_box() once per patch,
// against run_box(), against memcpy of the input.
void BM_RowsInVolume(benchmark::State& state) {
  const int nx = static_cast<int>(state.range(0)), ny = 64, nz = 64, vol_x = 4 * nx;
  const int p = 1;
  const std::size_t n = std::size_t(nx) * ny * nz;
  std::vector<double> src(n);
  pb::Rng rng(3);
  for (auto& v : src) v = rng.uniform(0.9, 1.1);
  const Quantizer q(0.9, 1.1, p);
  std::vector<std::uint8_t> vol(std::size_t(vol_x) * ny * nz * p, 0), copy(n * sizeof(double));
  const std::size_t row_stride = std::size_t(vol_x) * p, slice_stride = row_stride * ny;
  auto rows = [&] {
    const auto t0 = pb::Clock::now();
    const double* s = src.data();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j, s += nx)
        q.run(s, ValueType::Float64, nx, vol.data() + k * slice_stride + j * row_stride);
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  auto box = [&] {
    const auto t0 = pb::Clock::now();
    q.run_box(src.data(), ValueType::Float64, {nx, ny, nz}, vol.data(), row_stride, slice_stride);
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  auto mc = [&] {
    const auto t0 = pb::Clock::now();
    std::memcpy(copy.data(), src.data(), copy.size());
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  double t_rows = 0, t_box = 0, t_mc = 0;
  std::uint64_t it = 0;
  pb::Order<3> order;
  for (auto _ : state) {
    double tr = 0;
    for (int op : order.next()) switch (op) {
        case 0:
          tr = rows();
          break;
        case 1:
          t_box += box();
          break;
        default:
          t_mc += mc();
          break;
      }
    ++it;
    t_rows += tr;
    state.SetIterationTime(tr);
  }
  const double bytes = static_cast<double>(n * sizeof(double)) * static_cast<double>(it);
  state.counters["values_M"] = n / 1e6;
  state.counters["rows_GBps"] = bytes / t_rows / 1e9;
  state.counters["box_GBps"] = bytes / t_box / 1e9;
  state.counters["memcpy_GBps"] = bytes / t_mc / 1e9;
  state.counters["x_memcpy"] = t_mc / t_rows;
  state.counters["box_x_memcpy"] = t_mc / t_box;
  state.counters["rows_over_box"] = t_rows / t_box;
}

// The fuel case is the file if there is one, else the generated volume.
void register_all(const std::string& fuel_file) {
  const std::string fuel_case = fuel_file.empty() ? "fuel_generated_f32" : "fuel_f32";
  for (const std::string name : {"uniform_f32", "uniform_f64", "smooth_f64", fuel_case.c_str()})
    for (int p : {1, 2, 4})
      benchmark::RegisterBenchmark(("Quantize/" + name + "/p" + std::to_string(p)).c_str(), BM_Quantize, name,
                                   p)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.1);
}

}  // namespace

BENCHMARK(BM_RowsInVolume)
    ->Name("RowsInVolume/row_length")
    ->Arg(16)
    ->Arg(64)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(0.1);

int main(int argc, char** argv) {
  // bench_quantize --write-generated-fuel FILE: writes the generated volume in fuel-64.txt's format and
  // exits.
  if (argc == 3 && std::string(argv[1]) == "--write-generated-fuel") {
    try {
      write_generated_fuel(argv[2]);
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_quantize: %s\n", e.what());
      return 1;
    }
  }
  const std::string fuel_file = fuel_path();
  if (!fuel_file.empty() && !std::ifstream(fuel_file)) {
    std::fprintf(stderr, "bench_quantize: cannot read %s (POVSTREAM_FUEL64)\n", fuel_file.c_str());
    return 2;
  }
  register_all(fuel_file);
  pb::TableReporter reporter({
      {"Quantize/",
       std::string("df3 quantization: speed vs memcpy of the input, error vs bound (kernel: ") +
           povstream::scene::quantizer_isa() + ")",
       {{"values_M", "values (M)", "%.3f"},
        {"bytes_per_value", "bytes written / value", "%.4f"},
        {"q_Gvps", "Gvalues/s", "%.2f"},
        {"q_GBps", "input GB/s", "%.2f"},
        {"memcpy_GBps", "memcpy GB/s", "%.2f"},
        {"max_err", "max error", "%.3g"},
        {"bound", "bound", "%.3g"},
        {"err_over_bound", "error / bound", "%.6f"},
        {"over_bound", "values over bound", "%.0f"},
        {"clamped_pct", "clamped %", "%.2f"}},
       {{"x_memcpy", "quantizer / memcpy speed", false, 0.5}}},
      {"RowsInVolume/",
       "A 64x64 stack of float64 rows (p = 1) quantized into a volume 4x wider: row by row with run() (as "
       "FrameWriter::quantize_into did) vs run_box() (what it calls now)",
       {{"values_M", "values (M)", "%.3f"},
        {"rows_GBps", "row-by-row GB/s", "%.2f"},
        {"box_GBps", "run_box GB/s", "%.2f"},
        {"memcpy_GBps", "memcpy GB/s", "%.2f"},
        {"box_x_memcpy", "run_box / memcpy speed", "%.2f"},
        {"x_memcpy", "row-by-row / memcpy speed", "%.2f"},
        {"rows_over_box", "row-by-row time / run_box time", "%.2f"}},
       {}},
  });
  reporter.note(
      "Quantize/*: the whole volume in one run() call; bytes written include the 6-byte df3 header; "
      "error over the values inside the range (the clamped ones are counted instead).");
  const std::string why = generated_fuel_requested() ? std::string("POVSTREAM_FUEL64=generated")
                                                     : std::string("no fuel-64.txt at ") + POVSTREAM_FUEL64 +
                                                           ", POVSTREAM_FUEL64 unset";
  reporter.note(fuel_file.empty() ? "Input fuel_generated_f32: generated (" + why +
                                        "), a 64^3 jet of integers 0..255 standing in for fuel-64.txt."
                                  : "Input fuel_f32: the CFD volume read from " + fuel_file + ".");
  return pb::run_main(argc, argv, reporter);
}
