#pragma once
// Character-level scanning of parameter files (internal to povstream_config).
//
// The waLBerla syntax has no real token grammar for values: a key's value is whatever raw text stands
// between the key and its ';'. So the lexer works on characters, tracks line and column for error
// messages, and knows the three things that can hide a ';' or a '}': comments, quoted strings and
// braces of inline POV-Ray text. Comments are read as C++ reads them; ParameterFile::parse first runs
// check_walberla_comments, which refuses every file on which that differs from waLBerla's line filter.
#include <cstddef>
#include <string>
#include <string_view>

#include "excerpt.hpp"
#include "povstream/config/parameter_file.hpp"

namespace povstream::config::detail {

// Columns count characters, not bytes, so a caret under a UTF-8 comment still lines up in an editor.
inline bool starts_code_point(char c) {
  return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
}

inline bool is_name_start(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}
inline bool is_name_char(char c) {
  return is_name_start(c) || (c >= '0' && c <= '9');
}
inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// "'x'", "byte 0xEF" for a byte that is not printable ASCII, or "end of file" for what peek() returns
// there (ParameterFile::parse refuses NUL bytes before lexing, so '\0' cannot be one).
inline std::string describe_char(char c) {
  if (c == '\0') return "end of file";
  return describe_byte(c);
}

class Lexer {
 public:
  // A leading UTF-8 byte order mark (editors on Windows write one) is skipped; the column count starts
  // after it, as an editor shows it.
  Lexer(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
  }

  bool at_end() const { return pos_ >= text_.size(); }
  char peek(std::size_t ahead = 0) const { return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0'; }
  SourceLocation location() const { return {file_, line_, column_}; }
  std::size_t position() const { return pos_; }
  void advance();

  // Skips whitespace and comments. Returns true if a line break was crossed: a key's value must start on
  // the key's line, while a block's '{' may stand on the next one.
  bool skip_blank();
  // [A-Za-z_][A-Za-z0-9_]*, or "" if none starts here.
  std::string read_name();
  // The raw value of `key` up to its ';' (consumed). The caller has skipped the blanks before it.
  Value read_value(const std::string& key);

  [[noreturn]] void fail(const SourceLocation& where, const std::string& message) const;

 private:
  // Skips a `/* */` comment starting at the current position.
  void skip_block_comment();
  // Skips a `//` comment up to (not including) the line break.
  void skip_line_comment();
  // Appends a "quoted string" starting at the current position to `out`.
  void read_string(std::string& out);

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
};

}  // namespace povstream::config::detail
