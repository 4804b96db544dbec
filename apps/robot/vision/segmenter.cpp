#include "vision/segmenter.h"


namespace omni::robot {

std::unique_ptr<Segmenter> make_segmenter(const Params& params, const SegmenterContext& context) {
  const SegmenterFactory& factory = SegmenterRegistry::instance().find(params, "kind", "color");
  std::unique_ptr<Segmenter> segmenter = factory(params, context);
  params.reject_unknown();
  return segmenter;
}

}  // namespace omni::robot
