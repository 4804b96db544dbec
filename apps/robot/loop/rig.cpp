#include "loop/rig.h"

#include <algorithm>
#include <map>

#include "loop/scheduler.h"

namespace omni::robot {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The camera specs in the wanted view order (every spec when `views` is empty).
std::vector<Params> cameras_in_order(const Params& config, const std::vector<std::string>& views) {
  const std::vector<Params> specs = config.list("cameras");
  if (specs.empty()) {
    config.fail("cameras", views.empty() ? "missing (at least one camera)"
                                         : "missing (one camera per model view: " + joined(views) + ")");
  }
  if (views.empty()) return specs;
  std::map<std::string, const Params*> by_name;
  for (const Params& spec : specs) {
    const std::string name = spec.string("name");
    if (std::find(views.begin(), views.end(), name) == views.end()) {
      spec.fail("name", "'" + name + "' is not a view of the model (its views: " + joined(views) + ")");
    }
    if (!by_name.emplace(name, &spec).second) spec.fail("name", "'" + name + "' is given twice");
  }
  std::vector<Params> ordered;
  for (const std::string& view : views) {
    auto it = by_name.find(view);
    if (it == by_name.end()) config.fail("cameras", "no camera for the model's view '" + view + "'");
    ordered.push_back(*it->second);
  }
  return ordered;
}

// make_robot, then every key of the section checked, then the caller's check.
std::unique_ptr<Robot> build_robot(const Params& section, const LimbContext& context, const Rig::RobotCheck& check) {
  std::unique_ptr<Robot> robot = make_robot(section, context);
  section.reject_unknown();
  if (check) check(section, *robot);
  return robot;
}

}  // namespace

Rig::Rig(const Params& config, const LoopSettings& settings, const std::string& config_dir,
         const std::vector<std::string>& views, std::int64_t episode, const RobotCheck& check_robot)
    : simulated_(settings.simulated),
      scene_(config.has("scene") ? std::make_shared<SyntheticScene>(config.child("scene"), episode) : nullptr),
      robot_(build_robot(config.child("robot"), LimbContext{&clock(), config_dir, settings.command_period}, check_robot)),
      robot_state_(robot_->dof()) {
  const std::vector<Params> specs = cameras_in_order(config, views);
  CameraContext context;
  context.clock = &clock();
  context.read_robot_state = [this](std::span<double> q) { robot_state_.read(q); };
  context.state_dim = robot_->dof();
  context.scene = scene_;
  context.config_dir = config_dir;
  for (const Params& spec : specs) {
    cameras_.push_back(open_camera(spec, context));
    camera_pointers_.push_back(cameras_.back().get());
  }
}

std::vector<std::string> Rig::camera_names() const {
  std::vector<std::string> names;
  for (const Camera* c : camera_pointers_) names.emplace_back(c->name());
  return names;
}

std::vector<cv::Mat> Rig::first_frames() {
  if (scene_) {
    std::vector<double> state(robot_state_.size(), 0.0);
    const std::span<const double> home = scene_->home();
    std::copy_n(home.begin(), std::min(home.size(), state.size()), state.begin());
    robot_state_.write(state);
  }
  std::vector<cv::Mat> frames;
  for (Camera* camera : camera_pointers_) {
    Frame frame;
    check(camera->grab(clock().now(), frame), "camera '" + std::string(camera->name()) + "': no first frame (the source has ended)");
    frames.push_back(frame.bgr);
  }
  return frames;
}

void Rig::drive(const Schedule& run, const RunLimits& limits) {
  if (simulated_) {
    run_simulated(run, simulated_clock_, limits);
  } else {
    run_realtime(run, wall_clock_, limits);
  }
}

}  // namespace omni::robot
