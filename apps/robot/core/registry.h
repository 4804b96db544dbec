// Name -> factory tables for the pluggable parts the config names (camera sources, robot
// limbs/drivers, segmenters). A part registers itself from its own file with a static
// Registration, so adding a driver touches no shared list. (The robot objects are linked as
// an object library, so every registration reaches the binary.)
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/params.h"

namespace omni::robot {

template <typename Factory>
class Registry {
 public:
  static Registry& instance() {
    static Registry registry;
    return registry;
  }

  void add(std::string name, Factory factory) { factories_.emplace(std::move(name), std::move(factory)); }

  // The factory for params.string(key); a ConfigError naming the key and the known names
  // otherwise.
  const Factory& find(const Params& params, std::string_view key) const {
    const std::string name = params.string(key);
    auto it = factories_.find(name);
    if (it == factories_.end()) {
      std::string known;
      for (const auto& [n, f] : factories_) known += (known.empty() ? "" : ", ") + n;
      params.fail(key, "unknown '" + name + "' (known: " + known + ")");
    }
    return it->second;
  }

  // The same for an optional key: `fallback` when params has no such key.
  const Factory& find(const Params& params, std::string_view key, const std::string& fallback) const {
    if (params.has(key)) return find(params, key);
    params.string(key, fallback);  // marks the key read
    auto it = factories_.find(fallback);
    check(it != factories_.end(), "no registered '" + fallback + "' for " + params.key_path(key));
    return it->second;
  }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& [n, f] : factories_) out.push_back(n);
    return out;
  }

  struct Registration {
    Registration(std::string name, Factory factory) { instance().add(std::move(name), std::move(factory)); }
  };

 private:
  std::map<std::string, Factory, std::less<>> factories_;
};

}  // namespace omni::robot
