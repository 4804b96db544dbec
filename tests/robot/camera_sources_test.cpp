// The camera sources: video files and image folders written here, loop on and off, the end
// of a source; a missing V4L2 device; a live camera closed by a failed grab and reopened with
// backoff; a network (MJPEG over HTTP) camera that stalls and drops, against the fake one;
// the synthetic camera over the shared scene.
#include "camera/camera.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <fstream>

#include "camera/reopening_camera.h"
#include "camera/synthetic_scene.h"
#include "core/clock.h"
#include "fakes/fake_mjpeg_camera.h"
#include "test_files.h"

namespace omni::robot {
namespace {

std::filesystem::path temp_dir(const std::string& name) { return testing::scratch_dir("camera_sources_" + name); }

std::unique_ptr<Camera> open(const std::string& yaml, const CameraContext& context = {}) {
  return open_camera(Params(YAML::Load(yaml), "cameras[0]"), context);
}

// Frame i is one flat colour, far from the others (survives lossy codecs).
cv::Scalar colour_of(int i) { return cv::Scalar(40 * i, 255 - 40 * i, 128); }

TEST(VideoCamera, PlaysTheFileThenEndsOrLoops) {
  const std::filesystem::path dir = temp_dir("video");
  const std::string path = (dir / "clip.avi").string();
  {
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened()) << "OpenCV cannot write MJPG .avi here";
    for (int i = 0; i < 5; ++i) writer.write(cv::Mat(48, 64, CV_8UC3, colour_of(i)));
  }
  const auto near = [](const cv::Mat& image, const cv::Scalar& expected) {
    const cv::Scalar mean = cv::mean(image);
    for (int c = 0; c < 3; ++c) {
      if (std::abs(mean[c] - expected[c]) > 6) return false;
    }
    return true;
  };
  Frame frame;
  {
    const std::unique_ptr<Camera> camera = open("{name: cam_high, source: video, path: " + path + "}");
    EXPECT_EQ(camera->name(), "cam_high");
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(camera->grab(1000 + i, frame)) << "frame " << i;
      EXPECT_EQ(frame.bgr.size(), cv::Size(64, 48));
      EXPECT_EQ(frame.bgr.type(), CV_8UC3);
      EXPECT_TRUE(near(frame.bgr, colour_of(i))) << "frame " << i << " mean " << cv::mean(frame.bgr);
      EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(i));
      EXPECT_EQ(frame.stamp, 1000 + i);
    }
    EXPECT_FALSE(camera->grab(2000, frame));  // the end, without loop
  }
  {
    CameraContext context;
    context.config_dir = dir.string();
    const std::unique_ptr<Camera> camera = open("{name: cam_high, source: video, path: clip.avi, loop: true}", context);
    for (int i = 0; i < 12; ++i) {
      ASSERT_TRUE(camera->grab(i, frame)) << "grab " << i;
      EXPECT_TRUE(near(frame.bgr, colour_of(i % 5))) << "grab " << i;
    }
  }
  EXPECT_THROW(open("{name: cam_high, source: video, path: " + (dir / "missing.avi").string() + "}"), ConfigError);
}

TEST(ImageFolderCamera, ReadsTheFilesInNameOrder) {
  const std::filesystem::path dir = temp_dir("images");
  // Written out of order, plus files that are not images.
  for (int i : {2, 0, 1}) {
    cv::Mat image(10, 12, CV_8UC3, colour_of(i));
    image.at<cv::Vec3b>(0, 0) = cv::Vec3b(static_cast<std::uint8_t>(i), 0, 0);
    cv::imwrite((dir / ("frame_00" + std::to_string(i) + ".png")).string(), image);
  }
  std::ofstream(dir / "notes.txt") << "not an image";
  std::filesystem::create_directories(dir / "sub.png");
  Frame frame;
  {
    const std::unique_ptr<Camera> camera = open("{name: cam_low, source: images, path: " + dir.string() + "}");
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(camera->grab(i, frame));
      EXPECT_EQ(frame.bgr.at<cv::Vec3b>(0, 0)[0], i) << "name order";
      EXPECT_EQ(frame.bgr.at<cv::Vec3b>(5, 5), cv::Vec3b(40 * i, 255 - 40 * i, 128));  // lossless
    }
    EXPECT_FALSE(camera->grab(3, frame));
    EXPECT_FALSE(camera->grab(4, frame));
  }
  {
    const std::unique_ptr<Camera> camera = open("{name: cam_low, source: images, path: " + dir.string() + ", loop: true}");
    const std::uint8_t* data = nullptr;
    for (int i = 0; i < 7; ++i) {
      ASSERT_TRUE(camera->grab(i, frame));
      EXPECT_EQ(frame.bgr.at<cv::Vec3b>(0, 0)[0], i % 3);
      if (i == 0) data = frame.bgr.data;
      EXPECT_EQ(frame.bgr.data, data) << "the frame's buffer is reused";
    }
  }
  const std::filesystem::path empty = temp_dir("images_empty");
  EXPECT_THROW(open("{name: cam_low, source: images, path: " + empty.string() + "}"), ConfigError);
  EXPECT_THROW(open("{name: cam_low, source: images, path: " + (dir / "nope").string() + "}"), ConfigError);
  // A file that claims to be an image but is not: a clear error at the grab.
  const std::filesystem::path broken = temp_dir("images_broken");
  std::ofstream(broken / "a.png") << "garbage";
  const std::unique_ptr<Camera> camera = open("{name: cam_low, source: images, path: " + broken.string() + "}");
  try {
    camera->grab(0, frame);
    FAIL();
  } catch (const omni::Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.png"), std::string::npos) << e.what();
  }
}

TEST(V4l2Camera, AMissingDeviceIsAClearError) {
  const std::string device = "/dev/v4l/by-id/usb-NoSuchCamera-video-index0";
  try {
    open("{name: cam_high, source: v4l2, device: " + device + "}");
    FAIL() << "opened a device that does not exist";
  } catch (const omni::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(device), std::string::npos) << message;
    EXPECT_NE(message.find("cam_high"), std::string::npos) << message;
  }
  EXPECT_THROW(open("{name: cam_high, source: v4l2, device: /dev/video99, fourcc: YUV}"), ConfigError);
}

std::string stream_yaml(const fakes::FakeMjpegCamera& fake, int width = 160, const std::string& read_timeout_s = "0.3") {
  return "{name: cam_wrist, source: stream, url: '" + fake.url() + "', width: " + std::to_string(width) +
         ", height: 120, read_timeout_s: " + read_timeout_s + ", reconnect_initial_s: 0.1, reconnect_max_s: 0.2}";
}

// Grabs until one throws (frames the stream had buffered come first); at most `tries`.
bool throws_within(Camera& camera, Frame& frame, Nanos now, int tries) {
  for (int i = 0; i < tries; ++i) {
    try {
      camera.grab(now, frame);
    } catch (const omni::Error&) {
      return true;
    }
  }
  return false;
}

TEST(StreamCamera, ReadsAnMjpegStreamAndComesBackAfterAStallAndADrop) {
  fakes::FakeMjpegCamera fake;
  std::unique_ptr<Camera> camera = open(stream_yaml(fake));
  constexpr Nanos s = 1'000'000'000;
  Frame frame;
  ASSERT_TRUE(camera->grab(0, frame));
  EXPECT_EQ(frame.bgr.cols, 160);
  EXPECT_EQ(frame.bgr.rows, 120);
  EXPECT_EQ(frame.bgr.type(), CV_8UC3);
  const cv::Mat first = frame.bgr.clone();
  ASSERT_TRUE(camera->grab(0, frame));
  EXPECT_GT(cv::norm(first, frame.bgr, cv::NORM_L1), 0) << "consecutive frames of the stream are the same picture";

  fake.stall(true);  // the connection stays open, nothing arrives: read_timeout_s ends the wait
  EXPECT_TRUE(throws_within(*camera, frame, 1 * s, 100)) << "a stalled stream kept delivering";
  fake.stall(false);
  ASSERT_TRUE(camera->grab(2 * s, frame)) << "reopened after the backoff";
  EXPECT_EQ(fake.connections(), 2u);

  fake.drop_clients();  // the camera went away: the stream ends
  EXPECT_TRUE(throws_within(*camera, frame, 3 * s, 100)) << "a dropped stream kept delivering";
  ASSERT_TRUE(camera->grab(4 * s, frame));
  EXPECT_EQ(fake.connections(), 3u);
}

TEST(StreamCamera, AWrongSizeOrAnUnreachableStreamIsAClearError) {
  fakes::FakeMjpegCamera fake;
  std::unique_ptr<Camera> camera = open(stream_yaml(fake, 320));
  Frame frame;
  try {
    camera->grab(0, frame);
    FAIL() << "a 160x120 stream passed as 320x120";
  } catch (const omni::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not 320x120"), std::string::npos) << e.what();
  }
  try {
    open("{name: cam_wrist, source: stream, url: 'http://127.0.0.1:1/stream.mjpg'}");
    FAIL() << "opened a stream nobody serves";
  } catch (const omni::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam_wrist"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open(stream_yaml(fake, 160, "0")), ConfigError);
}

TEST(CameraRegistry, UnknownSourcesAndKeysAreConfigErrors) {
  try {
    open("{name: cam_high, source: webcam}");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras[0].source"), std::string::npos) << e.what();
  }
  const std::filesystem::path dir = temp_dir("keys");
  cv::imwrite((dir / "a.png").string(), cv::Mat::zeros(4, 4, CV_8UC3));
  try {
    open("{name: cam_high, source: images, path: " + dir.string() + ", lop: true}");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras[0].lop"), std::string::npos) << e.what();
  }
}

TEST(SyntheticCamera, DrawsTheSharedSceneWhereTheRobotStateSaysAndStepsIt) {
  CameraContext context;
  context.scene = std::make_shared<SyntheticScene>(Params(YAML::Node(), "scene"));
  std::vector<double> state(context.scene->home().begin(), context.scene->home().end());
  context.read_robot_state = [&](std::span<double> q) { std::copy(state.begin(), state.end(), q.begin()); };
  context.state_dim = state.size();
  const std::unique_ptr<Camera> head = open("{name: cam_high, source: synthetic, viewpoint: head, width: 320, height: 240}", context);
  const std::unique_ptr<Camera> wrist = open("{name: cam_wrist, source: synthetic, viewpoint: wrist}", context);
  Frame frame, wrist_frame;
  cv::Mat expected;
  // A moved arm: both views show it, each grab drawn from the state it read.
  state[0] = 0.2;
  ASSERT_TRUE(head->grab(5, frame));
  ASSERT_TRUE(wrist->grab(5, wrist_frame));
  EXPECT_EQ(frame.bgr.size(), cv::Size(320, 240));
  EXPECT_EQ(wrist_frame.bgr.size(), cv::Size(640, 480));  // the scene's default size
  EXPECT_NEAR(context.scene->hand_position()[0], SyntheticScene::hand_position_for(state)[0], 1e-12);
  context.scene->render(Viewpoint::kHead, {320, 240}, expected);
  EXPECT_EQ(cv::norm(frame.bgr, expected, cv::NORM_INF), 0);
  EXPECT_EQ(frame.stamp, 5);
  EXPECT_EQ(frame.sequence, 0u);
  ASSERT_TRUE(head->grab(6, frame));
  EXPECT_EQ(frame.sequence, 1u);

  EXPECT_THROW(open("{name: a, source: synthetic}", CameraContext{}), ConfigError);  // no scene
  CameraContext small = context;
  small.state_dim = 7;
  EXPECT_THROW(open("{name: a, source: synthetic}", small), ConfigError);
  EXPECT_THROW(open("{name: a, source: synthetic, viewpoint: ceiling}", context), ConfigError);
}

// A device whose grabs and opens fail while the test says so.
struct FlakyDevice {
  bool grab_fails = false, open_fails = false;
  int opens = 0;
};

class FlakyCamera final : public Camera {
 public:
  explicit FlakyCamera(FlakyDevice& device) : device_(device) {}
  std::string_view name() const override { return "cam"; }
  bool grab(Nanos now, Frame& frame) override {
    if (device_.grab_fails) throw Error("flaky: grab failed");
    frame.bgr = cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
    frame.stamp = now;
    return true;
  }

 private:
  FlakyDevice& device_;
};

TEST(ReopeningCamera, AFailedGrabClosesTheSourceAndItReopensWithBackoff) {
  FlakyDevice device;
  const Params params(YAML::Load("{name: cam, reconnect_initial_s: 0.5, reconnect_max_s: 2}"), "cameras[0]");
  ReopeningCamera camera(params, [&]() -> std::unique_ptr<Camera> {
    ++device.opens;
    if (device.open_fails) throw Error("flaky: no such device");
    return std::make_unique<FlakyCamera>(device);
  });
  constexpr Nanos ms = 1'000'000;
  Frame frame;
  EXPECT_EQ(device.opens, 1) << "opened at construction";
  EXPECT_TRUE(camera.grab(0, frame));

  device.grab_fails = true;
  EXPECT_THROW(camera.grab(10 * ms, frame), Error);
  EXPECT_FALSE(camera.open()) << "the device is released after a failed grab";
  device.grab_fails = false;
  device.open_fails = true;
  try {
    camera.grab(100 * ms, frame);  // within the backoff: no reopen tried
    ADD_FAILURE() << "a closed camera delivered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("flaky: grab failed"), std::string::npos) << e.what();
  }
  EXPECT_EQ(device.opens, 1);
  EXPECT_THROW(camera.grab(510 * ms, frame), Error);  // reopen tried, the device is still away
  EXPECT_EQ(device.opens, 2);
  EXPECT_THROW(camera.grab(1200 * ms, frame), Error);  // the backoff doubled: 1 s from 510 ms
  EXPECT_EQ(device.opens, 2);
  device.open_fails = false;
  EXPECT_TRUE(camera.grab(1510 * ms, frame));
  EXPECT_EQ(device.opens, 3);
  EXPECT_EQ(camera.reopens(), 1u);
  EXPECT_TRUE(camera.open());
}

TEST(ReopeningCamera, AMissingDeviceAtStartIsAnError) {
  const Params params(YAML::Load("{name: cam}"), "cameras[0]");
  EXPECT_THROW(ReopeningCamera(params, []() -> std::unique_ptr<Camera> { throw Error("no such device"); }), Error);
  EXPECT_THROW(ReopeningCamera(Params(YAML::Load("{name: cam, reconnect_initial_s: 0}"), "cameras[0]"),
                               [] { return std::unique_ptr<Camera>(); }),
               ConfigError);
}

}  // namespace
}  // namespace omni::robot
