// Packing frames into the policy's uint8 RGB [N, 3, H, W] input: layout, resizing, masking,
// output size checks, buffer reuse.
#include "vision/image_pipeline.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "vision/image_packer.h"

namespace omni::robot {
namespace {

Params masking(const std::string& yaml) { return Params(YAML::Load(yaml), "masking"); }

// Pixel (x, y) of view v gets a colour that says where it is: B = x, G = y, R = 100 + v.
cv::Mat coordinate_image(int width, int height, int v) {
  cv::Mat m(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(x, y, 100 + v);
  }
  return m;
}

TEST(ImagePacker, WritesRgbPlanesInChwOrder) {
  ImagePacker packer(3, 4);
  const cv::Mat frame = coordinate_image(4, 3, 7);
  std::vector<std::uint8_t> out(3 * 3 * 4);
  packer.pack(frame, cv::Mat(), out);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 4; ++x) {
      const std::size_t i = static_cast<std::size_t>(y * 4 + x);
      EXPECT_EQ(out[0 * 12 + i], 107) << "R plane first";
      EXPECT_EQ(out[1 * 12 + i], y) << "G plane";
      EXPECT_EQ(out[2 * 12 + i], x) << "B plane last";
    }
  }
}

TEST(ImagePacker, ResizesByAreaAveraging) {
  // 2x2 blocks of one colour each -> one pixel each at half size, exactly.
  cv::Mat frame(4, 6, CV_8UC3);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 6; ++x) frame.at<cv::Vec3b>(y, x) = cv::Vec3b(10 * (x / 2), 50 + 10 * (y / 2), 200);
  }
  // One pixel of the top-left block differs: the area average of that block is the mean.
  frame.at<cv::Vec3b>(0, 0) = cv::Vec3b(40, 50, 200);
  ImagePacker packer(2, 3);
  std::vector<std::uint8_t> out(3 * 2 * 3);
  packer.pack(frame, cv::Mat(), out);
  EXPECT_EQ(out[2 * 6 + 0], 10);  // B of (0, 0): (40 + 0 + 0 + 0) / 4
  EXPECT_EQ(out[2 * 6 + 1], 10);  // B of (1, 0)
  EXPECT_EQ(out[2 * 6 + 2], 20);
  EXPECT_EQ(out[1 * 6 + 3], 60);  // G of (0, 1)
  EXPECT_EQ(out[0 * 6 + 5], 200);
}

TEST(ImagePacker, BlacksOutTheBackgroundBeforeResizing) {
  const cv::Mat frame(4, 4, CV_8UC3, cv::Scalar(40, 80, 120));
  cv::Mat keep = cv::Mat::zeros(4, 4, CV_8UC1);
  keep(cv::Rect(0, 0, 2, 2)).setTo(255);     // the top-left block kept whole
  keep.at<std::uint8_t>(3, 3) = 255;         // one pixel of the bottom-right block
  ImagePacker packer(2, 2);
  std::vector<std::uint8_t> out(3 * 2 * 2);
  packer.pack(frame, keep, out);
  EXPECT_EQ(out[0 * 4 + 0], 120);  // R top-left: kept
  EXPECT_EQ(out[0 * 4 + 1], 0);    // top-right: background
  EXPECT_EQ(out[0 * 4 + 3], 30);   // bottom-right: a quarter of the block kept -> 120 / 4
  EXPECT_EQ(out[2 * 4 + 3], 10);   // its B: 40 / 4
  EXPECT_THROW(packer.pack(frame, cv::Mat::zeros(3, 3, CV_8UC1), out), omni::Error);
  std::vector<std::uint8_t> wrong(5);
  EXPECT_THROW(packer.pack(frame, keep, wrong), omni::Error);
}

// Random BGR noise (a fixed seed): every pixel different, the hardest case for a resize.
cv::Mat noise_image(int width, int height, int seed) {
  cv::Mat m(height, width, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// Our one-pass packing against OpenCV's separate passes (mask, cv::resize, split): within
// one grey level everywhere (rounding of exact halves may differ).
void expect_like_opencv(const cv::Mat& frame, const cv::Mat& keep, int height, int width, int interpolation) {
  ImagePacker packer(height, width);
  std::vector<std::uint8_t> out(3 * static_cast<std::size_t>(height * width));
  packer.pack(frame, keep, out);
  cv::Mat masked = cv::Mat::zeros(frame.size(), CV_8UC3), expected;
  frame.copyTo(masked, keep.empty() ? cv::Mat(frame.size(), CV_8UC1, cv::Scalar(255)) : keep);
  cv::resize(masked, expected, cv::Size(width, height), 0, 0, interpolation);
  const std::size_t plane = static_cast<std::size_t>(height * width);
  int worst = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const cv::Vec3b e = expected.at<cv::Vec3b>(y, x);
      const std::size_t i = static_cast<std::size_t>(y * width + x);
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(out[(2 - c) * plane + i] - e[c]));
    }
  }
  EXPECT_LE(worst, 1) << frame.cols << "x" << frame.rows << " -> " << width << "x" << height;
}

TEST(ImagePacker, AreaDownscaleMatchesOpenCvInterArea) {
  expect_like_opencv(noise_image(640, 480, 1), cv::Mat(), 240, 320, cv::INTER_AREA);  // 2:1, the block path
  expect_like_opencv(noise_image(96, 72, 2), cv::Mat(), 24, 32, cv::INTER_AREA);      // 3:1
  expect_like_opencv(noise_image(100, 75, 3), cv::Mat(), 36, 47, cv::INTER_AREA);     // fractional spans
  expect_like_opencv(noise_image(640, 480, 4), cv::Mat(), 224, 224, cv::INTER_AREA);  // different per axis
}

TEST(ImagePacker, UpscaleIsBilinear) {
  expect_like_opencv(noise_image(40, 30, 5), cv::Mat(), 75, 100, cv::INTER_LINEAR);
  expect_like_opencv(noise_image(64, 48, 6), cv::Mat(), 96, 64, cv::INTER_LINEAR);  // x same, y up
}

TEST(ImagePacker, MasksWhileResizing) {
  cv::Mat keep = cv::Mat::zeros(75, 100, CV_8UC1);
  cv::circle(keep, {40, 30}, 20, cv::Scalar(255), cv::FILLED);
  expect_like_opencv(noise_image(100, 75, 7), keep, 36, 47, cv::INTER_AREA);
  cv::Mat keep2 = cv::Mat::zeros(480, 640, CV_8UC1);
  cv::rectangle(keep2, {101, 77, 213, 150}, cv::Scalar(255), cv::FILLED);
  expect_like_opencv(noise_image(640, 480, 8), keep2, 240, 320, cv::INTER_AREA);
}

TEST(ImagePipeline, ModeNoneKeepsEveryPixelOfEveryView) {
  ImagePipeline pipeline(masking("{mode: none}"), {}, {"a", "b"}, 6, 8, "");
  std::vector<Frame> frames(2);
  frames[0].bgr = coordinate_image(8, 6, 0);
  frames[1].bgr = coordinate_image(8, 6, 1);
  std::vector<std::uint8_t> out(2 * 3 * 6 * 8);
  pipeline.process(frames, out);
  const std::size_t plane = 6 * 8;
  for (std::size_t v = 0; v < 2; ++v) {
    const std::uint8_t* view = out.data() + v * 3 * plane;
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 8; ++x) {
        const std::size_t i = static_cast<std::size_t>(y * 8 + x);
        ASSERT_EQ(view[i], 100 + v);
        ASSERT_EQ(view[plane + i], y);
        ASSERT_EQ(view[2 * plane + i], x);
      }
    }
    EXPECT_EQ(cv::countNonZero(pipeline.mask(v)), 6 * 8);
  }
  EXPECT_EQ(pipeline.counters().frames, 1u);
  EXPECT_EQ(pipeline.counters().segmentations, 0u);
}

TEST(ImagePipeline, ModeBackgroundBlacksOutAllButTheMaskImage) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "image_pipeline_test";
  std::filesystem::create_directories(dir);
  cv::Mat keep = cv::Mat::zeros(6, 8, CV_8UC1);
  keep(cv::Rect(2, 1, 3, 2)).setTo(255);
  cv::imwrite((dir / "keep.png").string(), keep);
  ImagePipeline pipeline(masking("{mode: background, hand_dilation_px: 0, tracker: {kind: static},"
                                 " segmenter: {kind: mask_image, masks: {a: {all: keep.png}}}}"),
                         {"hand", "apple"}, {"a"}, 6, 8, dir.string());
  std::vector<Frame> frames(1);
  frames[0].bgr = coordinate_image(8, 6, 0);
  std::vector<std::uint8_t> out(3 * 6 * 8);
  pipeline.process(frames, out);
  const std::size_t plane = 6 * 8;
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 8; ++x) {
      const bool kept = keep.at<std::uint8_t>(y, x) != 0;
      const std::size_t i = static_cast<std::size_t>(y * 8 + x);
      EXPECT_EQ(out[i], kept ? 100 : 0);
      EXPECT_EQ(out[plane + i], kept ? y : 0);
      EXPECT_EQ(out[2 * plane + i], kept ? x : 0);
    }
  }
  EXPECT_EQ(cv::countNonZero(pipeline.mask(0) != keep), 0);
}

TEST(ImagePipeline, EachViewKeepsOnlyItsOwnPrompts) {
  // Two views of the same picture: a red apple and a skin-coloured hand. View a keeps both
  // prompts, view b (the task interpreter said so) only the hand.
  ImagePipeline pipeline(masking("{mode: background, hand_dilation_px: 0, segmenter: {kind: color}, tracker: {kind: static}}"),
                         {"hand", "apple"}, {"a", "b"}, 48, 64, "", {{"hand", "apple"}, {"hand"}});
  std::vector<Frame> frames(2);
  for (Frame& f : frames) {
    f.bgr = cv::Mat(48, 64, CV_8UC3, cv::Scalar(150, 140, 120));
    cv::circle(f.bgr, {16, 20}, 6, cv::Scalar(30, 30, 200), cv::FILLED);    // apple
    cv::circle(f.bgr, {44, 30}, 8, cv::Scalar(120, 170, 230), cv::FILLED);  // hand
  }
  std::vector<std::uint8_t> out(2 * 3 * 48 * 64);
  pipeline.process(frames, out);
  const auto kept = [&](std::size_t v, cv::Point at) { return pipeline.mask(v).at<std::uint8_t>(at) != 0; };
  EXPECT_TRUE(kept(0, {16, 20}));
  EXPECT_TRUE(kept(0, {44, 30}));
  EXPECT_FALSE(kept(1, {16, 20})) << "view b does not keep the apple";
  EXPECT_TRUE(kept(1, {44, 30}));
  // A view's prompt must be one of the prompts; a list per view, for every view.
  EXPECT_THROW(ImagePipeline(masking("{mode: background, segmenter: {kind: color}}"), {"hand"}, {"a", "b"}, 6, 8, "",
                             {{"hand"}, {"apple"}}),
               omni::Error);
  EXPECT_THROW(ImagePipeline(masking("{mode: background, segmenter: {kind: color}}"), {"hand"}, {"a", "b"}, 6, 8, "",
                             {{"hand"}}),
               omni::Error);
}

TEST(ImagePipeline, RejectsWrongSizesAndBadSections) {
  ImagePipeline pipeline(masking("{mode: none}"), {}, {"a", "b"}, 6, 8, "");
  std::vector<Frame> frames(2);
  frames[0].bgr = coordinate_image(8, 6, 0);
  frames[1].bgr = coordinate_image(8, 6, 1);
  std::vector<std::uint8_t> small(2 * 3 * 6 * 8 - 1);
  EXPECT_THROW(pipeline.process(frames, small), omni::Error);
  std::vector<std::uint8_t> out(2 * 3 * 6 * 8);
  EXPECT_THROW(pipeline.process(std::span<const Frame>(frames.data(), 1), out), omni::Error);
  frames[1].bgr = cv::Mat();
  EXPECT_THROW(pipeline.process(frames, out), omni::Error);
  EXPECT_THROW(ImagePipeline(masking("{mode: none, dilation: 3}"), {}, {"a"}, 6, 8, ""), ConfigError);
  EXPECT_THROW(ImagePipeline(masking("{mode: hand}"), {"apple"}, {"a"}, 6, 8, ""), ConfigError);
  EXPECT_THROW(ImagePipeline(masking("{mode: background, hand_dilation_px: -1}"), {"hand"}, {"a"}, 6, 8, ""), ConfigError);
  EXPECT_THROW(ImagePipeline(masking("{}"), {"hand"}, {}, 6, 8, ""), ConfigError);
}

TEST(ImagePipeline, ReusesItsBuffersFromFrameToFrame) {
  ImagePipeline pipeline(masking("{mode: background, segmenter: {kind: color}, resegment_every: 4}"), {"hand", "apple"},
                         {"a", "b"}, 24, 32, "");
  std::vector<Frame> frames(2);
  for (Frame& f : frames) {
    f.bgr = cv::Mat(48, 64, CV_8UC3, cv::Scalar(150, 140, 120));
    cv::circle(f.bgr, {20, 20}, 6, cv::Scalar(30, 30, 200), cv::FILLED);
    cv::circle(f.bgr, {40, 30}, 8, cv::Scalar(120, 170, 230), cv::FILLED);
  }
  std::vector<std::uint8_t> out(2 * 3 * 24 * 32);
  pipeline.process(frames, out);
  const std::uint8_t* mask_data[2] = {pipeline.mask(0).data, pipeline.mask(1).data};
  for (int i = 0; i < 10; ++i) {
    cv::circle(frames[0].bgr, {40 + i % 3, 30}, 8, cv::Scalar(120, 170, 230), cv::FILLED);
    pipeline.process(frames, out);
    EXPECT_EQ(pipeline.mask(0).data, mask_data[0]);
    EXPECT_EQ(pipeline.mask(1).data, mask_data[1]);
  }
  EXPECT_EQ(pipeline.counters().frames, 11u);
  // Every view segmented on the first frame, then again every 4th frame (frames 4 and 8).
  EXPECT_EQ(pipeline.counters().segmentations, 2u * 3u);
  pipeline.reset();
  pipeline.process(frames, out);
  EXPECT_EQ(pipeline.counters().segmentations, 2u * 4u);
}

}  // namespace
}  // namespace omni::robot
