// The pictures: the annotated video decodes with the right frame count and size, snapshots
// come every N ticks, overlays really change the pixels where they should, and the latency
// histogram is a PNG with one panel per series.
#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "test_files.h"
#include "viz/annotator.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) { return testing::scratch_dir(name); }

Params outputs_section(const std::string& yaml) { return Params(YAML::Load(yaml), "outputs"); }

// Two 40x32 views (the tiny golden model's size), half of each masked, attention [2, 1, 2].
AnnotatedTick make_tick(std::uint64_t tick) {
  AnnotatedTick t;
  for (int v = 0; v < 2; ++v) {
    t.views.emplace_back(32, 40, CV_8UC3, cv::Scalar(40.0 + 60 * v, 120, 200));
    cv::Mat mask(32, 40, CV_8UC1, cv::Scalar(0));
    mask(cv::Rect(0, 0, 20, 32)).setTo(255);  // keep the left half
    t.masks.push_back(mask);
  }
  t.attention = {0.0f, 1.0f, 1.0f, 0.0f};
  t.attention_height = 1;
  t.attention_width = 2;
  t.chunk.resize(4 * 13);
  for (int s = 0; s < 4; ++s) {
    for (int d = 0; d < 13; ++d) t.chunk[s * 13 + d] = 0.1f * d + 0.05f * s * static_cast<float>(tick % 5);
  }
  t.command.assign(13, 0.3);
  t.stamp = static_cast<Nanos>(tick) * 33'333'333;
  t.tick = tick;
  return t;
}

TEST(Annotator, WritesADecodableVideoAndSnapshots) {
  const fs::path dir = temp_dir("video");
  const Params outputs = outputs_section("{video: true, snapshot_every: 4, tile_width: 160}");
  std::vector<std::string> paths;
  {
    Annotator annotator(outputs, dir.string(), {"cam_high", "cam_wrist"}, 4, 13);
    for (std::uint64_t tick = 0; tick < 10; ++tick) annotator.add(make_tick(tick));
    paths = annotator.finish();
  }
  // The video first, then the snapshots of ticks 0, 4 and 8.
  ASSERT_EQ(paths.size(), 4u);
  EXPECT_EQ(fs::path(paths[0]).filename(), "annotated.avi");
  EXPECT_EQ(fs::path(paths[1]).filename(), "snapshot_000000.png");
  EXPECT_EQ(fs::path(paths[3]).filename(), "snapshot_000008.png");

  // Two 160-wide tiles side by side (height 160 * 32 / 40 = 128), the plot below.
  cv::VideoCapture capture(paths[0]);
  ASSERT_TRUE(capture.isOpened());
  cv::Mat frame;
  int frames = 0;
  while (capture.read(frame)) {
    EXPECT_EQ(frame.cols, 320);
    EXPECT_GT(frame.rows, 128);
    ++frames;
  }
  EXPECT_EQ(frames, 10);

  const cv::Mat snapshot = cv::imread(paths[1]);
  ASSERT_FALSE(snapshot.empty());
  EXPECT_EQ(snapshot.cols, 320);
  // The masked-out right half of a view is tinted; the kept left half is not. Compare with
  // the raw colour at points away from the labels and the contour: the heat-map (left
  // attention 0 -> blue, right 1 -> red) is blended over both.
  const cv::Vec3b kept = snapshot.at<cv::Vec3b>(100, 30), removed = snapshot.at<cv::Vec3b>(100, 130);
  const int kept_sum = kept[0] + kept[1] + kept[2], removed_sum = removed[0] + removed[1] + removed[2];
  EXPECT_GT(kept_sum, removed_sum) << "the background tint darkens the masked-out half";
  // The plot panel is white with coloured lines: not all one colour.
  const cv::Mat plot = snapshot(cv::Rect(0, 128, 320, snapshot.rows - 128));
  cv::Mat gray;
  cv::cvtColor(plot, gray, cv::COLOR_BGR2GRAY);
  double low = 0, high = 0;
  cv::minMaxLoc(gray, &low, &high);
  EXPECT_EQ(high, 255);
  EXPECT_LT(low, 200);
}

TEST(Annotator, HeatMapFollowsTheAttention) {
  const fs::path dir = temp_dir("heat");
  const Params outputs = outputs_section("{video: false, snapshot_every: 1, tile_width: 160}");
  Annotator annotator(outputs, dir.string(), {"a", "b"}, 4, 13);
  AnnotatedTick tick = make_tick(0);
  tick.masks.clear();  // no masking: only the heat-map changes the view
  for (cv::Mat& view : tick.views) view.setTo(cv::Scalar(128, 128, 128));
  annotator.add(tick);
  const std::vector<std::string> paths = annotator.finish();
  ASSERT_EQ(paths.size(), 1u);  // no video
  const cv::Mat snapshot = cv::imread(paths[0]);
  ASSERT_FALSE(snapshot.empty());
  // JET: attention 0 is blue, 1 is red.
  const cv::Vec3b left = snapshot.at<cv::Vec3b>(100, 10), right = snapshot.at<cv::Vec3b>(100, 150);
  EXPECT_GT(left[0], left[2]);
  EXPECT_GT(right[2], right[0]);
}

TEST(Annotator, DrawsTheCaptionOnTheFirstFrameOnly) {
  const fs::path dir = temp_dir("caption");
  const Params outputs = outputs_section("{video: false, snapshot_every: 1, tile_width: 160}");
  Annotator annotator(outputs, dir.string(), {"a", "b"}, 4, 13);
  annotator.set_first_frame_caption({"task interpreter: rules, \"pick up the apple\"", "keep: hand, apple (every view)",
                                     std::string(400, 'x')});  // too long: cut to the width
  annotator.add(make_tick(0));
  annotator.add(make_tick(5));  // the same views and chunk again (a snapshot of its own)
  const std::vector<std::string> paths = annotator.finish();
  ASSERT_EQ(paths.size(), 2u);
  const cv::Mat first = cv::imread(paths[0]), second = cv::imread(paths[1]);
  ASSERT_FALSE(first.empty());
  ASSERT_EQ(first.size(), second.size());
  // The band at the bottom of the views (128 rows high at this tile width) differs, the top
  // of the views does not.
  const cv::Rect band(0, 128 - 40, 320, 40), top(0, 0, 320, 60);
  EXPECT_GT(cv::norm(first(band), second(band), cv::NORM_L1), 0);
  EXPECT_EQ(cv::norm(first(top), second(top), cv::NORM_INF), 0);
  EXPECT_LT(cv::mean(first(band))[1], cv::mean(second(band))[1]) << "the band is darkened behind the text";
}

TEST(Annotator, RejectsBadSettings) {
  const fs::path dir = temp_dir("bad");
  EXPECT_THROW(Annotator(outputs_section("{snapshot_every: -1}"), dir.string(), {"a"}, 4, 13), ConfigError);
  EXPECT_THROW(Annotator(outputs_section("{video_fps: 0}"), dir.string(), {"a"}, 4, 13), ConfigError);
  Annotator annotator(outputs_section("{}"), dir.string(), {"a"}, 4, 13);
  AnnotatedTick tick = make_tick(0);
  tick.views.resize(1);
  tick.views[0] = cv::Mat(8, 8, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(annotator.add(tick), Error);
  // Malformed optional parts are skipped, never read out of bounds.
  AnnotatedTick odd = make_tick(1);
  odd.views.resize(1);
  odd.masks.clear();
  odd.attention.resize(3);
  odd.chunk.resize(5);
  odd.command.clear();
  annotator.add(odd);
  EXPECT_EQ(annotator.finish().size(), 2u);  // the video and snapshot_000001.png (tick 1 is the first added)
}

TEST(Annotator, LatencyHistogramHasOnePanelPerSeries) {
  const fs::path dir = temp_dir("histogram");
  std::vector<double> capture, inference;
  for (int i = 0; i < 500; ++i) {
    capture.push_back(0.5 + 0.001 * (i % 37));
    inference.push_back(4.0 + 0.01 * (i % 91));
  }
  inference.push_back(std::nan(""));  // ignored
  const std::string path = (dir / "latency.png").string();
  write_latency_histogram(path, {{"capture", capture}, {"inference", inference}, {"send", {}}});
  const cv::Mat image = cv::imread(path);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 720);
  EXPECT_EQ(image.rows, 3 * 170);
  // Bars are drawn in the first two panels, none in the empty third.
  auto bar_pixels = [&](int panel) {
    cv::Mat roi = image(cv::Rect(0, panel * 170, 720, 170)), bars;
    cv::inRange(roi, cv::Scalar(190, 110, 30), cv::Scalar(210, 130, 50), bars);
    return cv::countNonZero(bars);
  };
  EXPECT_GT(bar_pixels(0), 500);
  EXPECT_GT(bar_pixels(1), 500);
  EXPECT_EQ(bar_pixels(2), 0);
}

}  // namespace
}  // namespace omni::robot
