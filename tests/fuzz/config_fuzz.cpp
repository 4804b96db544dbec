// The config on hostile text: YAML parse, then every section the app reads before it starts
// a device, through the same typed readers (core/params.h): the loop's rates, smoothing,
// watchdog and loop keys, the synthetic scene, the robot's limbs and limits, the inter-view
// consistency check. A YAML syntax error or a ConfigError is the only way to say no.
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "camera/synthetic_scene.h"
#include "core/clock.h"
#include "core/params.h"
#include "fuzz_target.h"
#include "loop/control_loop.h"
#include "robot/robot.h"
#include "vision/view_consistency.h"

using namespace omni::robot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const YAML::Exception&) {
    return 0;
  }
  if (!root.IsMap()) return 0;  // load_config_file refuses any other top level
  try {
    const Params config(root, "");
    LoopSettings::from_config(config.child("rates"), config.child("smoothing"), config.child("safety"),
                              config.child("loop"));
    if (config.has("scene")) SyntheticScene(config.child("scene"), 3);  // (it renders its textures: slow)
    SimulatedClock clock;
    make_robot(config.child("robot"), LimbContext{&clock, "/nonexistent", 10'000'000});
    std::vector<std::string> views;
    for (const Params& camera : config.list("cameras")) views.push_back(camera.string("name"));
    ViewConsistency(config.child("masking").child("consistency"), views);
  } catch (const omni::Error&) {
  }
  return 0;
}
