// The inter-view consistency check: IoU through known homographies, and the pipeline's
// re-initialization of a view whose mask disagrees with the others.
#include "vision/view_consistency.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <sstream>

#include "camera/synthetic_scene.h"
#include "vision/image_pipeline.h"
#include "vision/mask_ops.h"
#include "vision/segmenter.h"

namespace omni::robot {
namespace {

Params params_of(const std::string& yaml) { return Params(YAML::Load(yaml), "masking.consistency"); }

std::string matrix_yaml(const cv::Matx33d& h) {
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (int i = 0; i < 9; ++i) out << (i ? ", " : "") << h.val[i];
  out << "]";
  return out.str();
}

cv::Mat rectangle_mask(cv::Size size, cv::Rect r) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  m(r & cv::Rect(cv::Point(), size)).setTo(255);
  return m;
}

const std::string kIdentity = "[1, 0, 0, 0, 1, 0, 0, 0, 1]";

TEST(ViewConsistency, IdenticalViewsThroughIdentityHomographiesAgree) {
  ViewConsistency check(params_of("{plane_to_view: {a: " + kIdentity + ", b: " + kIdentity + ", c: " + kIdentity + "}}"),
                        {"a", "b", "c"});
  ASSERT_TRUE(check.enabled());
  const cv::Mat m = rectangle_mask({64, 48}, {10, 10, 20, 15});
  const std::vector<cv::Mat> masks = {m, m, m};
  double iou[3];
  bool below[3];
  check.check(masks, iou, below);
  for (int v = 0; v < 3; ++v) {
    EXPECT_DOUBLE_EQ(iou[v], 1.0);
    EXPECT_FALSE(below[v]);
  }
}

TEST(ViewConsistency, KnownTranslationAndACorruptedView) {
  // View b sees the scene shifted by (+8, +4) px: H_ab is that translation.
  const cv::Size size(80, 60);
  ViewConsistency check(params_of("{pairs: [{from: a, to: b, h: [1, 0, 8, 0, 1, 4, 0, 0, 1]},"
                                  "         {from: b, to: a, h: [1, 0, -8, 0, 1, -4, 0, 0, 1]}]}"),
                        {"a", "b"});
  const cv::Mat a = rectangle_mask(size, {20, 20, 20, 10});
  const cv::Mat b = rectangle_mask(size, {28, 24, 20, 10});
  double iou[2];
  bool below[2];
  std::vector<cv::Mat> masks = {a, b};
  check.check(masks, iou, below);
  EXPECT_DOUBLE_EQ(iou[0], 1.0);
  EXPECT_DOUBLE_EQ(iou[1], 1.0);
  // b's mask shifted 10 px right: overlap 10 of 20 columns -> IoU 10*10 / (30*10) = 1/3.
  masks[1] = rectangle_mask(size, {38, 24, 20, 10});
  check.check(masks, iou, below);
  EXPECT_NEAR(iou[1], 1.0 / 3.0, 1e-12);
  EXPECT_TRUE(below[0]);
  EXPECT_TRUE(below[1]);
  // Emptied: IoU 0.
  masks[1] = cv::Mat::zeros(size, CV_8UC1);
  check.check(masks, iou, below);
  EXPECT_DOUBLE_EQ(iou[1], 0.0);
  EXPECT_TRUE(below[1]);
}

TEST(ViewConsistency, OnlyPixelsTheOtherViewCanSeeCount) {
  // b sees a shifted 40 px: a's left half falls outside b; masks there cannot be compared.
  const cv::Size size(80, 60);
  ViewConsistency check(params_of("{pairs: [{from: a, to: b, h: [1, 0, 40, 0, 1, 0, 0, 0, 1]}]}"), {"a", "b"});
  const cv::Mat a = rectangle_mask(size, {10, 10, 40, 10});  // columns 10..49 -> 50..89 in b, 50..79 visible
  const cv::Mat b = rectangle_mask(size, {50, 10, 30, 10});
  const std::vector<cv::Mat> masks = {a, b};
  double iou[2];
  bool below[2];
  check.check(masks, iou, below);
  EXPECT_DOUBLE_EQ(iou[1], 1.0);
  EXPECT_TRUE(std::isnan(iou[0]));  // nothing maps into a: not checked
  EXPECT_FALSE(below[0]);
}

TEST(ViewConsistency, WithoutHomographiesTheCheckIsOffAndSaysSo) {
  ::testing::internal::CaptureStderr();
  ViewConsistency check(params_of("{}"), {"a", "b"});
  const std::string said = ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(check.enabled());
  EXPECT_NE(said.find("off"), std::string::npos) << said;
}

TEST(ViewConsistency, ConfigErrors) {
  EXPECT_THROW(ViewConsistency(params_of("{plane_to_view: {a: [1, 2, 3]}}"), {"a"}), ConfigError);
  EXPECT_THROW(ViewConsistency(params_of("{plane_to_view: {a: [0, 0, 0, 0, 0, 0, 0, 0, 0]}}"), {"a"}), ConfigError);
  EXPECT_THROW(ViewConsistency(params_of("{pairs: [{from: a, to: z, h: " + kIdentity + "}]}"), {"a", "b"}), ConfigError);
  EXPECT_THROW(ViewConsistency(params_of("{min_iou: 2}"), {"a"}), ConfigError);
  EXPECT_THROW(ViewConsistency(params_of("{plane_to_view: {q: " + kIdentity + "}}"), {"a"}), ConfigError);
}

// The synthetic scene's head and chest cameras are calibrated (table plane -> pixels): the
// true masks of the apple lying on the table agree across them through those homographies.
TEST(ViewConsistency, TheSyntheticSceneCalibrationMakesTrueMasksAgree) {
  SyntheticScene scene(Params(YAML::Node(), "scene"));
  const cv::Size size(640, 480);
  const cv::Matx33d head = scene.table_to_pixels(Viewpoint::kHead, size);
  const cv::Matx33d chest = scene.table_to_pixels(Viewpoint::kChest, size);
  ViewConsistency check(params_of("{plane_to_view: {cam_high: " + matrix_yaml(head) + ", cam_chest: " + matrix_yaml(chest) + "}}"),
                        {"cam_high", "cam_chest"});
  std::vector<cv::Mat> masks(2);
  scene.object_mask(Viewpoint::kHead, size, masks[0]);
  scene.object_mask(Viewpoint::kChest, size, masks[1]);
  double iou[2];
  bool below[2];
  check.check(masks, iou, below);
  EXPECT_GE(iou[0], 0.65);
  EXPECT_GE(iou[1], 0.65);
  EXPECT_FALSE(below[0] || below[1]);
}

// A segmenter for the pipeline test: a mask of the frame's bright pixels, except that the
// first segmentation of view 2 comes out shifted 30 px (a lost view).
class FirstCallCorrupts final : public Segmenter {
 public:
  void segment(std::size_t view, const cv::Mat& bgr, std::span<cv::Mat> masks) override {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    cv::threshold(grey, masks[0], 100, 255, cv::THRESH_BINARY);
    if (view == 2 && !corrupted_) {
      corrupted_ = true;
      const cv::Matx23d shift(1, 0, 30, 0, 1, 0);
      cv::warpAffine(masks[0].clone(), masks[0], shift, masks[0].size(), cv::INTER_NEAREST);
    }
  }

 private:
  bool corrupted_ = false;
};

const SegmenterRegistry::Registration corrupting{
    "test_first_call_corrupts",
    [](const Params&, const SegmenterContext&) -> std::unique_ptr<Segmenter> { return std::make_unique<FirstCallCorrupts>(); }};

TEST(ImagePipelineConsistency, ACorruptedViewIsReinitializedAndCounted) {
  const std::string yaml = "{mode: object, segmenter: {kind: test_first_call_corrupts}, tracker: {kind: static},"
                           " consistency: {min_iou: 0.65, plane_to_view: {a: " + kIdentity + ", b: " + kIdentity +
                           ", c: " + kIdentity + "}}}";
  ImagePipeline pipeline(Params(YAML::Load(yaml), "masking"), {"apple"}, {"a", "b", "c"}, 24, 32, "");
  std::vector<Frame> frames(3);
  for (Frame& f : frames) {
    f.bgr = cv::Mat::zeros(48, 64, CV_8UC3);
    f.bgr(cv::Rect(10, 10, 20, 20)).setTo(cv::Scalar(200, 200, 200));
  }
  std::vector<std::uint8_t> out(3 * 3 * 24 * 32);
  pipeline.process(frames, out);
  const ImagePipeline::Counters& counters = pipeline.counters();
  EXPECT_EQ(counters.segmentations, 3u);
  EXPECT_EQ(counters.reinitializations, 1u);  // only the corrupted view, not the ones it dragged down
  ASSERT_EQ(counters.last_mean_iou.size(), 3u);
  EXPECT_LT(counters.last_mean_iou[2], 0.65);  // its IoU at the check, before the repair
  EXPECT_DOUBLE_EQ(counters.last_mean_iou[2], 0.0);
  // Repaired: view c's mask is the bright square again, like a's.
  EXPECT_EQ(cv::countNonZero(pipeline.mask(2) != pipeline.mask(0)), 0);
  EXPECT_EQ(cv::countNonZero(pipeline.mask(2)), 400);
  // Consistent from now on: no more re-initializations.
  pipeline.process(frames, out);
  EXPECT_EQ(counters.reinitializations, 1u);
  EXPECT_DOUBLE_EQ(counters.last_mean_iou[0], 1.0);
  EXPECT_DOUBLE_EQ(counters.last_mean_iou[2], 1.0);
}

// A view that disagrees because of what it sees (here: its square is elsewhere), not because
// its mask drifted, is re-segmented once; the fresh mask disagrees as much, so it is left
// alone until it agrees again.
TEST(ImagePipelineConsistency, AViewThatStillDisagreesAfterReinitializationIsNotResegmentedEveryFrame) {
  const std::string yaml = "{mode: object, segmenter: {kind: color, ranges: {box: [0, 0, 100, 180, 255, 255]}}, tracker: {kind: static},"
                           " consistency: {plane_to_view: {a: " + kIdentity + ", b: " + kIdentity + ", c: " + kIdentity + "}}}";
  ImagePipeline pipeline(Params(YAML::Load(yaml), "masking"), {"box"}, {"a", "b", "c"}, 24, 32, "");
  std::vector<Frame> frames(3);
  const auto draw = [&](Frame& f, int x) {
    f.bgr = cv::Mat::zeros(48, 64, CV_8UC3);
    f.bgr(cv::Rect(x, 10, 20, 20)).setTo(cv::Scalar(200, 200, 200));
  };
  draw(frames[0], 10);
  draw(frames[1], 10);
  draw(frames[2], 40);  // c sees its square elsewhere
  std::vector<std::uint8_t> out(3 * 3 * 24 * 32);
  pipeline.process(frames, out);
  EXPECT_EQ(pipeline.counters().reinitializations, 1u);
  pipeline.process(frames, out);
  pipeline.process(frames, out);
  EXPECT_EQ(pipeline.counters().reinitializations, 1u);  // suspended: still the geometry
  EXPECT_LT(pipeline.counters().last_mean_iou[2], 0.65);
  draw(frames[2], 10);  // agrees again (re-segmented by resetting the pipeline's masks)
  pipeline.reset();
  pipeline.process(frames, out);
  EXPECT_EQ(pipeline.counters().reinitializations, 1u);
  EXPECT_DOUBLE_EQ(pipeline.counters().last_mean_iou[2], 1.0);
}

}  // namespace
}  // namespace omni::robot
