#pragma once
// The adaptor writes a few tagged lines to stderr; it must not pull a logging library into the solver.
#include <string>

namespace povstream::adaptor {

// "[povstream adaptor rank R] <level>: <message>"
std::string tag(int rank);
void log_warning(int rank, const std::string& message);
void log_info(int rank, const std::string& message);
// Lines a healthy run has on every rank (a K-process server job redirects each one), written only with
// POVSTREAM_ADAPTOR_LOG=debug in the environment.
bool debug_enabled();
void log_debug(int rank, const std::string& message);

}  // namespace povstream::adaptor
