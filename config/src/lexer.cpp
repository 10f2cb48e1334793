#include "lexer.hpp"

#include <vector>

namespace povstream::config::detail {

namespace {

void trim_right(std::string& s) {
  while (!s.empty() && is_blank(s.back())) s.pop_back();
}

}  // namespace

void Lexer::fail(const SourceLocation& where, const std::string& message) const {
  throw ConfigError(where, message);
}

void Lexer::advance() {
  if (at_end()) return;
  const char c = text_[pos_++];
  if (c == '\n') {
    ++line_;
    column_ = 1;
  } else if (starts_code_point(c)) {
    // A multi-byte character moves the column once, on its lead byte.
    ++column_;
  }
}

void Lexer::skip_block_comment() {
  const SourceLocation start = location();
  advance();
  advance();
  while (!at_end()) {
    if (peek() == '*' && peek(1) == '/') {
      advance();
      advance();
      return;
    }
    advance();
  }
  fail(start, "unterminated comment: '/*' is never closed by '*/'");
}

void Lexer::skip_line_comment() {
  while (!at_end() && peek() != '\n') advance();
}

bool Lexer::skip_blank() {
  bool crossed_line = false;
  while (!at_end()) {
    const char c = peek();
    if (c == '\n') {
      crossed_line = true;
      advance();
    } else if (is_blank(c)) {
      advance();
    } else if (c == '/' && peek(1) == '/') {
      skip_line_comment();
    } else if (c == '/' && peek(1) == '*') {
      skip_block_comment();
    } else {
      break;
    }
  }
  return crossed_line;
}

std::string Lexer::read_name() {
  std::string name;
  if (!is_name_start(peek())) return name;
  while (!at_end() && is_name_char(peek())) {
    name += peek();
    advance();
  }
  return name;
}

void Lexer::read_string(std::string& out) {
  const SourceLocation start = location();
  out += peek();
  advance();
  while (true) {
    const char c = peek();
    // POV-Ray strings cannot span lines, so a line break means the closing quote was forgotten;
    // stopping there keeps the error near its cause instead of at the end of the file.
    if (at_end() || c == '\n') fail(start, "unterminated string: '\"' is never closed on its line");
    out += c;
    advance();
    if (c == '\\' && !at_end() && peek() != '\n') {
      out += peek();
      advance();
    } else if (c == '"') {
      return;
    }
  }
}

Value Lexer::read_value(const std::string& key) {
  Value value;
  value.where = location();
  std::string& text = value.text;
  std::vector<SourceLocation> open_braces;  // '{' of inline POV-Ray text not closed yet
  int nesting = 0;                          // '<' and '(' outside braces: let a vector span lines

  // Reported at the start of the value: together with the message it names the statement whose ';'
  // is missing, which the place after the value (often the next line) would not.
  auto missing_semicolon = [&]() { fail(value.where, "expected ';' after value of '" + key + "'"); };

  while (true) {
    const char c = peek();
    if (at_end()) {
      if (!open_braces.empty())
        fail(open_braces.back(), "unbalanced braces in value of '" + key + "': '{' is never closed");
      missing_semicolon();
    }
    if (c == '"') {
      read_string(text);
      continue;
    }
    if (c == '/' && peek(1) == '/') {
      // As waLBerla: every `//` outside a string ends the line, `tcp://` too (check_walberla_comments
      // has refused a file where that loses what its author meant).
      skip_line_comment();
      value.marks.emplace_back(text.size(), location());
      continue;
    }
    if (c == '/' && peek(1) == '*') {
      skip_block_comment();
      text += ' ';  // keeps `a/**/b` two words, as POV-Ray would read them
      value.marks.emplace_back(text.size(), location());
      continue;
    }
    if (c == ';') {
      if (!open_braces.empty())
        fail(open_braces.back(),
             "unbalanced braces in value of '" + key +
                 "': '{' is not closed before ';' (inline POV-Ray text cannot contain ';')");
      advance();
      break;
    }
    if (c == '{') {
      open_braces.push_back(location());
    } else if (c == '}') {
      // At depth 0 a '}' closes the enclosing block: the ';' of this key was forgotten.
      if (open_braces.empty()) missing_semicolon();
      open_braces.pop_back();
    } else if (c == '\n' && open_braces.empty() && nesting == 0) {
      missing_semicolon();
    } else if (open_braces.empty()) {
      if (c == '<' || c == '(') ++nesting;
      if ((c == '>' || c == ')') && nesting > 0) --nesting;
    }
    text += c;
    advance();
  }
  trim_right(text);
  return value;
}

}  // namespace povstream::config::detail
