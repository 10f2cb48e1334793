// Walks a parameter file with waLBerla's comment filter beside povstream's lexer and refuses a file on
// which they would part (walberla_comments.hpp).
#include "walberla_comments.hpp"

#include <cctype>

#include "lexer.hpp"
#include "povstream/config/endpoint.hpp"

namespace povstream::config::detail {

namespace {

constexpr std::size_t npos = std::string_view::npos;

// The first `what` at or after `from` that ends by `end`, or npos.
std::size_t find_before(std::string_view text, std::string_view what, std::size_t from, std::size_t end) {
  if (from >= end) return npos;
  return text.substr(0, end).find(what, from);
}

class Checker {
 public:
  Checker(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  void run() {
    for (std::size_t b = 0;;) {
      std::size_t e = text_.find('\n', b);
      if (e == npos) e = text_.size();
      if (!line(b, e)) return;
      if (e == text_.size()) return;
      b = e + 1;
    }
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& message) const {
    Lexer lex(text_, file_);  // counts lines and columns as the parser's errors do (BOM, UTF-8)
    while (lex.position() < offset) lex.advance();
    lex.fail(lex.location(), message);
  }

  // The line [b, e). Returns false where the lexer will stop with an error of its own (an unterminated
  // string): what follows could only be checked with a guess at what was meant.
  bool line(std::size_t b, std::size_t e) {
    std::size_t i = b;
    if (comment_) {
      const std::size_t end = find_before(text_, "*/", b, e);
      if (end == npos) return true;
      i = end + 2;
      comment_ = false;
    }
    // waLBerla's reading of the line: cut at `cut`, its comment starts at `open` (both npos if none).
    const std::size_t cut = find_before(text_, "//", i, e);
    const std::size_t limit = cut == npos ? e : cut;
    const std::size_t open = find_before(text_, "/*", i, limit);

    // povstream's reading, character by character, compared with it.
    for (std::size_t k = i; k < e;) {
      if (k == cut) {
        scheme_before(i, cut, e);
        return true;  // both drop the rest of the line
      }
      const char c = text_[k];
      if (c == '/' && k + 1 < e && text_[k + 1] == '*') {
        if (k != open)
          fail(k,
               "second '/*' on this line: waLBerla removes only the first /* */ of a line and would read "
               "this one as text; put this comment on a line of its own, or use a '//' comment at the end "
               "of the line");
        const std::size_t close = find_before(text_, "*/", k + 2, e);
        if (close == npos) {
          comment_ = true;  // both read on into the next lines
          return true;
        }
        if (close + 2 > limit)
          fail(cut,
               "'//' inside a /* */ comment: waLBerla cuts every line at its first '//' before it looks "
               "for '*/', so for it this comment would not end on this line but swallow the lines up to "
               "the next '*/'; remove the '//' from the comment, or end the comment before it");
        k = close + 2;
        continue;
      }
      if (c == '"') {
        const std::size_t end = string_end(k, e);
        if (end == npos) return false;
        if (cut != npos && cut > k && cut < end)
          fail(cut,
               "'//' inside a quoted string: waLBerla cuts every line at its first '//', even inside "
               "quotes, and would lose the rest of this line; remove the '//' from the string" +
                   key_hint(b, k));
        if (open != npos && open > k && open < end)
          fail(open,
               "'/*' inside a quoted string: waLBerla starts a comment at '/*' even inside quotes "
               "and would not read the rest of the string; remove the '/*' from the string" +
                   key_hint(b, k));
        k = end + 1;
        continue;
      }
      ++k;
    }
    return true;
  }

  // The closing quote of the string opening at `k` (escapes as the lexer reads them), npos if the line
  // ends first.
  std::size_t string_end(std::size_t k, std::size_t e) const {
    for (std::size_t j = k + 1; j < e; ++j) {
      if (text_[j] == '\\' && j + 1 < e) {
        ++j;
      } else if (text_[j] == '"') {
        return j;
      }
    }
    return npos;
  }

  // A `//` in code right after `scheme:` (an endpoint, a URL) is cut there by waLBerla.
  void scheme_before(std::size_t i, std::size_t cut, std::size_t e) const {
    if (cut == i || text_[cut - 1] != ':') return;
    std::size_t s = cut - 1;
    while (s > i && (std::isalnum(static_cast<unsigned char>(text_[s - 1])) || text_[s - 1] == '+' ||
                     text_[s - 1] == '-' || text_[s - 1] == '.'))
      --s;
    const std::string_view scheme = text_.substr(s, cut - 1 - s);
    if (scheme.empty() || !std::isalpha(static_cast<unsigned char>(scheme[0]))) return;
    // The rest of the value as written, to show it without "//".
    std::size_t r = cut + 2;
    while (r < e && !is_blank(text_[r]) && text_[r] != ';' && text_[r] != '}' && text_[r] != '"') ++r;
    const std::string rest(text_.substr(cut + 2, r - cut - 2));
    const std::string read = std::string(scheme) + ":";
    std::string message = "waLBerla cuts every line at its first '//', so it would read '" + read +
                          "' here and lose the rest of the line";
    if (is_zmq_transport(scheme))
      message += "; write the endpoint without '//': " + read + (rest.empty() ? "ADDRESS" : rest) +
                 " (povstream adds the '//')";
    else
      message += "; write the value without '//'";
    fail(cut, message);
  }

  // For a string that is the value of `server_key`: a CURVE key can travel in the environment instead.
  std::string key_hint(std::size_t b, std::size_t quote) const {
    std::string before;  // the line up to the quote, blanks left out, canonical
    for (std::size_t j = b; j < quote; ++j)
      if (!is_blank(text_[j])) before += text_[j];
    before = canonical_name(before);
    const std::string name = "serverkey";
    if (before.size() < name.size() || before.compare(before.size() - name.size(), name.size(), name) != 0)
      return "";
    return " (a CURVE key with it cannot be written in a parameter file: give it in $POVSTREAM_SERVER_KEY, "
           "or make another key pair with povstream keygen)";
  }

  std::string_view text_;
  const std::string& file_;
  bool comment_ = false;  // inside a /* comment at the start of the line
};

}  // namespace

void check_walberla_comments(std::string_view text, const std::string& file) {
  Checker(text, file).run();
}

}  // namespace povstream::config::detail
