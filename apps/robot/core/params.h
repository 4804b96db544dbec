// Typed, checked reading of one mapping of the YAML config. Every error names the full key
// ("robot.limbs[0].port: expected an integer, got 'x'") so a user can find the line; keys
// nobody read are reported too (reject_unknown), which catches typos.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "omni/error.h"

namespace omni::robot {

// A configuration problem: the message starts with the key path.
class ConfigError : public omni::Error {
 public:
  using omni::Error::Error;
};

class Params {
 public:
  // `node` must be a mapping (or null: an empty section); `path` is its key path ("" = root).
  Params(YAML::Node node, std::string path);

  const std::string& path() const { return path_; }
  // "robot.port" for key "port" of section "robot".
  std::string key_path(std::string_view key) const;
  bool has(std::string_view key) const;

  std::string string(std::string_view key) const;
  std::string string(std::string_view key, const std::string& fallback) const;
  double number(std::string_view key) const;
  double number(std::string_view key, double fallback) const;
  std::int64_t integer(std::string_view key) const;
  std::int64_t integer(std::string_view key, std::int64_t fallback) const;
  bool flag(std::string_view key, bool fallback) const;
  std::vector<double> numbers(std::string_view key) const;
  std::vector<double> numbers(std::string_view key, const std::vector<double>& fallback) const;
  std::vector<std::string> strings(std::string_view key, const std::vector<std::string>& fallback) const;
  // One of `choices` (the message lists them).
  std::string choice(std::string_view key, const std::vector<std::string>& choices,
                     const std::string& fallback) const;

  // A nested mapping (an empty one if absent) and a sequence of mappings (empty if absent).
  Params child(std::string_view key) const;
  std::vector<Params> list(std::string_view key) const;

  // Throws ConfigError("<path.key>: <problem>").
  [[noreturn]] void fail(std::string_view key, const std::string& problem) const;
  // Throws ConfigError naming every key of this mapping that was never read.
  void reject_unknown() const;

 private:
  YAML::Node get(std::string_view key) const;  // marks the key as read
  template <typename T>
  T scalar(std::string_view key, const char* what) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<std::set<std::string, std::less<>>> read_;
};

// Applies one `--set key.path=value` override to the config tree: the value is parsed as
// YAML ("3", "0.5", "[1, 2]", "text"); missing mappings on the path are created; "key[i]"
// names element i of an existing list ("robot.limbs[0].port=9000"). Throws ConfigError for
// an assignment without '=', a path through a non-mapping or a missing list element.
void apply_override(YAML::Node& root, std::string_view assignment);

}  // namespace omni::robot
