// Statements and blocks of the waLBerla parameter-file syntax, on top of the character lexer.
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lexer.hpp"
#include "povstream/config/parameter_file.hpp"
#include "walberla_comments.hpp"

namespace povstream::config {

std::string SourceLocation::str() const {
  if (line == 0) return file;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

namespace {

// Messages are built from user text in many places; whatever a file holds, the message stays printable
// and short (a 200 000-digit number is not echoed whole).
std::string readable(const std::string& message) {
  return detail::shorten_long_tokens(detail::printable(message));
}

}  // namespace

ConfigError::ConfigError(const SourceLocation& where, const std::string& message)
    : std::runtime_error(where.str() + ": " + readable(message)),
      where_(where),
      message_(readable(message)) {}

std::string canonical_name(std::string_view name) {
  std::string out;
  out.reserve(name.size());
  for (char c : name) {
    if (c == '_') continue;
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

SourceLocation Value::at(std::size_t offset) const {
  if (offset > text.size()) offset = text.size();
  // Start from the last comment cut before `offset`; from there on text and file agree character by
  // character, so counting lines and columns is exact.
  std::size_t from = 0;
  SourceLocation loc = where;
  for (const auto& [mark_offset, mark_loc] : marks) {
    if (mark_offset > offset) break;
    from = mark_offset;
    loc = mark_loc;
  }
  for (std::size_t i = from; i < offset; ++i) {
    if (text[i] == '\n') {
      ++loc.line;
      loc.column = 1;
    } else if (detail::starts_code_point(text[i])) {
      ++loc.column;
    }
  }
  return loc;
}

const Key* Block::find_key(std::string_view name) const {
  const std::string wanted = canonical_name(name);
  const Key* found = nullptr;
  for (const Key& k : keys)
    if (canonical_name(k.name) == wanted) found = &k;
  return found;
}

std::vector<const Block*> Block::find_blocks(std::string_view name) const {
  const std::string wanted = canonical_name(name);
  std::vector<const Block*> found;
  for (const Block& b : blocks)
    if (canonical_name(b.name) == wanted) found.push_back(&b);
  return found;
}

const Block* Block::find_block(std::string_view name) const {
  const std::string wanted = canonical_name(name);
  for (const Block& b : blocks)
    if (canonical_name(b.name) == wanted) return &b;
  return nullptr;
}

namespace {

// Reads the statements of `block` until its '}' (or the end of the file for the root). `depth` is the
// number of blocks open around the statements (0 for the root).
void parse_body(detail::Lexer& lex, Block& block, bool root, int depth) {
  bool after_block = false;  // the previous statement was a block: for the message about `};`
  while (true) {
    lex.skip_blank();
    if (lex.at_end()) {
      if (root) return;
      lex.fail(block.where, "unterminated block '" + block.name + "': expected '}' before end of file");
    }
    if (lex.peek() == '}') {
      if (root) lex.fail(lex.location(), "stray '}': no block is open here");
      lex.advance();
      return;
    }
    const SourceLocation name_at = lex.location();
    std::string name = lex.read_name();
    if (name.empty() && after_block && lex.peek() == ';')
      // C habit (`camera { ... };`) or `texture { ... };` meant as POV-Ray text: say why rather than
      // just "expected a name".
      lex.fail(name_at, "unexpected ';' after block '" + block.blocks.back().name +
                            "': a block ends with '}' alone (a name followed by '{' always opens a block)");
    if (name.empty())
      lex.fail(name_at, std::string(root ? "expected a name" : "expected a name or '}'") + ", found " +
                            detail::describe_char(lex.peek()));
    const bool crossed_line = lex.skip_blank();

    if (lex.peek() == '{') {
      // Allman style (`PovVisType` on one line, `{` on the next) is common, so the line break is fine.
      if (depth + 1 > kMaxNesting)
        // Blocks are parsed recursively: without a bound a generated or corrupt file overflows the stack.
        lex.fail(name_at, "block '" + name + "' is nested too deeply: more than " +
                              std::to_string(kMaxNesting) + " blocks inside each other (the limit)");
      lex.advance();
      Block child;
      child.name = std::move(name);
      child.where = name_at;
      parse_body(lex, child, false, depth + 1);
      block.blocks.push_back(std::move(child));
      after_block = true;
      continue;
    }
    Key key;
    key.where = name_at;
    if (lex.peek() == ';') {
      lex.advance();
      key.value.where = name_at;  // a flag such as `hollow;`
    } else if (crossed_line || lex.at_end() || lex.peek() == '}') {
      // A value must start on its key's line; otherwise `hollow` followed by `track;` would silently
      // become the key `hollow` with value `track`.
      lex.fail(name_at, "expected ';' after '" + name + "' (or '{' to open a block)");
    } else {
      key.value = lex.read_value(name);
    }
    key.name = std::move(name);
    block.keys.push_back(std::move(key));
    after_block = false;
  }
}

}  // namespace

ParameterFile ParameterFile::parse(std::string_view text, const std::string& path) {
  ParameterFile file;
  file.path_ = path;
  file.text_ = std::string(text);
  file.root_.where = {path, 1, 1};
  detail::Lexer lex(file.text_, path);
  // A NUL byte would otherwise look like the end of the text to the lexer (peek() returns '\0' there)
  // and silently cut the file short; a parameter file is text, so it is an error wherever it stands.
  const std::size_t nul = file.text_.find('\0');
  if (nul != std::string::npos) {
    detail::Lexer at_nul(file.text_, path);
    while (at_nul.position() < nul) at_nul.advance();
    at_nul.fail(at_nul.location(), "NUL byte (0x00) in the file: a parameter file is text");
  }
  // Before the statements: a file waLBerla would read otherwise is refused where the readings part, not
  // at the confusing error (or the silent different value) that the lexer's reading would lead to.
  detail::check_walberla_comments(file.text_, path);
  parse_body(lex, file.root_, true, 0);
  return file;
}

ParameterFile ParameterFile::load(const std::string& path) {
  // A directory opens fine as a stream and then reads as empty; name the real problem instead.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError({path, 0, 0}, "cannot read file: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError({path, 0, 0}, std::string("cannot read file: ") + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ConfigError({path, 0, 0}, "cannot read file");
  return parse(buffer.str(), path);
}

}  // namespace povstream::config
