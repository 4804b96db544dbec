#include "vision/tracker.h"


namespace omni::robot {

namespace {

// "static": the masks stay as they are.
class StaticTracker final : public Tracker {
 public:
  void reset(const cv::Mat&) override {}
  void track(const cv::Mat&, std::span<cv::Mat>) override {}
};

const TrackerRegistry::Registration static_registration{
    "static", [](const Params&) -> std::unique_ptr<Tracker> { return std::make_unique<StaticTracker>(); }};

}  // namespace

std::unique_ptr<Tracker> make_tracker(const Params& params) {
  std::unique_ptr<Tracker> tracker = TrackerRegistry::instance().find(params, "kind", "flow")(params);
  params.reject_unknown();
  return tracker;
}

}  // namespace omni::robot
