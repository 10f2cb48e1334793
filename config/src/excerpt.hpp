#pragma once
// Quoting user text in error messages (internal to povstream_config): a message must stay readable
// whatever the file holds, so long tokens are shortened and bytes a terminal cannot show are named.
#include <cstddef>
#include <string>
#include <string_view>

namespace povstream::config::detail {

// Tokens of at most this many characters are quoted whole; longer ones keep kExcerptKeep characters.
constexpr std::size_t kExcerptWhole = 40;
constexpr std::size_t kExcerptKeep = 32;

// `text` made printable: valid UTF-8 is kept, '\n' and '\t' become "\n" and "\t", any other control
// byte or byte outside valid UTF-8 becomes "\xNN".
std::string printable(std::string_view text);

// printable(text), cut after kExcerptKeep characters when it has more than kExcerptWhole:
// "99999999999999999999999999999999…(200000 characters)".
std::string excerpt(std::string_view text);

// "'x'" for a printable ASCII character, "byte 0xEF" for anything else: for "found ..." messages.
std::string describe_byte(char c);

// Applies excerpt() to every run of non-blank characters longer than `limit` in a whole message: the
// last line of defence for messages composed from user text without excerpt().
std::string shorten_long_tokens(const std::string& message, std::size_t limit = 200);

}  // namespace povstream::config::detail
