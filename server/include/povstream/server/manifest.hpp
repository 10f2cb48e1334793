#pragma once
// manifest.tsv in a run's directory: one line per committed frame, rewritten atomically.
//   # povstream manifest: run <run id, 16 hex digits>
//   # frame	step	ranks	status	files	bytes	checksums
//   3	150	4/4	complete	dat/DensField0_3.df3,dat/DensField0_3.inc	12406
//   1c291ca3,9e1f0a77
// ranks: the ranks whose part of the frame arrived, of the run's; status: complete or incomplete (closed
// by a timeout with what arrived); files: the frame's files relative to the directory (its data files,
// then its scene files), "-" for none; checksums: their CRC-32 (zlib), 8 hex digits each, in the same
// order. `povstream render` and `movie` read it to find the frames; a restarted server reads it to resume
// the run (every entry kept, no frame written twice). Manifests of earlier versions (frame step files
// bytes, no run line) are read too.
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace povstream::server {

struct ManifestEntry {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  std::size_t files = 0;  // how many files (paths.size(); old manifests: the count only)
  std::uint64_t bytes = 0;
  int ranks = 0, ranks_heard = 0;  // 0/0: not recorded (old manifests)
  bool complete = true;
  std::vector<std::string> paths;        // relative to the run directory
  std::vector<std::uint32_t> checksums;  // CRC-32 of each path, same order (empty: not recorded)
};

// What a directory's manifest.tsv holds.
struct ManifestFile {
  bool exists = false;
  std::optional<std::uint64_t> run;  // from its first line (absent in old manifests)
  std::vector<ManifestEntry> entries;
};

class Manifest {
 public:
  explicit Manifest(std::string out_dir, std::optional<std::uint64_t> run = std::nullopt)
      : out_(std::move(out_dir)), run_(run) {}
  // Takes over the entries of the directory's manifest (a restarted server resumes a run). Returns them.
  const std::map<std::uint64_t, ManifestEntry>& resume();
  void add(const ManifestEntry& e);  // writes the file
  void write() const;                // (again), atomically
  bool has(std::uint64_t frame) const { return entries_.count(frame) != 0; }
  const std::map<std::uint64_t, ManifestEntry>& entries() const { return entries_; }

  static std::vector<ManifestEntry> read(const std::string& out_dir);  // empty if absent
  static ManifestFile read_file(const std::string& out_dir);
  static std::string text(std::optional<std::uint64_t> run, const std::map<std::uint64_t, ManifestEntry>& e);
  static ManifestFile parse(const std::string& text);

 private:
  std::string out_;
  std::optional<std::uint64_t> run_;
  std::map<std::uint64_t, ManifestEntry> entries_;
};

// When a frame's files were written: the newest modification time (to the second) of the files its entry
// lists; nullopt if none of them is there (a manifest of an earlier version lists no files).
std::optional<std::chrono::system_clock::time_point> written_time(const std::string& out_dir,
                                                                  const ManifestEntry& e);

// CRC-32 (zlib) of a file's bytes; throws std::runtime_error naming the file if it cannot be read.
std::uint32_t file_crc32(const std::string& path);
// ... of `size` bytes of it from `offset` (fewer if the file ends before).
std::uint32_t file_crc32(const std::string& path, std::uint64_t offset, std::uint64_t size);
std::uint32_t text_crc32(const std::string& text);
std::uint32_t bytes_crc32(const void* data, std::size_t size);
// The CRC-32 of a's bytes followed by b's (b_size of them), from the two CRCs (zlib's crc32_combine).
std::uint32_t crc32_join(std::uint32_t a, std::uint32_t b, std::uint64_t b_size);

}  // namespace povstream::server
