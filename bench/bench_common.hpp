#pragma once
// Shared by the benchmark programs.
//
// Every benchmark here is *paired*: one benchmark function times the povstream code path and its
// baselines inside the same iteration loop, in an order shuffled every iteration (Order below), so whatever
// the machine does meanwhile hits all of them and none always runs first or right after the same other one;
// the ratio is reported as a user counter. Google Benchmark's own console output comes
// first; TableReporter then prints one markdown table per program: the median over the repetitions of every
// chosen counter, the min..max of the ratio, and whether the target is met.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace povstream::bench {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Column {
  std::string counter;  // user counter name
  std::string header;
  std::string format;  // printf format of one double, e.g. "%.2f"
  double scale = 1.0;  // printed value = counter * scale
};

// The ratio that decides a target, e.g. {"x_memcpy", "adaptor / memcpy", true, 1.5}: median <= 1.5.
struct Target {
  std::string counter;
  std::string header;
  bool at_most = true;
  double limit = 1.0;
};

// One markdown table: the rows are the benchmarks whose name starts with `prefix`.
struct Table {
  std::string prefix;
  std::string title;
  std::vector<Column> columns;
  std::vector<Target> targets;
};

class TableReporter : public benchmark::ConsoleReporter {
 public:
  explicit TableReporter(std::vector<Table> tables)
      : benchmark::ConsoleReporter(OO_Tabular), tables_(std::move(tables)) {}
  TableReporter(std::string title, std::vector<Column> columns, std::vector<Target> targets)
      : TableReporter(std::vector<Table>{{"", std::move(title), std::move(columns), std::move(targets)}}) {}

  // A counter that must be 0 in every repetition (e.g. dropped frames); the program then exits non-zero.
  void must_be_zero(std::string counter) { zero_.push_back(std::move(counter)); }
  bool failed() const { return failed_; }
  // Free text printed under the tables.
  void note(std::string line) { notes_.push_back(std::move(line)); }

  void ReportRuns(const std::vector<Run>& runs) override {
    benchmark::ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      if (r.run_type != Run::RT_Iteration) continue;  // we aggregate the repetitions ourselves
      std::string name = r.run_name.function_name;
      if (!r.run_name.args.empty()) name += "/" + r.run_name.args;
      auto it = index_.find(name);
      if (it == index_.end()) {
        it = index_.emplace(name, rows_.size()).first;
        rows_.push_back({name, {r.family_index, r.per_family_instance_index}, {}, {}});
      }
      Row& row = rows_[it->second];
      if (r.error_occurred) {
        row.errors.push_back(r.error_message);
        // "skipped: ..." (e.g. an input file that is not there) is reported but does not fail the program.
        if (r.error_message.rfind("skipped:", 0) != 0) failed_ = true;
        continue;
      }
      row.reps.push_back(r.counters);
      for (const auto& z : zero_)
        if (auto c = r.counters.find(z); c != r.counters.end() && c->second.value != 0) failed_ = true;
    }
  }

  void Finalize() override {
    benchmark::ConsoleReporter::Finalize();
    std::ostream& out = GetOutputStream();
    std::size_t met = 0, total = 0, reps = 0;
    for (const auto& table : tables_) {
      std::vector<const Row*> rows;
      for (const auto& row : rows_)
        if (row.name.compare(0, table.prefix.size(), table.prefix) == 0) rows.push_back(&row);
      if (rows.empty()) continue;
      std::sort(rows.begin(), rows.end(), [](const Row* a, const Row* b) { return a->order < b->order; });
      print_table(out, table, rows, met, total);
      for (const Row* r : rows) reps = std::max(reps, r->reps.size());
    }
    out << "Medians over " << reps
        << " repetition(s); ratio columns also show min..max over the repetitions.";
    if (total) out << " Targets met: " << met << " of " << total << ".";
    out << "\n";
    for (const auto& z : zero_) {
      double sum = 0;
      for (const auto& row : rows_)
        for (double v : values(row, z)) sum += v;
      out << "Total `" << z << "` over every repetition of every case: " << fmt("%g", sum)
          << (sum == 0 ? " (asserted zero: OK)" : " (MUST BE ZERO: these numbers are not valid)") << "\n";
    }
    for (const auto& n : notes_) out << n << "\n";
    out << std::flush;
  }

 private:
  struct Row {
    std::string name;
    std::pair<std::int64_t, std::int64_t> order;  // registration order (random interleaving shuffles runs)
    std::vector<benchmark::UserCounters> reps;
    std::vector<std::string> errors;
  };

  void print_table(std::ostream& out, const Table& t, const std::vector<const Row*>& rows, std::size_t& met,
                   std::size_t& total) const {
    out << "\n### " << t.title << "\n\n| case |";
    for (const auto& c : t.columns) out << " " << c.header << " |";
    for (const auto& g : t.targets)
      out << " " << g.header << " (min..max) | target " << (g.at_most ? "<= " : ">= ") << fmt("%g", g.limit)
          << " |";
    out << "\n|---|";
    for (std::size_t i = 0; i < t.columns.size() + 2 * t.targets.size(); ++i) out << "---:|";
    out << "\n";
    for (const Row* row : rows) {
      out << "| " << row->name.substr(t.prefix.size()) << " |";
      if (row->reps.empty()) {
        out << " ERROR: " << (row->errors.empty() ? "no result" : row->errors.front()) << " |\n";
        continue;
      }
      for (const auto& c : t.columns) {
        const auto v = values(*row, c.counter);
        out << " " << (v.empty() ? std::string("-") : fmt(c.format.c_str(), median(v) * c.scale)) << " |";
      }
      for (const auto& g : t.targets) {
        const auto v = values(*row, g.counter);
        if (v.empty()) {
          out << " - | - |";
          continue;
        }
        const double m = median(v);
        const bool ok = g.at_most ? m <= g.limit : m >= g.limit;
        met += ok;
        ++total;
        out << " **" << fmt("%.2f", m) << "** (" << fmt("%.2f", *std::min_element(v.begin(), v.end())) << ".."
            << fmt("%.2f", *std::max_element(v.begin(), v.end())) << ") | " << (ok ? "met" : "**missed**")
            << " |";
      }
      out << "\n";
    }
    out << "\n";
  }

  static std::vector<double> values(const Row& row, const std::string& counter) {
    std::vector<double> v;
    for (const auto& rep : row.reps)
      if (auto it = rep.find(counter); it != rep.end()) v.push_back(it->second.value);
    return v;
  }
  static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  static std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
  }

  std::vector<Table> tables_;
  std::vector<std::string> zero_, notes_;
  std::vector<Row> rows_;
  std::map<std::string, std::size_t> index_;
  bool failed_ = false;
};

// Runs the registered benchmarks with `reporter` as the display reporter. Returns main's exit code.
inline int run_main(int argc, char** argv, TableReporter& reporter) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return reporter.failed() ? 1 : 0;
}

// A scratch directory, removed with its contents.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path = std::filesystem::temp_directory_path() /
           ("povstream-bench-" + tag + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string file(const std::string& name, const std::string& content) const {
    std::ofstream(path / name) << content;
    return (path / name).string();
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// Fast deterministic uniform numbers (splitmix64): generating 16M values must not dominate start-up.
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

// The order of N operations in one iteration: a fresh permutation each time (fixed seed, reproducible).
template <std::size_t N>
class Order {
 public:
  const std::array<int, N>& next() {
    for (std::size_t i = 0; i < N; ++i) order_[i] = static_cast<int>(i);
    for (std::size_t i = N - 1; i > 0; --i) std::swap(order_[i], order_[rng_.next() % (i + 1)]);
    return order_;
  }

 private:
  Rng rng_{12345};
  std::array<int, N> order_{};
};

}  // namespace povstream::bench
