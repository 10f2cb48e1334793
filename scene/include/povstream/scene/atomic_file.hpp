#pragma once
// Atomic file writes: the content goes to a temporary file in the target's directory, which is then
// renamed over the target, so a reader (POV-Ray rendering while the server writes) sees either the old
// or the new file, never a partial one. Missing parent directories are created.
// Durability after a crash is not the goal: there is no fsync.
#include <cstddef>
#include <cstdint>
#include <string>

namespace povstream::scene {

class AtomicFile {
 public:
  // Creates the parent directories and the temporary file. Throws std::runtime_error naming the path.
  explicit AtomicFile(std::string path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary file unless committed

  void write(const void* data, std::size_t size);  // throws std::runtime_error
  void commit();                                   // closes and renames over the target
  const std::string& path() const { return path_; }

 private:
  std::string path_, temp_;
  int fd_ = -1;
};

// Writes size bytes to path atomically.
void write_file_atomic(const std::string& path, const void* data, std::size_t size);
// Reads a whole file; throws std::runtime_error naming the file and the cause.
std::string read_file(const std::string& path);

}  // namespace povstream::scene
