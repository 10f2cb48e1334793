#include <sstream>

#include "commands.hpp"

namespace povstream::cli {

std::array<int, 3> parse_dims(const std::string& text, const std::string& option) {
  std::array<int, 3> d{0, 0, 0};
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  if (!(in >> d[0] >> c1 >> d[1] >> c2 >> d[2]) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() || d[0] <= 0 ||
      d[1] <= 0 || d[2] <= 0)
    throw CLI::ValidationError(option, "expected three positive integers X,Y,Z, got '" + text + "'");
  return d;
}

std::pair<int, int> parse_size(const std::string& text) {
  std::istringstream in(text);
  int w = 0, h = 0;
  char x = 0;
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    throw CLI::ValidationError("--size", "expected WIDTHxHEIGHT, got '" + text + "'");
  return {w, h};
}

}  // namespace povstream::cli
