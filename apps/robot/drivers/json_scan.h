// A small strict JSON reader for the few device messages the drivers parse (the Realman
// controller's replies and UDP pushes). It reads in place over a string_view and never
// allocates, so parsing a reply inside the command loop costs no heap traffic; every
// function answers "absent / wrong type" with nullopt, never by throwing or reading past
// the text. valid() is the gate: call the accessors only on text it accepted.
//
// Grammar: RFC 8259 values, nesting at most kMaxDepth deep. Not checked: that strings are
// well-formed UTF-8 (bytes >= 0x80 are accepted as they come; the drivers compare ASCII).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace omni::robot::json {

constexpr int kMaxDepth = 32;

// `text` is exactly one JSON value, optionally surrounded by whitespace.
bool valid(std::string_view text);

// The raw text of member `key` of the object `object` (first occurrence), nullopt when
// `object` is not an object or has no such member. Keys are compared as written (escapes
// are not decoded; the protocols use plain ASCII keys).
std::optional<std::string_view> member(std::string_view object, std::string_view key);

// An integer literal (no fraction, no exponent) that fits int64.
std::optional<std::int64_t> integer(std::string_view value);
std::optional<bool> boolean(std::string_view value);
// The characters between the quotes of a string value, escapes left as written.
std::optional<std::string_view> string(std::string_view value);
// An array of integers into `out`: the element count; nullopt when it is not such an array
// or has more than out.size() elements.
std::optional<std::size_t> integers(std::string_view array, std::span<std::int64_t> out);

}  // namespace omni::robot::json
