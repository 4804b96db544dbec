#include "core/params.h"

#include <optional>
#include <utility>

namespace omni::robot {

namespace {

std::string join(std::string_view path, std::string_view key) {
  if (path.empty()) return std::string(key);
  return std::string(path) + "." + std::string(key);
}

std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "nothing";
}

// An absent section (a missing key's node, which yaml-cpp marks invalid: IsNull() and
// assignment to it throw) or a null one becomes an empty mapping.
YAML::Node mapping_or_empty(YAML::Node node) {
  if (!node.IsDefined() || node.IsNull()) return YAML::Node(YAML::NodeType::Map);
  return node;
}

}  // namespace

Params::Params(YAML::Node node, std::string path)
    : node_(mapping_or_empty(std::move(node))), path_(std::move(path)),
      read_(std::make_shared<std::set<std::string, std::less<>>>()) {
  if (!node_.IsMap()) {
    throw ConfigError((path_.empty() ? std::string("config") : path_) + ": expected a mapping, got " + describe(node_));
  }
}

std::string Params::key_path(std::string_view key) const { return join(path_, key); }

bool Params::has(std::string_view key) const {
  const YAML::Node n = node_[std::string(key)];
  return n.IsDefined() && !n.IsNull();
}

YAML::Node Params::get(std::string_view key) const {
  read_->insert(std::string(key));
  return node_[std::string(key)];
}

void Params::fail(std::string_view key, const std::string& problem) const {
  throw ConfigError(key_path(key) + ": " + problem);
}

template <typename T>
T Params::scalar(std::string_view key, const char* what) const {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, std::string("missing (expected ") + what + ")");
  if (!n.IsScalar()) fail(key, std::string("expected ") + what + ", got " + describe(n));
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(key, std::string("expected ") + what + ", got " + describe(n));
  }
}

std::string Params::string(std::string_view key) const { return scalar<std::string>(key, "a string"); }
std::string Params::string(std::string_view key, const std::string& fallback) const {
  return has(key) ? string(key) : (get(key), fallback);
}
double Params::number(std::string_view key) const { return scalar<double>(key, "a number"); }
double Params::number(std::string_view key, double fallback) const {
  return has(key) ? number(key) : (get(key), fallback);
}
std::int64_t Params::integer(std::string_view key) const { return scalar<std::int64_t>(key, "an integer"); }
std::int64_t Params::integer(std::string_view key, std::int64_t fallback) const {
  return has(key) ? integer(key) : (get(key), fallback);
}
bool Params::flag(std::string_view key, bool fallback) const {
  return has(key) ? scalar<bool>(key, "true or false") : (get(key), fallback);
}

std::vector<double> Params::numbers(std::string_view key) const {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing (expected a list of numbers)");
  if (!n.IsSequence()) fail(key, "expected a list of numbers, got " + describe(n));
  std::vector<double> values;
  for (std::size_t i = 0; i < n.size(); ++i) {
    try {
      values.push_back(n[i].as<double>());
    } catch (const YAML::Exception&) {
      fail(key, "element " + std::to_string(i) + " is not a number: " + describe(n[i]));
    }
  }
  return values;
}
std::vector<double> Params::numbers(std::string_view key, const std::vector<double>& fallback) const {
  return has(key) ? numbers(key) : (get(key), fallback);
}

std::vector<std::string> Params::strings(std::string_view key, const std::vector<std::string>& fallback) const {
  if (!has(key)) return get(key), fallback;
  const YAML::Node n = get(key);
  if (!n.IsSequence()) fail(key, "expected a list of strings, got " + describe(n));
  std::vector<std::string> values;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar()) fail(key, "element " + std::to_string(i) + " is not a string");
    values.push_back(n[i].Scalar());
  }
  return values;
}

std::string Params::choice(std::string_view key, const std::vector<std::string>& choices,
                           const std::string& fallback) const {
  const std::string value = string(key, fallback);
  for (const std::string& c : choices) {
    if (c == value) return value;
  }
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "'" + value + "' is not one of: " + list);
}

Params Params::child(std::string_view key) const { return Params(get(key), key_path(key)); }

std::vector<Params> Params::list(std::string_view key) const {
  const YAML::Node n = get(key);
  std::vector<Params> items;
  if (!n.IsDefined() || n.IsNull()) return items;
  if (!n.IsSequence()) fail(key, "expected a list, got " + describe(n));
  for (std::size_t i = 0; i < n.size(); ++i) {
    items.emplace_back(n[i], key_path(key) + "[" + std::to_string(i) + "]");
  }
  return items;
}

void Params::reject_unknown() const {
  std::string unknown;
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (!read_->contains(key)) unknown += (unknown.empty() ? "" : ", ") + key_path(key);
  }
  if (!unknown.empty()) throw ConfigError("unknown config key(s): " + unknown);
}

void apply_override(YAML::Node& root, std::string_view assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError("--set '" + std::string(assignment) + "': expected key.path=value");
  }
  const std::string path(assignment.substr(0, eq));
  YAML::Node value;
  try {
    value = YAML::Load(std::string(assignment.substr(eq + 1)));
  } catch (const YAML::Exception& e) {
    throw ConfigError("--set " + path + ": value does not parse: " + e.msg);
  }
  // yaml-cpp nodes are handles: walk with fresh handles so `root` itself is not rebound.
  std::vector<YAML::Node> chain{root};
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    // "limbs[0]": an element of an existing list.
    std::optional<std::size_t> index;
    if (const std::size_t bracket = key.find('['); bracket != std::string::npos) {
      const std::string digits = key.substr(bracket + 1, key.size() - bracket - 2);
      if (key.back() != ']' || digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
          digits.size() > 6) {
        throw ConfigError("--set " + path + ": '" + key + "' is not key or key[index]");
      }
      index = std::stoul(digits);
      key.resize(bracket);
    }
    if (key.empty()) throw ConfigError("--set " + path + ": empty key in the path");
    YAML::Node parent = chain.back();
    if (!parent.IsMap() && parent.IsDefined() && !parent.IsNull()) {
      throw ConfigError("--set " + path + ": '" + key + "' is below a value that is not a mapping");
    }
    const bool last = dot == std::string::npos;
    if (index) {
      YAML::Node list = parent[key];
      if (!list.IsSequence() || *index >= list.size()) {
        throw ConfigError("--set " + path + ": " + key + " has no element " + std::to_string(*index));
      }
      if (last) {
        list[*index] = value;
        return;
      }
      chain.push_back(list[*index]);
    } else {
      if (last) {
        parent[key] = value;
        return;
      }
      if (!parent[key].IsDefined() || parent[key].IsNull()) parent[key] = YAML::Node(YAML::NodeType::Map);
      chain.push_back(parent[key]);
    }
    start = dot + 1;
  }
}

}  // namespace omni::robot
