// A small simulated world for closing the loop without hardware: a table seen by pinhole
// cameras ("head", "chest" fixed above and behind the robot, "wrist" riding on the hand), a
// red target object ("apple"), a few distractors and the robot's hand (a skin-coloured palm
// with five fingers whose length and spread follow the hand DOF), all driven by the robot's
// state vector.
//
//   scene:                        # the config section this reads (every key optional)
//     name: train                 # the variant's name, for reports (eval.json)
//     seed: 7                     # episode/trial i draws its world from seed + i: where the
//                                 #   object and distractors lie, how many, the light, the push
//     width: 640                  # default image size of the synthetic views
//     height: 480
//     table_color: [150, 140, 120]        # BGR, low saturation (never mistaken for a prompt)
//     floor_color: [70, 70, 70]
//     table_size: [1.0, 0.8]              # metres: x across, y away from the robot
//     object: {color: [30, 30, 200], radius: 0.035,
//              region: [-0.12, 0.12, 0.36, 0.46],   # [x0, x1, y0, y1]: where the seed places it
//              position: [0.05, 0.42]}               # fixed instead (optional)
//     distractors: {count: 3, size: 0.05,           # count: N or [low, high] (seeded)
//                   region: [-0.4, 0.4, 0.12, 0.7], # kept 0.14 m from the object
//                   colors: [200, 90, 40, 60, 160, 60, 180, 60, 140]}  # BGR triples
//     lighting: {gain: [1, 1], tint: [0, 0, 0]}   # every colour drawn x gain (seeded in [low, high]) + tint
//     obstruction: {enabled: false, size: 0.05, height: 0.09}  # a block in front of the object,
//                                 #   drawn over it (hides part of it; it does not collide)
//     push: {enabled: false, at_distance: 0.12, distance: [0.03, 0.05]}  # dynamic impact: the
//                                 #   object slides once (seeded direction and length) when the
//                                 #   palm first comes within at_distance of it (horizontally)
//     hand: {color: [120, 170, 230], palm_radius: 0.03, finger_length: 0.07}
//     home: [13 numbers]                  # the rest state (default: arm above the table, hand open)
//     viewpoints:                         # optional overrides of the camera poses
//       head:  {eye: [0, -0.30, 0.90], target: [0, 0.40, 0], focal: 0.9}   # focal in image widths
//       chest: {eye: [0, -0.32, 0.62], target: [0, 0.45, 0], focal: 0.9}
//       wrist: {back: 0.05, up: 0.12, ahead: 0.25, focal: 0.8}             # relative to the hand
//
// World frame: metres, the table top is z = 0, x across the table, y away from the robot,
// the arm's shoulder at (0, -0.05, 0.35).
//
// Forward kinematics (state in app units: 7 arm joints in radians, then 6 hand DOF 0..1):
//   q0 shoulder yaw    azimuth phi of the arm (0 = straight ahead along +y, positive towards +x)
//   q1 shoulder pitch  link 1 (0.30 m) elevation, up positive
//   q3 elbow           bend e; link 2 (0.30 m) elevation is q1 - q3
//   q4 wrist yaw       the hand's heading in the table plane is phi + q4
//   q2, q5, q6         roll the hand about its own axis: invisible in this drawing, ignored
//   reach rho = 0.30 cos q1 + 0.30 cos(q1 - q3), height z = 0.35 + 0.30 sin q1 + 0.30 sin(q1 - q3)
//   hand x = rho sin phi, y = -0.05 + rho cos phi
// Hand DOF: 0..3 little, ring, middle, index closure; 4 thumb bend; 5 thumb rotation. A
// finger shortens and folds towards the middle as it closes. The hand's closure is the mean
// of DOF 0..4.
//
// Grasp: when the hand's closure exceeds 0.6 with the palm within kGraspReach (horizontally)
// and kGraspHeight (vertically) of the object, the object is held: it keeps its offset to the hand and
// moves with it. Opening the hand below 0.4 drops it back onto the table where it is.
//
// Determinism: the scene's state changes only in step(q); the pictures are a function of
// that state. step() is idempotent (a second call with the same q changes nothing), so every
// synthetic view of a tick may call it with the state it reads before drawing.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/params.h"

namespace omni::robot {

enum class Viewpoint { kHead, kChest, kWrist };

// "head" | "chest" | "wrist"; throws ConfigError naming `params.key_path(key)` otherwise.
Viewpoint parse_viewpoint(const Params& params, std::string_view key);

class SyntheticScene {
 public:
  static constexpr std::size_t kArmJoints = 7;
  static constexpr std::size_t kHandDof = 6;
  static constexpr std::size_t kStateDim = kArmJoints + kHandDof;
  static constexpr double kGraspReach = 0.06, kGraspHeight = 0.08;  // metres, palm to object centre

  // Reads the scene section (reject_unknown included); `episode` picks the world drawn from
  // seed + episode. Throws ConfigError.
  explicit SyntheticScene(const Params& scene, std::int64_t episode = 0);

  cv::Size default_size() const { return default_size_; }
  const std::string& name() const { return name_; }
  std::int64_t seed() const { return seed_; }  // the seed this world was drawn from
  // The rest state (kStateDim values): where the demonstration starts.
  std::span<const double> home() const { return home_; }

  // Moves the world to the robot state `q` (at least kStateDim values; extra ones ignored):
  // the hand follows, a grasp starts or ends, a held object moves. Idempotent.
  void step(std::span<const double> q);

  // Draws the current world as seen from `view` into `bgr` (CV_8UC3 of `size`; reused when
  // it already has that size: no allocation).
  void render(Viewpoint view, cv::Size size, cv::Mat& bgr) const;

  // Ground truth, as drawn: the visible pixels of the hand / the object (CV_8UC1 0/255) and
  // the object's full pixel box (clipped to the image; empty if it is out of view).
  void hand_mask(Viewpoint view, cv::Size size, cv::Mat& mask) const;
  void object_mask(Viewpoint view, cv::Size size, cv::Mat& mask) const;
  cv::Rect object_box(Viewpoint view, cv::Size size) const;

  // The homography from table-plane coordinates (metres, z = 0) to a fixed view's pixels:
  // what a calibration of that camera gives. Throws omni::Error for the wrist view (it moves).
  cv::Matx33d table_to_pixels(Viewpoint view, cv::Size size) const;

  // World-frame positions (metres) and state, for tests and the demonstration.
  cv::Vec3d hand_position() const;
  cv::Vec3d object_position() const;
  bool object_held() const;
  double hand_closure() const;

  // The hand position forward kinematics gives for `q` (kArmJoints values at least).
  static cv::Vec3d hand_position_for(std::span<const double> q);
  // Inverse kinematics: arm joints (kArmJoints values into q) that put the palm at `palm`,
  // the hand heading straight ahead (+y); the rolls q2, q5, q6 are 0.
  static void joints_for(const cv::Vec3d& palm, std::span<double> q);
  // The grasp rule's distance test: is the palm close enough to the object to hold it?
  static bool within_grasp(const cv::Vec3d& palm, const cv::Vec3d& object);
  // Where the object lies on the table when it is not held: its centre's height.
  double object_rest_height() const { return object_radius_; }

 private:
  struct Camera {
    cv::Matx33d rotation;  // world -> camera (rows: right, down, forward)
    cv::Vec3d eye;
    double focal = 0.9;    // in image widths
  };
  struct Distractor {
    cv::Vec2d position;
    double size = 0.05;
    bool round = false;
    cv::Scalar color;
  };
  enum class Layer { kTable, kDistractor, kObject, kObstruction, kArm, kHand };

  Camera camera_for(Viewpoint view) const;
  // Paints every layer into `img` (CV_8UC3 colours, or CV_8UC1 with 255 for `only` and 0 for
  // every other layer drawn over it).
  void paint(Viewpoint view, cv::Size size, cv::Mat& img, bool mask_of_layer, Layer only) const;

  std::string name_;
  std::int64_t seed_ = 0;
  cv::Size default_size_{640, 480};
  cv::Vec2d table_size_{1.0, 0.8};
  cv::Scalar table_color_, floor_color_, object_color_, hand_color_, hand_shade_, arm_color_;
  double object_radius_ = 0.035;
  double texture_gain_ = 10;                 // the table texture's brightness amplitude
  cv::Vec3d obstruction_{0, 0, 0};           // x, y, size (size 0: none)
  double obstruction_height_ = 0;
  cv::Scalar obstruction_color_;
  double push_at_ = 0;                       // 0: no push
  cv::Vec3d push_{0, 0, 0};
  double palm_radius_ = 0.035, finger_length_ = 0.07;
  std::vector<Distractor> distractors_;
  std::array<double, kStateDim> home_{};
  Camera head_, chest_;
  double wrist_back_ = 0.05, wrist_up_ = 0.12, wrist_ahead_ = 0.25, wrist_focal_ = 0.8;

  // The world's state (guarded: views may be grabbed from several threads).
  mutable std::mutex mutex_;
  std::array<double, kStateDim> q_{};
  cv::Vec3d object_{};
  cv::Vec3d held_offset_{};
  bool held_ = false;
  bool pushed_ = false;
};

}  // namespace omni::robot
