#pragma once
// Where a run's files go under `serve --out DIR` (the root). A standing server serves run after run, some
// at once; each run gets a directory of its own so that no two runs' frames ever mix:
//   - the povray block's `filename`, made safe (safe_run_name), under DIR; else
//   - DIR itself, if it holds no other run (no manifest, or a manifest of this very run) and no live run
//     writes there: a server's first run and its restarts write where they always did; else
//   - DIR/run-<run id in 16 hex digits>.
// A `filename` directory that holds another run falls back the same way, to <that directory>/run-<id>.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>

namespace povstream::server {

// The povray block's `filename` as a path relative to the root: leading '/' stripped, every character
// outside [A-Za-z0-9._+-] replaced by '_'. Returns "" and the reason in *why when the name cannot be used:
// empty, a '.', '..' or empty component, a component longer than kMaxRunNameComponent bytes, more than
// kMaxRunNameLength bytes, or a first component that names a folder of a run directory (dat, res, png,
// log). *why stays empty for an empty `filename` (not set).
std::string safe_run_name(const std::string& filename, std::string* why);
inline constexpr std::size_t kMaxRunNameComponent = 128;
inline constexpr std::size_t kMaxRunNameLength = 255;

std::string run_dir_name(std::uint64_t run_id);  // "run-<16 hex digits>"

// Whether `dir` holds a run other than `run_id`: a manifest naming another run, or an old manifest (no
// run line) that lists frames. A missing or empty manifest holds no run.
bool holds_other_run(const std::string& dir, std::uint64_t run_id);
// Whether `dir` holds this run's manifest (a restarted server resumes it).
bool holds_run(const std::string& dir, std::uint64_t run_id);

struct RunDir {
  std::string path;     // where the run writes (root, or under it)
  bool resume = false;  // the directory already holds this run's manifest
  std::string note;     // why the `filename` was not used, or why the run falls back ("" if neither)
};

// Chooses the run's directory (rules above). `in_use(path)`: a live run other than this one writes there.
// Creates nothing.
RunDir choose_run_dir(const std::string& root, std::uint64_t run_id, const std::string& filename,
                      const std::function<bool(const std::string&)>& in_use);

// The directories the live and closing runs write to, so that no two runs get the same one (ingest
// thread only).
class RunDirsInUse {
 public:
  explicit RunDirsInUse(std::string root) : root_(std::move(root)) {}
  // Chooses the run's directory (choose_run_dir: never one that another run writes to) and marks it
  // in use by the run.
  RunDir claim(std::uint64_t run_id, const std::string& filename);
  void release(const std::string& path);  // the run is removed; "" (it had no directory yet): nothing

 private:
  std::string root_;
  std::map<std::string, std::uint64_t> run_of_;  // path -> the run writing there
};

}  // namespace povstream::server
