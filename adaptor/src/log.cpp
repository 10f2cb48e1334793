#include "log.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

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

bool debug_enabled() {
  const char* level = std::getenv("POVSTREAM_ADAPTOR_LOG");  // no system call; asked on rare events only
  return level && std::strcmp(level, "debug") == 0;
}

void log_debug(int rank, const std::string& message) {
  if (debug_enabled()) std::fprintf(stderr, "%s debug: %s\n", tag(rank).c_str(), message.c_str());
}

}  // namespace povstream::adaptor
