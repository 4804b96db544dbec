// The task interpreter's small text helpers: a list for a message, trimming, ASCII lower
// case, one line.
#pragma once

#include <cctype>
#include <string>
#include <vector>

namespace omni::robot {

// "a, b, c"
inline std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& item : items) s += (s.empty() ? "" : ", ") + item;
  return s;
}

// `text` without leading and trailing blanks (space, tab, CR, LF).
inline std::string trimmed(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

// `text` with its ASCII letters in lower case (other bytes as they are).
inline std::string lower_ascii(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// `text` with every control character (a newline, a tab) as a space: fit for one printed line.
inline std::string single_line(std::string text) {
  for (char& c : text) c = std::iscntrl(static_cast<unsigned char>(c)) ? ' ' : c;
  return text;
}

}  // namespace omni::robot
