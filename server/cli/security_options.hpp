#pragma once
// serve's --key, --allow and --insecure (docs/RELIABILITY.md, "Security: who may send").
#include <CLI/CLI.hpp>
#include <string>

#include "povstream/server/security.hpp"

namespace povstream::cli {

struct SecurityCli {
  std::string key_file, allow_file;
  bool insecure = false;
};

void add_security_options(CLI::App* sub, SecurityCli& s);
// Reads the key files (errors name the file and line: UsageError, exit 2), refuses a non-loopback
// `listen` without keys unless --insecure (then warns), and says what the stream is.
server::CurveOptions finish_security_options(const SecurityCli& s, const std::string& listen);

}  // namespace povstream::cli
