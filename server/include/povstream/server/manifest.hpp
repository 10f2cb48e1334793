#pragma once
// manifest.tsv in the output directory: one line per completed frame (frame, step, camera images
// expected), rewritten atomically. `povstream render` and `movie` read it to find the frames.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace povstream::server {

struct ManifestEntry {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  std::size_t files = 0;
  std::uint64_t bytes = 0;
};

class Manifest {
 public:
  explicit Manifest(std::string out_dir) : out_(std::move(out_dir)) {}
  void add(const ManifestEntry& e);                                    // writes the file
  void write() const;                                                  // (again), atomically
  static std::vector<ManifestEntry> read(const std::string& out_dir);  // empty if absent

 private:
  std::string out_;
  std::map<std::uint64_t, ManifestEntry> entries_;
};

}  // namespace povstream::server
