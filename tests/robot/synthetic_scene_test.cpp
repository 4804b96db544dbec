// The synthetic scene: deterministic pictures, forward kinematics, the grasp, ground truth.
#include "camera/synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <set>
#include <vector>

#include "expert_drive.h"

namespace omni::robot {
namespace {

constexpr Viewpoint kViews[] = {Viewpoint::kHead, Viewpoint::kChest, Viewpoint::kWrist};
const cv::Size kSize(320, 240);

SyntheticScene default_scene() { return SyntheticScene(Params(YAML::Node(), "scene")); }

cv::Point2d centroid(const cv::Mat& mask) {
  const cv::Moments m = cv::moments(mask, true);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

TEST(SyntheticScene, SameStateSequenceGivesIdenticalPixels) {
  SyntheticScene a = default_scene(), b = default_scene();
  testing::ExpertDrive drive(a);
  cv::Mat image_a, image_b, image_replay;
  for (int tick = 0; tick < 150; tick += 1) {
    const std::vector<double>& q = drive.advance(1);
    b.step(q);
    b.step(q);  // stepping twice with the same state changes nothing
    for (Viewpoint v : kViews) {
      a.render(v, kSize, image_a);
      b.render(v, kSize, image_b);
      ASSERT_EQ(cv::norm(image_a, image_b, cv::NORM_INF), 0) << "tick " << tick;
    }
  }
  EXPECT_EQ(a.object_held(), b.object_held());
}

TEST(SyntheticScene, DifferentSeedsPlaceTheObjectElsewhere) {
  SyntheticScene a = default_scene();
  SyntheticScene b(Params(YAML::Load("{seed: 8}"), "scene"));
  EXPECT_GT(cv::norm(a.object_position() - b.object_position()), 1e-3);
}

TEST(SyntheticScene, ForwardKinematicsFollowsTheDocumentedMap) {
  std::vector<double> q(SyntheticScene::kStateDim, 0.0);
  // Straight arm, level: reach 0.6 m ahead of the shoulder at its height.
  cv::Vec3d p = SyntheticScene::hand_position_for(q);
  EXPECT_NEAR(p[0], 0.0, 1e-12);
  EXPECT_NEAR(p[1], -0.05 + 0.6, 1e-12);
  EXPECT_NEAR(p[2], 0.35, 1e-12);
  // Yaw 90 degrees: the same reach along +x.
  q[0] = M_PI / 2;
  p = SyntheticScene::hand_position_for(q);
  EXPECT_NEAR(p[0], 0.6, 1e-12);
  EXPECT_NEAR(p[1], -0.05, 1e-12);
  // Elbow bent 90 degrees with the upper arm level: forearm straight down.
  q[0] = 0;
  q[3] = M_PI / 2;
  p = SyntheticScene::hand_position_for(q);
  EXPECT_NEAR(p[1], -0.05 + 0.3, 1e-12);
  EXPECT_NEAR(p[2], 0.35 - 0.3, 1e-12);
}

TEST(SyntheticScene, TheHandMovesWhenTheArmJointsChange) {
  SyntheticScene scene = default_scene();
  std::vector<double> q(scene.home().begin(), scene.home().end());
  scene.step(q);
  cv::Mat before, after, image_before, image_after;
  scene.hand_mask(Viewpoint::kHead, kSize, before);
  scene.render(Viewpoint::kHead, kSize, image_before);
  q[0] += 0.3;  // yaw towards +x: the hand moves right in the head view (it looks along +y)
  scene.step(q);
  scene.hand_mask(Viewpoint::kHead, kSize, after);
  scene.render(Viewpoint::kHead, kSize, image_after);
  ASSERT_GT(cv::countNonZero(before), 50);
  ASSERT_GT(cv::countNonZero(after), 50);
  EXPECT_GT(centroid(after).x - centroid(before).x, 10.0);
  EXPECT_GT(cv::norm(image_before, image_after, cv::NORM_L1), 0);
}

TEST(SyntheticScene, FingersSpreadWithTheHandDof) {
  SyntheticScene scene = default_scene();
  std::vector<double> q(scene.home().begin(), scene.home().end());
  scene.step(q);
  cv::Mat open, closed;
  scene.hand_mask(Viewpoint::kHead, kSize, open);
  for (std::size_t i = 7; i < 13; ++i) q[i] = 1.0;
  scene.step(q);
  scene.hand_mask(Viewpoint::kHead, kSize, closed);
  EXPECT_LT(cv::countNonZero(closed), cv::countNonZero(open) * 0.9);
  EXPECT_DOUBLE_EQ(scene.hand_closure(), 1.0);
}

TEST(SyntheticScene, TheExpertGraspsLiftsAndTheObjectDropsWhenTheHandOpens) {
  SyntheticScene scene = default_scene();
  const cv::Vec3d start = scene.object_position();
  const cv::Rect box_start = scene.object_box(Viewpoint::kHead, kSize);
  testing::ExpertDrive drive(scene);
  int picked_at = -1;
  for (int tick = 1; tick <= 300 && picked_at < 0; ++tick) {
    drive.advance(1);
    if (scene.object_held()) picked_at = tick;
  }
  ASSERT_GT(picked_at, 15) << "the expert reaches before it grasps";
  drive.advance(120);
  ASSERT_TRUE(scene.object_held());
  const cv::Vec3d lifted = scene.object_position();
  EXPECT_GT(lifted[2] - start[2], 0.12);  // lifted with the hand
  EXPECT_NEAR(lifted[0], start[0], 0.01);
  EXPECT_NE(scene.object_box(Viewpoint::kHead, kSize), box_start);
  // Opening the hand drops it onto the table where it is.
  std::vector<double> q = drive.state();
  for (std::size_t i = 7; i < 13; ++i) q[i] = 0.0;
  scene.step(q);
  EXPECT_FALSE(scene.object_held());
  EXPECT_NEAR(scene.object_position()[2], start[2], 1e-12);
  EXPECT_NEAR(scene.object_position()[0], lifted[0], 1e-12);
}

TEST(SyntheticScene, EpisodesDrawTheirWorldsFromTheSeedWithinTheRegions) {
  const Params params(YAML::Load("{seed: 3, object: {region: [-0.1, 0.1, 0.38, 0.44]}, distractors: {count: [1, 4]}}"),
                      "scene");
  std::set<double> xs;
  for (int e = 0; e < 20; ++e) {
    const SyntheticScene scene(params, e);
    const cv::Vec3d p = scene.object_position();
    EXPECT_GE(p[0], -0.1);
    EXPECT_LE(p[0], 0.1);
    EXPECT_GE(p[1], 0.38);
    EXPECT_LE(p[1], 0.44);
    EXPECT_EQ(scene.seed(), 3 + e);
    xs.insert(p[0]);
    const SyntheticScene again(params, e);
    EXPECT_EQ(again.object_position(), p) << "the same episode draws the same world";
  }
  EXPECT_EQ(xs.size(), 20u);
}

TEST(SyntheticScene, LightingChangesThePixelsOfTheHandAndTheObject) {
  const SyntheticScene plain(Params(YAML::Load("{seed: 5}"), "scene"));
  const SyntheticScene dim(Params(YAML::Load("{seed: 5, lighting: {gain: [0.7, 0.7]}}"), "scene"));
  cv::Mat a, b, object;
  plain.render(Viewpoint::kHead, kSize, a);
  dim.render(Viewpoint::kHead, kSize, b);
  plain.object_mask(Viewpoint::kHead, kSize, object);
  ASSERT_GT(cv::countNonZero(object), 20);
  const cv::Scalar lit = cv::mean(a, object), dark = cv::mean(b, object);
  EXPECT_NEAR(dark[2], lit[2] * 0.7, 1.0) << "the apple's red under the dimmer light";
}

TEST(SyntheticScene, AnObstructionHidesPartOfTheObject) {
  const SyntheticScene open(Params(YAML::Load("{seed: 5}"), "scene"));
  const SyntheticScene blocked(Params(YAML::Load("{seed: 5, obstruction: {enabled: true}}"), "scene"));
  cv::Mat seen, hidden;
  for (Viewpoint v : {Viewpoint::kHead, Viewpoint::kChest}) {
    open.object_mask(v, kSize, seen);
    blocked.object_mask(v, kSize, hidden);
    EXPECT_LT(cv::countNonZero(hidden), cv::countNonZero(seen) * 0.9);
    EXPECT_GT(cv::countNonZero(hidden), 0) << "partly, not wholly";
  }
}

TEST(SyntheticScene, APushMovesTheObjectOnceAndTheExpertStillPicksIt) {
  SyntheticScene scene(Params(YAML::Load("{seed: 5, push: {enabled: true, distance: [0.04, 0.04]}}"), "scene"));
  const cv::Vec3d start = scene.object_position();
  testing::ExpertDrive drive(scene);
  drive.advance(200);
  EXPECT_TRUE(scene.object_held());
  SyntheticScene still(Params(YAML::Load("{seed: 5, push: {enabled: true, distance: [0.04, 0.04]}}"), "scene"));
  testing::ExpertDrive reach(still);
  for (int tick = 0; tick < 200 && cv::norm(still.object_position() - start) < 1e-9; ++tick) reach.advance(1);
  EXPECT_NEAR(cv::norm(still.object_position() - start), 0.04, 1e-9) << "pushed by the configured distance";
  const cv::Vec3d pushed = still.object_position();
  for (int tick = 0; tick < 10 && !still.object_held(); ++tick) {
    reach.advance(1);
    if (!still.object_held()) {
      EXPECT_EQ(still.object_position(), pushed) << "pushed once only";
    }
  }
}

TEST(SyntheticScene, GroundTruthMasksMatchTheDrawnColours) {
  SyntheticScene scene = default_scene();
  cv::Mat image, hand, object;
  for (Viewpoint v : kViews) {
    scene.render(v, kSize, image);
    scene.hand_mask(v, kSize, hand);
    scene.object_mask(v, kSize, object);
    ASSERT_GT(cv::countNonZero(hand), 0);
    int hand_pixels = 0, skin = 0, object_pixels = 0, red = 0;
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        const cv::Vec3b c = image.at<cv::Vec3b>(y, x);
        if (hand.at<std::uint8_t>(y, x)) {
          ++hand_pixels;
          skin += c[2] > c[1] && c[1] > c[0];  // skin tones: R > G > B
        }
        if (object.at<std::uint8_t>(y, x)) {
          ++object_pixels;
          red += c == cv::Vec3b(30, 30, 200);
        }
      }
    }
    EXPECT_EQ(skin, hand_pixels);
    EXPECT_EQ(red, object_pixels);
    // The object's box holds its visible pixels.
    const cv::Rect box = scene.object_box(v, kSize);
    if (object_pixels > 0) {
      EXPECT_EQ(cv::countNonZero(object(box)), object_pixels);
    }
  }
}

TEST(SyntheticScene, RenderingReusesTheImage) {
  SyntheticScene scene = default_scene();
  cv::Mat image;
  scene.render(Viewpoint::kHead, kSize, image);
  const std::uint8_t* data = image.data;
  std::vector<double> q(scene.home().begin(), scene.home().end());
  for (int i = 0; i < 5; ++i) {
    q[0] += 0.05;
    scene.step(q);
    scene.render(Viewpoint::kHead, kSize, image);
    scene.render(Viewpoint::kWrist, kSize, image);
  }
  EXPECT_EQ(image.data, data);
}

TEST(SyntheticScene, TableHomographyMapsTablePointsToTheirPixels) {
  SyntheticScene scene(Params(YAML::Load("{distractors: {count: 0}, object: {radius: 0.005, position: [0.1, 0.4]}}"), "scene"));
  // A small object lying on the table is almost a table point (its centre is 5 mm up, a
  // pixel or two of parallax): its box is about where H maps the point.
  const cv::Matx33d h = scene.table_to_pixels(Viewpoint::kHead, kSize);
  const cv::Vec3d p = h * cv::Vec3d(0.1, 0.4, 1.0);
  const cv::Rect box = scene.object_box(Viewpoint::kHead, kSize);
  ASSERT_FALSE(box.empty());
  EXPECT_NEAR(p[0] / p[2], box.x + (box.width - 1) / 2.0, 2.5);
  EXPECT_NEAR(p[1] / p[2], box.y + (box.height - 1) / 2.0, 2.5);
  EXPECT_THROW(scene.table_to_pixels(Viewpoint::kWrist, kSize), omni::Error);
}

TEST(SyntheticScene, ConfigErrorsNameTheKey) {
  try {
    SyntheticScene scene(Params(YAML::Load("{table_color: [1, 2]}"), "scene"));
    FAIL() << "accepted a colour of two numbers";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.table_color"), std::string::npos) << e.what();
  }
  try {
    SyntheticScene scene(Params(YAML::Load("{object: {radius: 0.03, colour: [1, 2, 3]}}"), "scene"));
    FAIL() << "accepted an unknown key";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.object.colour"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SyntheticScene(Params(YAML::Load("{viewpoints: {head: {eye: [0, 0, 1], target: [0, 0, 1]}}}"), "scene")),
               ConfigError);
  SyntheticScene scene = default_scene();
  std::vector<double> short_state(5, 0.0);
  EXPECT_THROW(scene.step(short_state), omni::Error);
}

}  // namespace
}  // namespace omni::robot
