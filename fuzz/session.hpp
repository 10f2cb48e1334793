#pragma once
// fuzz_ingest's second input form: a recorded session, messages one after the other (kSessionMark, then
// messages separated by kMessageSeparator, each in the part framing of parts.hpp). The seeds are such
// sessions (make_seeds.cpp); any other input is read as a program of generated messages.
#include <string_view>

namespace povstream::fuzz {

inline constexpr std::string_view kSessionMark{"\xf5SESSION\xf5", 9};
inline constexpr std::string_view kMessageSeparator{"\xf5MSG\xf5", 5};

}  // namespace povstream::fuzz
