#pragma once
// A fresh directory for one test, removed with everything in it when the test is done.
#include <sys/types.h>

#include <filesystem>
#include <string>

namespace povstream::test {

// Unique under the system temp dir (TMPDIR), named `<prefix>-XXXXXX`; removed recursively at destruction
// unless POVSTREAM_KEEP_TMP is set (to read what a failing test left).
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "povstream-test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // A name inside it, as text: what most of the code under test takes.
  std::string operator/(const std::string& relative) const { return (path_ / relative).string(); }
  // Writes `content` to `name` inside it and gives the file's path; `mode`, if not 0, is chmod'ed onto the
  // file (key files must not be readable by others).
  std::string file(const std::string& name, const std::string& content, mode_t mode = 0) const;

 private:
  std::filesystem::path path_;
};

}  // namespace povstream::test
