#include "povstream/test/files.hpp"

#include <fstream>
#include <sstream>

namespace povstream::test {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace povstream::test
