#include "excerpt.hpp"

#include <cstdio>

namespace povstream::config::detail {

namespace {

// Length of the valid UTF-8 sequence starting at text[i], or 0 if the bytes there are not one.
std::size_t utf8_length(std::string_view text, std::size_t i) {
  const auto b = static_cast<unsigned char>(text[i]);
  std::size_t n = 0;
  if (b >= 0xC2 && b <= 0xDF)
    n = 2;
  else if (b >= 0xE0 && b <= 0xEF)
    n = 3;
  else if (b >= 0xF0 && b <= 0xF4)
    n = 4;
  else
    return 0;
  if (i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return 0;
  return n;
}

std::string hex_byte(unsigned char b) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%02X", b);
  return buf;
}

// Calls f(piece) for each printable piece of `text` (one character, or one escape), in order, until f
// returns false.
template <class F>
void for_each_piece(std::string_view text, F&& f) {
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    std::string piece;
    std::size_t n = 1;
    if (b == '\n') {
      piece = "\\n";
    } else if (b == '\t') {
      piece = "\\t";
    } else if (b < 0x20 || b == 0x7F) {
      piece = "\\x" + hex_byte(b);
    } else if (b < 0x80) {
      piece = std::string(1, text[i]);
    } else if ((n = utf8_length(text, i)) > 0) {
      piece = std::string(text.substr(i, n));
    } else {
      n = 1;
      piece = "\\x" + hex_byte(b);
    }
    if (!f(piece)) return;
    i += n;
  }
}

}  // namespace

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for_each_piece(text, [&](const std::string& piece) {
    out += piece;
    return true;
  });
  return out;
}

std::string excerpt(std::string_view text) {
  std::size_t characters = 0;
  for_each_piece(text, [&](const std::string&) {
    ++characters;
    return true;
  });
  if (characters <= kExcerptWhole) return printable(text);
  std::string out;
  std::size_t kept = 0;
  for_each_piece(text, [&](const std::string& piece) {
    out += piece;
    return ++kept < kExcerptKeep;
  });
  return out + "\xE2\x80\xA6(" + std::to_string(characters) + " characters)";
}

std::string describe_byte(char c) {
  const auto b = static_cast<unsigned char>(c);
  if (b > 0x20 && b < 0x7F) return std::string("'") + c + "'";
  return "byte 0x" + hex_byte(b);
}

std::string shorten_long_tokens(const std::string& message, std::size_t limit) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    if (blank(message[i])) {
      out += message[i++];
      continue;
    }
    std::size_t j = i;
    while (j < message.size() && !blank(message[j])) ++j;
    const std::string_view token(message.data() + i, j - i);
    out += token.size() > limit ? excerpt(token) : std::string(token);
    i = j;
  }
  return out;
}

}  // namespace povstream::config::detail
