// Typed key/value metadata carried by a model file: producer, model name, and what the app
// needs (task names, normalization statistics, camera names, chunk size, ...).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace omni::graph {

using MetaValue = std::variant<int64_t, double, std::string, std::vector<int64_t>,
                               std::vector<double>, std::vector<std::string>>;
using Metadata = std::map<std::string, MetaValue, std::less<>>;

}  // namespace omni::graph
