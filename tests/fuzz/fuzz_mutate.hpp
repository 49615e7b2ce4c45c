// Seeded mutations of a valid input for the fuzz tests: byte flips, truncation, a number
// replaced by a hostile one (huge, tiny, beyond int64, nan, a thousand digits), deleted and
// repeated ranges, and deep nesting for the nested syntaxes (JSON, XML). One to three of
// them per case; the description says which, to read a failing case again.
#pragma once

#include <cstddef>
#include <random>
#include <string>
#include <string_view>

namespace aimpath::fuzz {

enum class Syntax { kText, kBinary, kJson, kXml };

struct Mutation {
  std::string bytes;
  std::string description;
};

inline std::size_t pick(std::mt19937_64& rng, std::size_t n) { return n == 0 ? 0 : rng() % n; }

inline bool is_number_char(char c) {
  return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E';
}

// Replaces the number token around a random digit with text; false if there is no digit.
inline bool replace_number(std::string& s, std::mt19937_64& rng, const std::string& text, std::size_t limit) {
  const std::size_t n = std::min(limit, s.size());
  for (int tries = 0; tries < 64 && n > 0; ++tries) {
    std::size_t at = pick(rng, n);
    if (s[at] < '0' || s[at] > '9') continue;
    std::size_t begin = at, end = at;
    while (begin > 0 && is_number_char(s[begin - 1])) --begin;
    while (end < s.size() && is_number_char(s[end])) ++end;
    s.replace(begin, end - begin, text);
    return true;
  }
  return false;
}

inline Mutation mutate(const std::string& seed, Syntax syntax, std::mt19937_64& rng) {
  static const char* const kNumbers[] = {"1e308",      "-1e308", "1e-320", "5e-324", "nan",      "inf",
                                         "-inf",       "0",      "-0",     "-1",     "4294967296",
                                         "9223372036854775808", "-9223372036854775809", "18446744073709551616",
                                         "1000000000000", "0x10", "1e", "--1", "1.2.3"};
  Mutation m{seed, ""};
  std::string& s = m.bytes;
  const int ops = 1 + static_cast<int>(pick(rng, 3));
  for (int op = 0; op < ops; ++op) {
    const std::size_t kind = pick(rng, syntax == Syntax::kJson || syntax == Syntax::kXml ? 8 : 7);
    switch (kind) {
      case 0: {  // flip bytes
        const std::size_t flips = 1 + pick(rng, 8);
        for (std::size_t i = 0; i < flips && !s.empty(); ++i) s[pick(rng, s.size())] = static_cast<char>(rng());
        m.description += "flip " + std::to_string(flips) + " bytes; ";
        break;
      }
      case 1: {  // truncate
        const std::size_t at = pick(rng, s.size() + 1);
        s.resize(at);
        m.description += "truncate at " + std::to_string(at) + "; ";
        break;
      }
      case 2:
      case 3: {  // a hostile number (case 3: in the first 600 bytes, where headers and counts are)
        std::string number = kNumbers[pick(rng, std::size(kNumbers))];
        if (pick(rng, 8) == 0) number = std::string(1000, '9');
        const bool done = replace_number(s, rng, number, kind == 3 ? 600 : s.size());
        m.description += (done ? "number " : "no number for ") + number.substr(0, 24) + "; ";
        break;
      }
      case 4: {  // delete a range
        const std::size_t at = pick(rng, s.size() + 1);
        const std::size_t len = std::min(s.size() - at, 1 + pick(rng, 64));
        s.erase(at, len);
        m.description += "delete " + std::to_string(len) + " at " + std::to_string(at) + "; ";
        break;
      }
      case 5: {  // repeat a range
        const std::size_t at = pick(rng, s.size() + 1);
        const std::size_t len = std::min(s.size() - at, 1 + pick(rng, 512));
        const std::size_t times = 1 + pick(rng, 16);
        const std::string chunk = s.substr(at, len);
        for (std::size_t t = 0; t < times; ++t) s.insert(at, chunk);
        m.description += "repeat " + std::to_string(len) + " bytes x" + std::to_string(times) + "; ";
        break;
      }
      case 6: {  // random bytes inserted
        const std::size_t at = pick(rng, s.size() + 1);
        std::string junk(1 + pick(rng, 32), '\0');
        for (char& c : junk) c = static_cast<char>(rng());
        s.insert(at, junk);
        m.description += "insert " + std::to_string(junk.size()) + " random bytes; ";
        break;
      }
      default: {  // deep nesting where a value may start
        const std::size_t depth = 1000 + pick(rng, 100000);
        std::string open, close;
        for (std::size_t i = 0; i < depth; ++i) {
          open += syntax == Syntax::kJson ? (i % 2 ? "[" : "{\"a\":") : "<a>";
        }
        if (pick(rng, 2) == 0)
          for (std::size_t i = depth; i-- > 0;) close += syntax == Syntax::kJson ? (i % 2 ? "]" : "}") : "</a>";
        std::size_t at = pick(rng, s.size() + 1);
        const char mark = syntax == Syntax::kJson ? ':' : '>';
        const std::size_t found = s.find(mark, at);
        if (found != std::string::npos) at = found + 1;
        s.insert(at, open + close);
        m.description += "nest " + std::to_string(depth) + (close.empty() ? " unclosed; " : " closed; ");
        break;
      }
    }
  }
  return m;
}

}  // namespace aimpath::fuzz
