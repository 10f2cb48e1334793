#include "log.hpp"

#include <cstdio>

namespace povstream::adaptor {

std::string tag(int rank) {
  return "[povstream adaptor rank " + std::to_string(rank) + "]";
}

void log_warning(int rank, const std::string& message) {
  std::fprintf(stderr, "%s warning: %s\n", tag(rank).c_str(), message.c_str());
}

void log_info(int rank, const std::string& message) {
  std::fprintf(stderr, "%s %s\n", tag(rank).c_str(), message.c_str());
}

}  // namespace povstream::adaptor
