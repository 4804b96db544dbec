// metadata_props -> graph::Metadata, with a small JSON reader for the lists an OmniAdapt
// export writes (Python's json.dumps: strings with \u escapes, numbers, NaN/Infinity, nested
// lists). Objects are not needed by any typed key and are refused there.
#include "metadata.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "omni/error.h"

namespace omni::onnx_import {
namespace {

struct Json {
  enum class Kind { kNumber, kString, kList } kind = Kind::kNumber;
  double number = 0;
  std::optional<int64_t> integer;  // set for a number written without fraction or exponent
  std::string text;
  std::vector<Json> items;
};

class JsonReader {
 public:
  explicit JsonReader(std::string_view text) : text_(text) {}

  Json read_document() {
    Json v = read_value(0);
    skip_space();
    if (pos_ != text_.size()) fail("unexpected text after the value");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 8;  // the typed keys nest two deep

  [[noreturn]] void fail(const std::string& what) const {
    throw Error("invalid JSON at offset " + std::to_string(pos_) + ": " + what);
  }
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' || text_[pos_] == '\r'))
      ++pos_;
  }
  bool take(std::string_view token) {
    if (text_.substr(pos_, token.size()) != token) return false;
    pos_ += token.size();
    return true;
  }

  Json read_value(int depth) {
    skip_space();
    if (pos_ >= text_.size()) fail("the text ends where a value should be");
    const char c = text_[pos_];
    if (c == '[') return read_list(depth);
    if (c == '"') return Json{Json::Kind::kString, 0, std::nullopt, read_string(), {}};
    if (c == '-' || (c >= '0' && c <= '9') || c == 'N' || c == 'I') return read_number();
    fail(std::string("unexpected '") + c + "' (expected a list, a string or a number)");
  }

  Json read_list(int depth) {
    if (depth >= kMaxDepth) fail("lists nest deeper than " + std::to_string(kMaxDepth));
    ++pos_;  // '['
    Json list{Json::Kind::kList, 0, std::nullopt, {}, {}};
    skip_space();
    if (take("]")) return list;
    while (true) {
      list.items.push_back(read_value(depth + 1));
      skip_space();
      if (take("]")) return list;
      if (!take(",")) fail("expected ',' or ']' in a list");
    }
  }

  // Python writes NaN, Infinity and -Infinity for non-finite floats.
  Json read_number() {
    Json v;
    if (take("NaN")) {
      v.number = std::numeric_limits<double>::quiet_NaN();
      return v;
    }
    const bool negative = take("-");
    if (take("Infinity")) {
      v.number = negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
      return v;
    }
    const size_t start = negative ? pos_ - 1 : pos_;
    bool integral = true;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '.' || c == 'e' || c == 'E') {
        integral = false;
      } else if (!(c >= '0' && c <= '9') && c != '+' && c != '-') {
        break;
      }
      ++pos_;
    }
    const char* first = text_.data() + start;
    const char* last = text_.data() + pos_;
    const auto [end, ec] = std::from_chars(first, last, v.number);
    if (ec != std::errc() || end != last) fail("'" + std::string(first, last) + "' is not a number");
    if (integral) {
      int64_t i = 0;
      const auto [iend, iec] = std::from_chars(first, last, i);
      if (iec == std::errc() && iend == last) v.integer = i;
    }
    return v;
  }

  void append_utf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  uint32_t read_hex4() {
    if (pos_ + 4 > text_.size()) fail("a \\u escape needs 4 hex digits");
    uint32_t v = 0;
    const auto [end, ec] = std::from_chars(text_.data() + pos_, text_.data() + pos_ + 4, v, 16);
    if (ec != std::errc() || end != text_.data() + pos_ + 4) fail("a \\u escape needs 4 hex digits");
    pos_ += 4;
    return v;
  }

  std::string read_string() {
    ++pos_;  // '"'
    std::string out;
    while (true) {
      if (pos_ >= text_.size()) fail("a string is not closed");
      const char c = text_[pos_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) fail("a control character inside a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) fail("a string ends in an escape");
      const char e = text_[pos_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          uint32_t cp = read_hex4();
          if (cp >= 0xD800 && cp < 0xDC00) {  // a surrogate pair
            if (!take("\\u")) fail("a high surrogate without its low half");
            const uint32_t low = read_hex4();
            if (low < 0xDC00 || low >= 0xE000) fail("a high surrogate without its low half");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp < 0xE000) {
            fail("a low surrogate without its high half");
          }
          append_utf8(out, cp);
          break;
        }
        default: fail(std::string("unknown escape '\\") + e + "'");
      }
    }
  }

  std::string_view text_;
  size_t pos_ = 0;
};

// How a known key of an OmniAdapt export (converters/torch/omniadapt/export.py) is typed.
enum class Typed { kInt, kFloat, kInts, kFloats, kStrings, kFloatRows };

struct TypedKey {
  std::string_view key;
  Typed type;
};

constexpr TypedKey kOmniAdaptKeys[] = {
    {"task_names", Typed::kStrings},   {"camera_names", Typed::kStrings},  {"outputs", Typed::kStrings},
    {"image_size", Typed::kInts},      {"feature_size", Typed::kInts},     {"image_mean", Typed::kFloats},
    {"image_std", Typed::kFloats},     {"state_mean", Typed::kFloats},     {"state_std", Typed::kFloats},
    {"action_mean", Typed::kFloats},   {"action_std", Typed::kFloats},     {"task_embeddings", Typed::kFloatRows},
    {"num_tasks", Typed::kInt},        {"embedding_dim", Typed::kInt},     {"num_views", Typed::kInt},
    {"state_dim", Typed::kInt},        {"action_dim", Typed::kInt},        {"chunk_size", Typed::kInt},
    {"d_model", Typed::kInt},          {"nhead", Typed::kInt},             {"num_encoder_layers", Typed::kInt},
    {"num_decoder_layers", Typed::kInt}, {"dabn_epsilon", Typed::kFloat},  {"dabn_momentum", Typed::kFloat},
};

const Json& list_of(const Json& v) {
  check(v.kind == Json::Kind::kList, "expected a JSON list");
  return v;
}
double number_of(const Json& v) {
  check(v.kind == Json::Kind::kNumber, "expected a number");
  return v.number;
}
int64_t integer_of(const Json& v) {
  check(v.kind == Json::Kind::kNumber && v.integer.has_value(), "expected an integer");
  return *v.integer;
}

graph::MetaValue typed_value(Typed type, const std::string& text) {
  const Json v = JsonReader(text).read_document();
  switch (type) {
    case Typed::kInt: return integer_of(v);
    case Typed::kFloat: return number_of(v);
    case Typed::kInts: {
      std::vector<int64_t> out;
      for (const Json& item : list_of(v).items) out.push_back(integer_of(item));
      return out;
    }
    case Typed::kFloats: {
      std::vector<double> out;
      for (const Json& item : list_of(v).items) out.push_back(number_of(item));
      return out;
    }
    case Typed::kStrings: {
      std::vector<std::string> out;
      for (const Json& item : list_of(v).items) {
        check(item.kind == Json::Kind::kString, "expected a list of strings");
        out.push_back(item.text);
      }
      return out;
    }
    case Typed::kFloatRows: {  // [[...], ...] of equal rows, flattened row-major
      std::vector<double> out;
      const Json& rows = list_of(v);
      for (const Json& row : rows.items) {
        check(row.kind == Json::Kind::kList && row.items.size() == rows.items[0].items.size(),
              "expected a list of equally long lists of numbers");
        for (const Json& item : row.items) out.push_back(number_of(item));
      }
      return out;
    }
  }
  throw Error("unknown metadata type");
}

const TypedKey* find_typed_key(std::string_view key) {
  for (const TypedKey& k : kOmniAdaptKeys) {
    if (k.key == key) return &k;
  }
  return nullptr;
}

}  // namespace

void copy_metadata_props(const onnx::ModelProto& model, graph::Metadata& metadata) {
  bool omniadapt = false;
  std::set<std::string, std::less<>> seen;
  for (const onnx::StringStringEntryProto& p : model.metadata_props()) {
    check(!p.key().empty(), "metadata_props has an entry without a key");
    check(seen.insert(p.key()).second, "metadata_props has the key '" + p.key() + "' twice");
    omniadapt = omniadapt || (p.key() == "omniadapt_metadata_version" && p.value() == "1");
  }
  const graph::Metadata own = metadata;  // the converter's keys keep their names
  for (const onnx::StringStringEntryProto& p : model.metadata_props()) {
    const std::string key = own.count(p.key()) ? "onnx_metadata." + p.key() : p.key();
    check(!metadata.count(key), "metadata_props key '" + p.key() + "' collides with '" + key + "'");
    const TypedKey* typed = omniadapt ? find_typed_key(p.key()) : nullptr;
    if (!typed) {
      metadata[key] = p.value();
      continue;
    }
    try {
      metadata[key] = typed_value(typed->type, p.value());
    } catch (const Error& e) {
      throw Error("metadata_props '" + p.key() + "' of an OmniAdapt export: " + e.what());
    }
  }
}

}  // namespace omni::onnx_import
