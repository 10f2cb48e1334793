#pragma once
// The names a block of the povray vocabulary allows, and the checks that turn a typo into an error
// with a suggestion instead of a silently ignored setting (internal to povstream_config).
#include <string>
#include <string_view>
#include <vector>

#include "povstream/config/parameter_file.hpp"

namespace povstream::config::detail {

struct Vocabulary {
  const char* block;                // as users write it, for messages: "povray", "PovVisType"
  std::vector<const char*> keys;    // preferred spellings: "spacing", "queue_mb", "lookAt"
  std::vector<const char*> blocks;  // child blocks: "camera", "DensField"
};

// Throws ConfigError for an unknown key or child block (with "did you mean ...?" when a known name is
// close), for a block name used as a key and vice versa. Appends a warning for a key given twice.
void check_vocabulary(const Block& block, const Vocabulary& vocabulary, std::vector<std::string>& warnings);

// The known name closest to `name` (compared canonically), or "" if none is plausibly meant.
std::string closest_name(std::string_view name, const std::vector<const char*>& known);

// "file:line:col: warning: message", the format of PovrayConfig::warnings.
std::string warning_at(const SourceLocation& where, const std::string& message);

}  // namespace povstream::config::detail
