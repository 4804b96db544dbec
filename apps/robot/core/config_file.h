// Reading the YAML config file. A config may start from another one:
//
//   extends: sim.yaml        # relative to this file's folder
//   robot: {...}             # replaces the base's robot section, whole
//
// The base is loaded first (it may extend another, up to 8 deep; a cycle is an error), then
// every top-level section of this file replaces the base's section of the same name.
// Relative paths in any of them resolve against the folder of the file given to omni-robot.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace omni::robot {

// The config at `path` with its `extends` chain resolved (the key itself removed). An empty
// file is an empty mapping. Throws ConfigError naming the file (and line) for a file that
// cannot be read or parsed, a top level that is not a mapping, or a bad `extends`.
YAML::Node load_config_file(const std::string& path);

}  // namespace omni::robot
