#include "povstream/test/temp_dir.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace povstream::test {

namespace fs = std::filesystem;

TempDir::TempDir(const std::string& prefix) {
  const std::string pattern = (fs::temp_directory_path() / (prefix + "-XXXXXX")).string();
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  if (!::mkdtemp(name.data()))
    throw std::runtime_error("cannot create a temporary directory " + pattern + ": " + std::strerror(errno));
  path_ = name.data();
}

TempDir::~TempDir() {
  if (std::getenv("POVSTREAM_KEEP_TMP")) return;
  std::error_code ec;  // a destructor does not throw; what cannot be removed stays
  fs::remove_all(path_, ec);
}

std::string TempDir::file(const std::string& name, const std::string& content, mode_t mode) const {
  const fs::path p = path_ / name;
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << content;
  if (mode != 0) ::chmod(p.c_str(), mode);
  return p.string();
}

}  // namespace povstream::test
