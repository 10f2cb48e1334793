#pragma once
// waLBerla's comment rules (internal to povstream_config).
#include <string>
#include <string_view>

namespace povstream::config::detail {

// waLBerla (core/config/Config.cpp) removes comments line by line before it parses anything:
//   1. inside a /* comment, a line without "*/" is dropped; otherwise everything up to it is;
//   2. the line is cut at its first "//", wherever it stands (inside "quotes", in `tcp://`, in /* */);
//   3. the first "/*" left starts a comment: up to the first "*/" after it on the line (that pair
//      becomes one space; any later "/*" on the line stays text), else to the end of the line and on.
// povstream's lexer reads `//` and `/* */` as C++ does. The two agree on every file this accepts; a
// file on which they would disagree is a ConfigError at the first place they part, naming the cause
// and the way to write it so that both read what the author meant.
void check_walberla_comments(std::string_view text, const std::string& file);

}  // namespace povstream::config::detail
