#include "drivers/json_scan.h"

#include <limits>

namespace omni::robot::json {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_hex(char c) { return is_digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }

// A cursor over the text; every scan_* advances past one syntactic element or returns false.
struct Cursor {
  std::string_view text;
  std::size_t at = 0;

  bool done() const { return at >= text.size(); }
  char peek() const { return done() ? '\0' : text[at]; }
  void skip_space() {
    while (!done() && is_space(text[at])) ++at;
  }
  bool take(char c) {
    if (peek() != c || done()) return false;
    ++at;
    return true;
  }
  bool take_word(std::string_view word) {
    if (text.substr(at, word.size()) != word) return false;
    at += word.size();
    return true;
  }

  bool scan_string() {
    if (!take('"')) return false;
    while (!done()) {
      const char c = text[at++];
      if (c == '"') return true;
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c != '\\') continue;
      if (done()) return false;
      const char e = text[at++];
      if (e == 'u') {
        for (int i = 0; i < 4; ++i) {
          if (done() || !is_hex(text[at])) return false;
          ++at;
        }
      } else if (e != '"' && e != '\\' && e != '/' && e != 'b' && e != 'f' && e != 'n' && e != 'r' && e != 't') {
        return false;
      }
    }
    return false;
  }

  bool scan_digits() {
    const std::size_t start = at;
    while (!done() && is_digit(text[at])) ++at;
    return at > start;
  }

  bool scan_number() {
    take('-');
    if (take('0')) {
      if (is_digit(peek()) && !done()) return false;  // no leading zeros
    } else if (!scan_digits()) {
      return false;
    }
    if (take('.') && !scan_digits()) return false;
    if (peek() == 'e' || peek() == 'E') {
      ++at;
      if (peek() == '+' || peek() == '-') ++at;
      if (!scan_digits()) return false;
    }
    return true;
  }

  bool scan_value(int depth) {
    if (depth > kMaxDepth) return false;
    skip_space();
    switch (peek()) {
      case '{': {
        ++at;
        skip_space();
        if (take('}')) return true;
        while (true) {
          skip_space();
          if (!scan_string()) return false;
          skip_space();
          if (!take(':')) return false;
          if (!scan_value(depth + 1)) return false;
          skip_space();
          if (take('}')) return true;
          if (!take(',')) return false;
        }
      }
      case '[': {
        ++at;
        skip_space();
        if (take(']')) return true;
        while (true) {
          if (!scan_value(depth + 1)) return false;
          skip_space();
          if (take(']')) return true;
          if (!take(',')) return false;
        }
      }
      case '"':
        return scan_string();
      case 't':
        return take_word("true");
      case 'f':
        return take_word("false");
      case 'n':
        return take_word("null");
      default:
        if (done()) return false;
        return scan_number();
    }
  }
};

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

}  // namespace

bool valid(std::string_view text) {
  Cursor cursor{text};
  if (!cursor.scan_value(0)) return false;
  cursor.skip_space();
  return cursor.done();
}

std::optional<std::string_view> member(std::string_view object, std::string_view key) {
  Cursor cursor{object};
  cursor.skip_space();
  if (!cursor.take('{')) return std::nullopt;
  cursor.skip_space();
  if (cursor.take('}')) return std::nullopt;
  while (true) {
    cursor.skip_space();
    const std::size_t key_start = cursor.at;
    if (!cursor.scan_string()) return std::nullopt;
    const std::string_view this_key = object.substr(key_start + 1, cursor.at - key_start - 2);
    cursor.skip_space();
    if (!cursor.take(':')) return std::nullopt;
    cursor.skip_space();
    const std::size_t value_start = cursor.at;
    if (!cursor.scan_value(1)) return std::nullopt;
    if (this_key == key) return object.substr(value_start, cursor.at - value_start);
    cursor.skip_space();
    if (!cursor.take(',')) return std::nullopt;  // '}' (end) or malformed: not found either way
  }
}

std::optional<std::int64_t> integer(std::string_view value) {
  value = trimmed(value);
  Cursor cursor{value};
  if (!cursor.scan_number() || !cursor.done()) return std::nullopt;
  bool negative = false;
  std::size_t i = 0;
  if (value[0] == '-') {
    negative = true;
    i = 1;
  }
  // Magnitudes accumulate as unsigned so that INT64_MIN is representable.
  std::uint64_t magnitude = 0;
  const std::uint64_t limit = negative ? std::uint64_t{1} << 63 : (std::uint64_t{1} << 63) - 1;
  for (; i < value.size(); ++i) {
    if (!is_digit(value[i])) return std::nullopt;  // fraction or exponent
    const std::uint64_t digit = static_cast<std::uint64_t>(value[i] - '0');
    if (magnitude > (limit - digit) / 10) return std::nullopt;
    magnitude = magnitude * 10 + digit;
  }
  if (negative) return magnitude == (std::uint64_t{1} << 63) ? std::numeric_limits<std::int64_t>::min()
                                                              : -static_cast<std::int64_t>(magnitude);
  return static_cast<std::int64_t>(magnitude);
}

std::optional<bool> boolean(std::string_view value) {
  value = trimmed(value);
  if (value == "true") return true;
  if (value == "false") return false;
  return std::nullopt;
}

std::optional<std::string_view> string(std::string_view value) {
  value = trimmed(value);
  Cursor cursor{value};
  if (!cursor.scan_string() || !cursor.done()) return std::nullopt;
  return value.substr(1, value.size() - 2);
}

std::optional<std::size_t> integers(std::string_view array, std::span<std::int64_t> out) {
  Cursor cursor{array};
  cursor.skip_space();
  if (!cursor.take('[')) return std::nullopt;
  cursor.skip_space();
  std::size_t count = 0;
  if (cursor.take(']')) {
    cursor.skip_space();
    return cursor.done() ? std::optional<std::size_t>(0) : std::nullopt;
  }
  while (true) {
    cursor.skip_space();
    const std::size_t start = cursor.at;
    if (!cursor.scan_number()) return std::nullopt;
    const std::optional<std::int64_t> element = integer(array.substr(start, cursor.at - start));
    if (!element || count >= out.size()) return std::nullopt;
    out[count++] = *element;
    cursor.skip_space();
    if (cursor.take(']')) break;
    if (!cursor.take(',')) return std::nullopt;
  }
  cursor.skip_space();
  return cursor.done() ? std::optional<std::size_t>(count) : std::nullopt;
}

}  // namespace omni::robot::json
