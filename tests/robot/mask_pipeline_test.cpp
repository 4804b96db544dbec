// The mask pipeline's parts on synthetic images with known masks: the colour segmenter and
// the tracker against the scene's ground truth, the dilation disk, the mask modes, the mask
// image and model segmenters, and the whole ImagePipeline's keep-masks.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "camera/frame.h"
#include "camera/synthetic_scene.h"
#include "expert_drive.h"
#include "omni/graph/graph.h"
#include "omni/graph/model_file.h"
#include "vision/image_pipeline.h"
#include "vision/mask_ops.h"
#include "vision/segmenter.h"
#include "vision/tracker.h"

namespace omni::robot {
namespace {

const cv::Size kSize(640, 480);
constexpr Viewpoint kViews[] = {Viewpoint::kHead, Viewpoint::kChest, Viewpoint::kWrist};
const std::vector<std::string> kViewNames = {"cam_high", "cam_chest", "cam_wrist"};

cv::Point2d centroid(const cv::Mat& mask) {
  const cv::Moments m = cv::moments(mask, true);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat both, either;
  cv::bitwise_and(a, b, both);
  cv::bitwise_or(a, b, either);
  const int u = cv::countNonZero(either);
  return u == 0 ? 1.0 : static_cast<double>(cv::countNonZero(both)) / u;
}

Params params_of(const std::string& yaml, const std::string& path = "masking") { return Params(YAML::Load(yaml), path); }

// The scene stepped through the scripted expert's demonstration, one call per tick.
class Demonstration {
 public:
  Demonstration() : scene_(Params(YAML::Node(), "scene")), drive_(scene_) {}
  void advance_to(double seconds) {
    const int tick = static_cast<int>(std::lround(seconds * 30));
    drive_.advance(tick - tick_);
    tick_ = tick;
  }
  SyntheticScene& scene() { return scene_; }

 private:
  SyntheticScene scene_;
  testing::ExpertDrive drive_;
  int tick_ = 0;
};

TEST(ColorSegmenter, MatchesTheSceneGroundTruth) {
  const std::unique_ptr<Segmenter> segmenter = make_segmenter(
      params_of("{kind: color}", "masking.segmenter"), SegmenterContext{kViewNames, {"hand", "apple"}, ""});
  Demonstration demo;
  cv::Mat image, hand_truth, object_truth;
  std::vector<cv::Mat> masks(2);
  for (double t : {0.0, 0.5, 3.0}) {
    demo.advance_to(t);
    for (std::size_t v = 0; v < 3; ++v) {
      demo.scene().render(kViews[v], kSize, image);
      demo.scene().hand_mask(kViews[v], kSize, hand_truth);
      demo.scene().object_mask(kViews[v], kSize, object_truth);
      segmenter->segment(v, image, masks);
      EXPECT_GE(iou(masks[0], hand_truth), 0.9) << "hand, view " << v << ", t " << t;
      if (cv::countNonZero(object_truth) > 100) {
        EXPECT_GE(iou(masks[1], object_truth), 0.9) << "apple, view " << v << ", t " << t;
      }
    }
  }
}

TEST(ColorSegmenter, BoxPromptKeepsOnlyTheBox) {
  const std::unique_ptr<Segmenter> segmenter = make_segmenter(
      params_of("{kind: color, open_px: 0, boxes: {cam_high: {apple: [10, 20, 30, 40], table: [5, 5, 4, 3]}}}",
                "masking.segmenter"),
      SegmenterContext{{"cam_high"}, {"apple", "table"}, ""});
  cv::Mat red(100, 100, CV_8UC3, cv::Scalar(30, 30, 200));
  std::vector<cv::Mat> masks(2);
  segmenter->segment(0, red, masks);
  EXPECT_EQ(cv::countNonZero(masks[0]), 30 * 40);  // red everywhere, kept in the box only
  EXPECT_EQ(cv::countNonZero(masks[0](cv::Rect(10, 20, 30, 40))), 30 * 40);
  EXPECT_EQ(cv::countNonZero(masks[1]), 4 * 3);  // a box-only prompt: the box itself
  EXPECT_EQ(masks[1].at<std::uint8_t>(5, 5), 255);
}

TEST(ColorSegmenter, UnknownPromptWithoutRangeOrBoxIsAConfigError) {
  try {
    make_segmenter(params_of("{kind: color}", "masking.segmenter"), SegmenterContext{{"cam_high"}, {"banana"}, ""});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("banana"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_segmenter(params_of("{kind: colour}", "masking.segmenter"), SegmenterContext{{"a"}, {"hand"}, ""}),
               ConfigError);
  EXPECT_THROW(make_segmenter(params_of("{kind: color, ranges: {hand: [1, 2, 3]}}", "masking.segmenter"),
                              SegmenterContext{{"a"}, {"hand"}, ""}),
               ConfigError);
}

// The default "flow" tracker (block matching) drifts a little each frame on the small
// synthetic hand (the head view's hand is about 60 px across, its fingers 10 px wide, and
// it moves 47 px here): measured with the defaults, the worst IoU over the 30 frames and 3
// views is 0.82 (OpenCV's Farneback, kind "farneback": 0.81). The bounds leave a margin;
// the consistency check and masking.resegment_every catch longer drifts.
TEST(FlowTracker, KeepsTheHandMaskOverThirtyFramesOfMotion) {
  Demonstration demo;
  cv::Mat image, truth;
  std::vector<std::unique_ptr<Tracker>> trackers;
  std::vector<std::vector<cv::Mat>> masks(3, std::vector<cv::Mat>(1));
  demo.advance_to(0.3);
  cv::Point2d start;
  for (std::size_t v = 0; v < 3; ++v) {
    trackers.push_back(make_tracker(params_of("{kind: flow}", "masking.tracker")));
    demo.scene().render(kViews[v], kSize, image);
    demo.scene().hand_mask(kViews[v], kSize, masks[v][0]);  // the first frame's mask: ground truth
    trackers[v]->reset(image);
    if (v == 0) start = centroid(masks[v][0]);
  }
  double worst = 1.0;
  for (int frame = 1; frame <= 30; ++frame) {
    demo.advance_to(0.3 + frame / 30.0);  // the reach: the hand moves up to 2 px per frame
    for (std::size_t v = 0; v < 3; ++v) {
      demo.scene().render(kViews[v], kSize, image);
      const std::uint8_t* data = masks[v][0].data;
      trackers[v]->track(image, masks[v]);
      EXPECT_EQ(masks[v][0].data, data) << "the mask buffer is reused";
      demo.scene().hand_mask(kViews[v], kSize, truth);
      const double overlap = iou(masks[v][0], truth);
      worst = std::min(worst, overlap);
      EXPECT_GE(overlap, frame <= 10 ? 0.85 : 0.75) << "view " << v << ", frame " << frame;
    }
  }
  cv::Mat head_truth;
  demo.scene().hand_mask(kViews[0], kSize, head_truth);
  const double moved = cv::norm(centroid(head_truth) - start);
  EXPECT_GT(moved, 20.0);  // the test really moves the hand
  std::printf("worst tracked IoU over 30 frames: %.3f; the head view's hand moved %.1f px\n", worst, moved);
}

TEST(StaticTracker, LeavesTheMasksAlone) {
  const std::unique_ptr<Tracker> tracker = make_tracker(params_of("{kind: static}", "masking.tracker"));
  std::vector<cv::Mat> masks = {cv::Mat::zeros(10, 10, CV_8UC1)};
  masks[0].at<std::uint8_t>(3, 3) = 255;
  tracker->reset(cv::Mat::zeros(10, 10, CV_8UC3));
  tracker->track(cv::Mat::ones(10, 10, CV_8UC3), masks);
  EXPECT_EQ(cv::countNonZero(masks[0]), 1);
  EXPECT_THROW(make_tracker(params_of("{kind: flow, winsize: 1}", "masking.tracker")), ConfigError);
  EXPECT_THROW(make_tracker(params_of("{kind: flow, window: 5}", "masking.tracker")), ConfigError);
}

TEST(MaskDilation, ASinglePixelBecomesADiskOfRadius15Exactly) {
  cv::Mat mask = cv::Mat::zeros(101, 121, CV_8UC1), out;
  mask.at<std::uint8_t>(50, 60) = 255;
  MaskDilation(15).apply(mask, out);
  // Every pixel within distance 15 of (60, 50) and no other: counted independently.
  int expected_area = 0;
  for (int dy = -15; dy <= 15; ++dy) {
    for (int dx = -15; dx <= 15; ++dx) expected_area += dx * dx + dy * dy <= 225;
  }
  EXPECT_EQ(expected_area, 709);
  EXPECT_EQ(cv::countNonZero(out), expected_area);
  EXPECT_EQ(cv::boundingRect(out), cv::Rect(60 - 15, 50 - 15, 31, 31));
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      const int d2 = (x - 60) * (x - 60) + (y - 50) * (y - 50);
      ASSERT_EQ(out.at<std::uint8_t>(y, x) != 0, d2 <= 225) << x << "," << y;
    }
  }
  // At the border the disk is cut, not shifted.
  mask.setTo(0);
  mask.at<std::uint8_t>(2, 3) = 255;
  MaskDilation(15).apply(mask, out);
  EXPECT_EQ(cv::boundingRect(out), cv::Rect(0, 0, 3 + 16, 2 + 16));
  EXPECT_EQ(out.at<std::uint8_t>(2, 18), 255);
  EXPECT_EQ(out.at<std::uint8_t>(2, 19), 0);
  // An empty mask stays empty; radius 0 copies.
  mask.setTo(0);
  MaskDilation(15).apply(mask, out);
  EXPECT_EQ(cv::countNonZero(out), 0);
  mask.at<std::uint8_t>(7, 7) = 255;
  MaskDilation(0).apply(mask, out);
  EXPECT_EQ(cv::countNonZero(out), 1);
}

// Our disk morphology is OpenCV's with the exact disk (the defaults: nothing grows in from
// the border, nothing is eaten from it), bit for bit, on random blobs.
TEST(DiskMorphology, MatchesOpenCvWithTheDiskKernel) {
  cv::RNG rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    cv::Mat mask = cv::Mat::zeros(90, 120, CV_8UC1);
    for (int k = 0; k < 6; ++k) {
      cv::circle(mask, {rng.uniform(-10, 130), rng.uniform(-10, 100)}, rng.uniform(1, 25), cv::Scalar(255), cv::FILLED);
    }
    for (int k = 0; k < 40; ++k) mask.at<std::uint8_t>(rng.uniform(0, 90), rng.uniform(0, 120)) ^= 255;  // specks, holes
    for (int radius : {1, 2, 5, 15}) {
      const cv::Mat kernel = disk_kernel(radius);
      DiskMorphology morphology(radius);
      cv::Mat ours, theirs, in_place = mask.clone();
      morphology.dilate(mask, ours);
      cv::dilate(mask, theirs, kernel);
      EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << "dilate, radius " << radius << ", trial " << trial;
      morphology.erode(mask, ours);
      cv::erode(mask, theirs, kernel);
      EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << "erode, radius " << radius << ", trial " << trial;
      morphology.open(in_place);
      cv::morphologyEx(mask, theirs, cv::MORPH_OPEN, kernel);
      EXPECT_EQ(cv::countNonZero(in_place != theirs), 0) << "open, radius " << radius << ", trial " << trial;
      in_place = mask.clone();
      morphology.close(in_place);
      cv::morphologyEx(mask, theirs, cv::MORPH_CLOSE, kernel);
      EXPECT_EQ(cv::countNonZero(in_place != theirs), 0) << "close, radius " << radius << ", trial " << trial;
    }
    EXPECT_EQ(nonzero_bounds(mask), cv::boundingRect(mask));
  }
  EXPECT_EQ(nonzero_bounds(cv::Mat::zeros(5, 7, CV_8UC1)), cv::Rect());
}

// OpenCV's Farneback stays available (it allocates per frame; "flow" is the loop's default).
TEST(FarnebackTracker, IsAvailableAsItsOwnKind) {
  const std::unique_ptr<Tracker> tracker = make_tracker(params_of("{kind: farneback, winsize: 9}", "masking.tracker"));
  std::vector<cv::Mat> masks = {cv::Mat::zeros(64, 64, CV_8UC1)};
  cv::rectangle(masks[0], {20, 20, 16, 16}, cv::Scalar(255), cv::FILLED);
  cv::Mat frame(64, 64, CV_8UC3, cv::Scalar(150, 140, 120));
  tracker->reset(frame);
  tracker->track(frame, masks);  // a still frame: the mask stays
  EXPECT_GE(cv::countNonZero(masks[0]), 200);
  EXPECT_THROW(make_tracker(params_of("{kind: farneback, winsize: 1}", "masking.tracker")), ConfigError);
  EXPECT_THROW(make_tracker(params_of("{kind: flow, block_px: 7}", "masking.tracker")), ConfigError);
}

TEST(MaskModes, ComposeTheKeepMask) {
  cv::Mat hand = cv::Mat::zeros(20, 20, CV_8UC1), object = cv::Mat::zeros(20, 20, CV_8UC1), keep;
  hand(cv::Rect(0, 0, 5, 5)).setTo(255);    // 25 pixels
  object(cv::Rect(3, 3, 4, 4)).setTo(255);  // 16 pixels, 4 shared
  compose_keep_mask(MaskMode::kBackground, hand, object, hand.size(), keep);
  EXPECT_EQ(cv::countNonZero(keep), 25 + 16 - 4);
  compose_keep_mask(MaskMode::kHand, hand, object, hand.size(), keep);
  EXPECT_EQ(cv::countNonZero(keep), 25);
  EXPECT_EQ(keep.at<std::uint8_t>(6, 6), 0);
  compose_keep_mask(MaskMode::kObject, hand, object, hand.size(), keep);
  EXPECT_EQ(cv::countNonZero(keep), 16);
  EXPECT_EQ(keep.at<std::uint8_t>(0, 0), 0);
  compose_keep_mask(MaskMode::kNone, {}, {}, hand.size(), keep);
  EXPECT_EQ(cv::countNonZero(keep), 400);
  EXPECT_THROW(parse_mask_mode(params_of("{mode: everything}"), "mode"), ConfigError);
}

// The pipeline's keep-mask per mode against the truth: dilated hand, object, their union.
TEST(ImagePipelineMasks, ModesOnTheSyntheticScene) {
  Demonstration demo;
  demo.advance_to(0.5);
  std::vector<Frame> frames(3);
  for (std::size_t v = 0; v < 3; ++v) demo.scene().render(kViews[v], kSize, frames[v].bgr);
  for (const std::string mode : {"background", "hand", "object"}) {
    ImagePipeline pipeline(params_of("{mode: " + mode + ", segmenter: {kind: color}}"), {"hand", "apple"}, kViewNames,
                           240, 320, "");
    std::vector<std::uint8_t> out(3 * 3 * 240 * 320);
    pipeline.process(frames, out);
    for (std::size_t v = 0; v < 3; ++v) {
      cv::Mat hand, hand_dilated, object, expected;
      demo.scene().hand_mask(kViews[v], kSize, hand);
      demo.scene().object_mask(kViews[v], kSize, object);
      MaskDilation(15).apply(hand, hand_dilated);
      if (mode == "hand") expected = hand_dilated;
      if (mode == "object") expected = object;
      if (mode == "background") cv::bitwise_or(hand_dilated, object, expected);
      if (cv::countNonZero(expected) < 100) continue;
      EXPECT_GE(iou(pipeline.mask(v), expected), 0.9) << mode << ", view " << v;
    }
    EXPECT_EQ(pipeline.counters().segmentations, 3u);
  }
}

TEST(MaskImageSegmenter, ReadsOneMaskPerViewAndPrompt) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "mask_image_segmenter";
  std::filesystem::create_directories(dir);
  cv::Mat hand = cv::Mat::zeros(60, 80, CV_8UC1), all = cv::Mat::zeros(30, 40, CV_8UC1);
  hand(cv::Rect(10, 10, 20, 20)).setTo(200);
  all(cv::Rect(0, 0, 10, 10)).setTo(1);
  cv::imwrite((dir / "hand.png").string(), hand);
  cv::imwrite((dir / "all.png").string(), all);
  cv::imwrite((dir / "apple.png").string(), cv::Mat::zeros(60, 80, CV_8UC1));
  const std::unique_ptr<Segmenter> segmenter = make_segmenter(
      params_of("{kind: mask_image, masks: {a: {hand: hand.png, apple: apple.png}, b: {all: all.png}}}",
                "masking.segmenter"),
      SegmenterContext{{"a", "b"}, {"hand", "apple"}, dir.string()});
  std::vector<cv::Mat> masks(2);
  segmenter->segment(0, cv::Mat::zeros(60, 80, CV_8UC3), masks);
  EXPECT_EQ(cv::countNonZero(masks[0]), 400);
  EXPECT_EQ(masks[0].at<std::uint8_t>(15, 15), 255);  // binarized
  EXPECT_EQ(cv::countNonZero(masks[1]), 0);
  // "all" serves every prompt, resized (nearest) to the frame: 2x here.
  segmenter->segment(1, cv::Mat::zeros(60, 80, CV_8UC3), masks);
  EXPECT_EQ(cv::countNonZero(masks[0]), 400);
  EXPECT_EQ(cv::countNonZero(masks[1]), 400);
  try {
    make_segmenter(params_of("{kind: mask_image, masks: {a: {hand: missing.png, apple: apple.png}, b: {all: all.png}}}",
                             "masking.segmenter"),
                   SegmenterContext{{"a", "b"}, {"hand", "apple"}, dir.string()});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("masking.segmenter.masks.a.hand"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_segmenter(params_of("{kind: mask_image, masks: {a: {all: all.png}}}", "masking.segmenter"),
                              SegmenterContext{{"a", "b"}, {"hand"}, dir.string()}),
               ConfigError);  // no masks for view b
}

// A one-layer "segmentation network": logit = R - G - B - 0.1 on 0..1 RGB keeps the red apple.
std::string write_red_model(const std::filesystem::path& dir, bool uint8_input) {
  using namespace omni::graph;
  Graph g;
  const int h = 120, w = 160;
  ValueId x = g.add_input("images", uint8_input ? DType::kUInt8 : DType::kFloat32, {1, 3, h, w});
  float scale = 1.0f;
  if (uint8_input) {
    const ValueId f = g.add_value("images_f", DType::kFloat32, {});
    g.add_node("Cast", {x}, {f}, {{"to", int64_t{1}}});
    x = f;
    scale = 1.0f / 255.0f;
  }
  const std::vector<float> weights = {scale, -scale, -scale};
  const std::vector<float> bias = {-0.1f};
  const ValueId wv = g.add_constant<float>("w", {1, 3, 1, 1}, weights);
  const ValueId bv = g.add_constant<float>("b", {1}, bias);
  const ValueId y = g.add_value("masks", DType::kFloat32, {});
  g.add_node("Conv", {x, wv, bv}, {y});
  g.outputs = {y};
  infer_shapes(g);
  const std::string path = (dir / (uint8_input ? "red_u8.omni" : "red_f32.omni")).string();
  write_model_file(g, path);
  return path;
}

TEST(ModelSegmenter, RunsASegmentationModelThroughTheRuntime) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "model_segmenter";
  std::filesystem::create_directories(dir);
  Demonstration demo;
  cv::Mat image, truth;
  demo.scene().render(Viewpoint::kChest, kSize, image);
  demo.scene().object_mask(Viewpoint::kChest, kSize, truth);
  ASSERT_GT(cv::countNonZero(truth), 300);
  for (bool uint8_input : {false, true}) {
    const std::string model = write_red_model(dir, uint8_input);
    const std::unique_ptr<Segmenter> segmenter =
        make_segmenter(params_of("{kind: model, file: " + model + ", logits: true, channels: [apple]}", "masking.segmenter"),
                       SegmenterContext{{"cam_chest"}, {"apple"}, ""});
    std::vector<cv::Mat> masks(1);
    segmenter->segment(0, image, masks);
    EXPECT_EQ(masks[0].size(), kSize);
    EXPECT_GE(iou(masks[0], truth), 0.8) << (uint8_input ? "uint8" : "float") << " input";
  }
  EXPECT_THROW(make_segmenter(params_of("{kind: model, file: " + (dir / "red_f32.omni").string() + ", channels: [hand]}",
                                        "masking.segmenter"),
                              SegmenterContext{{"cam_chest"}, {"apple"}, ""}),
               ConfigError);  // no channel for the prompt
  EXPECT_THROW(make_segmenter(params_of("{kind: model, file: /nonexistent/seg.omni}", "masking.segmenter"),
                              SegmenterContext{{"cam_chest"}, {"apple"}, ""}),
               ConfigError);
}

}  // namespace
}  // namespace omni::robot
