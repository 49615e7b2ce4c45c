// A small validating JSON scanner for the trajectory documents the controller receives
// (private to the link stage): the DOM parse is too slow for the upload's budget
// (docs/protocol.md). Pull style and allocation-free on the hot path: strings without
// escapes are views into the text, numbers go through std::from_chars (exact, round-trips
// with nlohmann's dump), any value can be skipped with its syntax checked. RFC 8259
// grammar; nesting deeper than jsonio::kMaxDepth is refused (bounded recursion).
// Errors, worded as every reader's (common/json_rules.hpp): InputError "<name>: byte
// <offset>: <what>" (syntax) or "<name>: <path>: <what>".
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <string>
#include <string_view>

#include "aimpath/core/error.hpp"
#include "common/json_rules.hpp"

namespace aimpath::link::detail {

class JsonScanner {
 public:
  static constexpr int kMaxDepth = jsonio::kMaxDepth;

  JsonScanner(std::string_view text, std::string_view name) : text_(text), name_(name) {}

  std::size_t offset() const { return at_; }
  void seek(std::size_t offset) { at_ = offset; }
  const std::string& name() const { return name_; }

  [[noreturn]] void fail_at(const std::string& what) const { jsonio::fail_at_byte(name_, at_, what); }
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    jsonio::fail(name_, where, what);
  }
  /// Fails "expected <what>, found <the next value's kind>" (json_rules' words: "a string",
  /// "an array of 2", …); a syntax error in that value is reported instead.
  [[noreturn]] void fail_expected(const std::string& where, std::string_view what) {
    const std::size_t start = offset();
    const std::string found = kind();
    seek(start);
    fail(where, jsonio::expected(what, found));
  }

  /// What the next value is, in json_rules' words; moves past it.
  std::string kind() {
    switch (peek()) {
      case '"': string(); return "a string";
      case '{': skip(); return "an object";
      case '[': {
        std::size_t n = 0;
        array([&](std::size_t) { skip(1); ++n; });
        return jsonio::array_of(n);
      }
      case 't': case 'f': skip(); return "a boolean";
      case 'n': skip(); return "null";
      default: skip(); return "a number";
    }
  }

  void ws() {
    while (at_ < text_.size()) {
      const char c = text_[at_];
      if (c != ' ' && c != '\n' && c != '\r' && c != '\t') return;
      ++at_;
    }
  }
  /// The next non-blank character without consuming it ('\0' at the end).
  char peek() {
    ws();
    return at_ < text_.size() ? text_[at_] : '\0';
  }
  bool consume(char c) {
    if (peek() != c) return false;
    ++at_;
    return true;
  }
  void expect(char c) {
    if (!consume(c)) fail_at(std::string("expected '") + c + "'");
  }

  /// Iterates an object's members: on_member(key) must consume the value.
  template <typename F>
  void object(F&& on_member) {
    expect('{');
    if (consume('}')) return;
    for (;;) {
      if (peek() != '"') fail_at("expected a member name");
      const std::string key(string());
      expect(':');
      on_member(std::string_view(key));
      if (consume(',')) continue;
      expect('}');
      return;
    }
  }
  /// Same, without copying the key: it is a view into the text or the scratch buffer
  /// (valid until the next string()); fine when on_member only compares it.
  template <typename F>
  void object_view(F&& on_member) {
    expect('{');
    if (consume('}')) return;
    for (;;) {
      if (peek() != '"') fail_at("expected a member name");
      const std::string_view key = string();
      expect(':');
      on_member(key);
      if (consume(',')) continue;
      expect('}');
      return;
    }
  }
  /// Iterates an array's elements: on_element(index) must consume the element.
  template <typename F>
  void array(F&& on_element) {
    expect('[');
    if (consume(']')) return;
    for (std::size_t i = 0;; ++i) {
      on_element(i);
      if (consume(',')) continue;
      expect(']');
      return;
    }
  }

  /// A string (the opening quote next). Escapes decoded (\uXXXX to UTF-8).
  std::string_view string() {
    expect('"');
    const std::size_t start = at_;
    while (at_ < text_.size()) {
      const char c = text_[at_];
      if (c == '"') return text_.substr(start, at_++ - start);
      if (c == '\\') return string_with_escapes(start);
      if (static_cast<unsigned char>(c) < 0x20) fail_at("control character in a string");
      ++at_;
    }
    fail_at("unterminated string");
  }

  bool is_number_next() {
    const char c = peek();
    return c == '-' || (c >= '0' && c <= '9');
  }

  /// A number token parsed exactly; where names it in the message if it is not a number
  /// or not finite (1e999). Underflow gives what strtod gives (0 or a subnormal), as a
  /// DOM parser built on strtod does.
  double number(const std::string& where) {
    return number_at([&] { return where; });
  }
  /// The same, where() called only to build the message (no string on the hot path).
  template <typename Where>
  double number_at(Where&& where) {
    return number_at(where, [] { return std::string(jsonio::kNotFinite); });
  }
  /// The same, not_finite() the message for a value beyond double's range (1e999).
  template <typename Where, typename NotFinite>
  double number_at(Where&& where, NotFinite&& not_finite) {
    if (!is_number_next()) fail_expected(where(), "a number");
    const std::size_t start = token();
    double v = 0.0;
    const auto [end, ec] = std::from_chars(text_.data() + start, text_.data() + at_, v);
    if (ec == std::errc::result_out_of_range) {
      const std::string copy(text_.substr(start, at_ - start));
      v = std::strtod(copy.c_str(), nullptr);
      if (!std::isfinite(v)) fail(where(), not_finite());
      return v;
    }
    if (ec != std::errc() || end != text_.data() + at_) fail(where(), not_finite());
    return v;
  }

 private:
  // Checks the number grammar from the current position; returns its start.
  std::size_t token() {
    const std::size_t start = at_;
    if (text_[at_] == '-') ++at_;
    if (at_ < text_.size() && text_[at_] == '0') {
      ++at_;
    } else if (!digits()) {
      fail_at("bad number");
    }
    if (at_ < text_.size() && text_[at_] == '.') {
      ++at_;
      if (!digits()) fail_at("bad number");
    }
    if (at_ < text_.size() && (text_[at_] == 'e' || text_[at_] == 'E')) {
      ++at_;
      if (at_ < text_.size() && (text_[at_] == '+' || text_[at_] == '-')) ++at_;
      if (!digits()) fail_at("bad number");
    }
    return start;
  }

 public:

  /// Skips any value, checking its syntax.
  void skip(int depth = 0) {
    if (depth > kMaxDepth) fail_at("nesting deeper than " + std::to_string(kMaxDepth));
    const char c = peek();
    switch (c) {
      case '{': object_view([&](std::string_view) { skip(depth + 1); }); return;
      case '[': array([&](std::size_t) { skip(depth + 1); }); return;
      case '"': string(); return;
      case 't': literal("true"); return;
      case 'f': literal("false"); return;
      case 'n': literal("null"); return;
      default:
        if (is_number_next()) {
          token();  // any magnitude: a value nobody reads is not judged
          return;
        }
        fail_at(c == '\0' ? "unexpected end of text" : "unexpected character");
    }
  }

  /// Moves past an array or object (the next character '[' or '{') by matching brackets
  /// outside strings, without judging what is inside: a fast pass over a value that is
  /// parsed (and so validated) later; the caller must check that parse ends at the same
  /// offset. Fails only on an unterminated value. Returns the number of commas directly
  /// inside it plus one (the element count of a well-formed non-empty array: a size hint
  /// for what the later parse stores, never trusted beyond that).
  std::size_t fast_skip() {
    if (peek() != '[' && peek() != '{') fail_at("expected an array or object");
    std::size_t depth = 0, commas = 0;
    for (; at_ < text_.size(); ++at_) {
      const char c = text_[at_];
      if (c == '"') {
        for (++at_; at_ < text_.size() && text_[at_] != '"'; ++at_)
          if (text_[at_] == '\\') ++at_;
        if (at_ >= text_.size()) break;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if (c == ']' || c == '}') {
        if (--depth == 0) {
          ++at_;
          return commas + 1;
        }
      } else if (c == ',' && depth == 1) {
        ++commas;
      }
    }
    fail_at("unterminated value");
  }

  /// Only blanks may follow the top-level value.
  void end() {
    if (peek() != '\0') fail_at("unexpected text after the document");
  }

 private:
  bool digits() {
    const std::size_t start = at_;
    while (at_ < text_.size() && text_[at_] >= '0' && text_[at_] <= '9') ++at_;
    return at_ > start;
  }
  void literal(std::string_view word) {
    if (text_.substr(at_, word.size()) != word) fail_at("unexpected character");
    at_ += word.size();
  }
  unsigned hex4() {
    if (at_ + 4 > text_.size()) fail_at("bad \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = text_[at_++];
      v <<= 4;
      if (c >= '0' && c <= '9') v |= static_cast<unsigned>(c - '0');
      else if (c >= 'a' && c <= 'f') v |= static_cast<unsigned>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= static_cast<unsigned>(c - 'A' + 10);
      else fail_at("bad \\u escape");
    }
    return v;
  }
  void utf8(unsigned cp) {
    if (cp < 0x80) {
      scratch_ += static_cast<char>(cp);
    } else if (cp < 0x800) {
      scratch_ += static_cast<char>(0xC0 | (cp >> 6));
      scratch_ += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      scratch_ += static_cast<char>(0xE0 | (cp >> 12));
      scratch_ += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      scratch_ += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      scratch_ += static_cast<char>(0xF0 | (cp >> 18));
      scratch_ += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      scratch_ += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      scratch_ += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  std::string_view string_with_escapes(std::size_t start) {
    scratch_.assign(text_.data() + start, at_ - start);
    while (at_ < text_.size()) {
      const char c = text_[at_++];
      if (c == '"') return scratch_;
      if (static_cast<unsigned char>(c) < 0x20) fail_at("control character in a string");
      if (c != '\\') {
        scratch_ += c;
        continue;
      }
      if (at_ >= text_.size()) break;
      const char e = text_[at_++];
      switch (e) {
        case '"': scratch_ += '"'; break;
        case '\\': scratch_ += '\\'; break;
        case '/': scratch_ += '/'; break;
        case 'b': scratch_ += '\b'; break;
        case 'f': scratch_ += '\f'; break;
        case 'n': scratch_ += '\n'; break;
        case 'r': scratch_ += '\r'; break;
        case 't': scratch_ += '\t'; break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {  // a surrogate pair
            if (text_.substr(at_, 2) != "\\u") fail_at("unpaired surrogate");
            at_ += 2;
            const unsigned low = hex4();
            if (low < 0xDC00 || low > 0xDFFF) fail_at("unpaired surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            fail_at("unpaired surrogate");
          }
          utf8(cp);
          break;
        }
        default: fail_at("bad escape");
      }
    }
    fail_at("unterminated string");
  }

  std::string_view text_;
  std::string name_;
  std::size_t at_ = 0;
  std::string scratch_;
};

}  // namespace aimpath::link::detail
