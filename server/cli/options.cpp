#include <sstream>

#include "commands.hpp"

namespace povstream::cli {

std::pair<int, int> parse_size(const std::string& text) {
  std::istringstream in(text);
  int w = 0, h = 0;
  char x = 0;
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    throw CLI::ValidationError("--size", "expected WIDTHxHEIGHT, got '" + text + "'");
  return {w, h};
}

}  // namespace povstream::cli
