#pragma once
// The waLBerla parameter-file syntax: nested `Name { key value; }` blocks.
//
//   povray {                       // a block: a name followed by '{'
//     spacing 10;                  // a key: a name, a raw value, ';'
//     hollow;                      // a key without value (a flag)
//     texture pigment{ rgbt 0.9 }; // raw values keep POV-Ray text verbatim (balanced braces)
//     camera { ... }               // blocks nest; names repeat
//   }
//
// Names are compared canonically: case-insensitive, underscores ignored (`lookAt` == `look_at`).
// The parser keeps values as raw text with their source location; expression.hpp interprets them.
//
// So that a forgotten ';' is caught where it happens instead of swallowing the next statement, a value
// starts on its key's line and ends there, unless a line break falls inside '{ }' (POV-Ray text) or
// '< >' / '( )' (a vector written over several lines). A block's '{' may stand on the next line.
//
// Comments follow waLBerla's reader, which removes them line by line before it parses: a line is cut at
// its first `//`, wherever it stands (inside "quotes" and in `tcp://` too), and the first `/*` left on
// the line starts a comment that ends at the first `*/` after it, on this line or a later one. Where
// waLBerla's reading would differ from the evident meaning, the file is a ConfigError at that place:
//   - `//` after an endpoint's transport (`tcp://host:5555`): write `tcp:host:5555`, povstream adds `//`;
//   - `//` or `/*` inside a quoted string;
//   - `//` inside a /* */ comment that closes later on the same line (waLBerla cuts first);
//   - a second `/*` on a line after a /* */ closed on it (waLBerla removes only the first; use one
//     /* */ per line, or `//` at the line's end).
//
// The file is UTF-8 (or ASCII) text: a leading byte order mark is skipped, a NUL byte is an error.
// Blocks nest at most kMaxNesting deep and so do parentheses inside a value; a deeper file is an error
// at the block or '(' that crosses the limit (real files nest a handful of levels).
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace povstream::config {

constexpr int kMaxNesting = 256;

struct SourceLocation {
  std::string file;  // path as given, or "<string>"
  int line = 0;      // 1-based
  int column = 0;    // 1-based
  // "file:line:column", or "file" alone for the file as a whole (line 0: it could not be read)
  std::string str() const;
};

// Every error about a parameter file: what() is "file:line:column: <message>".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const SourceLocation& where, const std::string& message);
  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

// `lookAt` -> "lookat", `no_shadow` -> "noshadow".
std::string canonical_name(std::string_view name);

struct Value {
  std::string text;      // raw text between the key and ';', comments removed, whitespace trimmed
  SourceLocation where;  // where the value text starts (the key's location if the value is empty)
  // (offset into text, its place in the file) after each comment cut out of the value, so that at()
  // can point into the source exactly even though text no longer matches it character for character.
  std::vector<std::pair<std::size_t, SourceLocation>> marks;
  bool empty() const { return text.empty(); }
  // Where text[offset] stands in the file (offset == text.size(): just after the value).
  SourceLocation at(std::size_t offset) const;
};

struct Key {
  std::string name;  // as written
  Value value;
  SourceLocation where;
};

struct Block {
  std::string name;  // as written ("" for the file's root)
  SourceLocation where;
  std::vector<Key> keys;      // in order of appearance
  std::vector<Block> blocks;  // in order of appearance

  // The last key of that (canonical) name, or nullptr.
  const Key* find_key(std::string_view name) const;
  // All child blocks of that (canonical) name, in order.
  std::vector<const Block*> find_blocks(std::string_view name) const;
  // The first child block of that name, or nullptr.
  const Block* find_block(std::string_view name) const;
};

class ParameterFile {
 public:
  // Throws ConfigError naming file, line, column and what was expected.
  static ParameterFile parse(std::string_view text, const std::string& path = "<string>");
  // Reads and parses a file; a file that cannot be read is a ConfigError at line 0 of the path
  // (what() reads "path: cannot read file: ...").
  static ParameterFile load(const std::string& path);

  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }
  const Block& root() const { return root_; }

 private:
  std::string path_;
  std::string text_;
  Block root_;
};

}  // namespace povstream::config
