#include "camera/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "omni/error.h"

namespace omni::robot {

namespace {

constexpr double kPi = 3.14159265358979323846;
// The arm's geometry (see the header's forward kinematics).
constexpr double kShoulderY = -0.05, kShoulderZ = 0.35;
constexpr double kLink1 = 0.30, kLink2 = 0.30;
constexpr double kNear = 0.02;  // camera near plane, metres
constexpr double kArmThickness = 0.04, kFingerThickness = 0.016;
constexpr int kMaxPolygon = 32;  // vertices after clipping (inputs have at most 24)
constexpr int kRoundSegments = 24;

// [b, g, r] from the config, each 0..255.
cv::Scalar read_color(const Params& params, std::string_view key, const cv::Scalar& fallback) {
  if (!params.has(key)) {
    params.numbers(key, {});  // marks it read
    return fallback;
  }
  const std::vector<double> v = params.numbers(key);
  if (v.size() != 3) params.fail(key, "expected [b, g, r], got " + std::to_string(v.size()) + " numbers");
  for (double c : v) {
    if (!(c >= 0 && c <= 255)) params.fail(key, "colour components must lie in 0..255");
  }
  return cv::Scalar(v[0], v[1], v[2]);
}

double positive(const Params& params, std::string_view key, double fallback) {
  const double v = params.number(key, fallback);
  if (!(v > 0) || !std::isfinite(v)) params.fail(key, "must be a positive number");
  return v;
}

cv::Vec3d read_vec3(const Params& params, std::string_view key, const cv::Vec3d& fallback) {
  const std::vector<double> v = params.numbers(key, {fallback[0], fallback[1], fallback[2]});
  if (v.size() != 3) params.fail(key, "expected [x, y, z]");
  for (double c : v) {
    if (!std::isfinite(c)) params.fail(key, "must be finite numbers");
  }
  return {v[0], v[1], v[2]};
}

// A uniform number in [lo, hi) from the raw generator: std::uniform_real_distribution is not
// the same on every standard library, this is.
double uniform(std::mt19937& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 8) * (1.0 / 16777216.0);
}

// An axis-aligned rectangle of the table, [x0, x1] x [y0, y1] metres.
struct Region {
  double x0, x1, y0, y1;
  cv::Vec2d sample(std::mt19937& rng) const { return {uniform(rng, x0, x1), uniform(rng, y0, y1)}; }
};

Region read_region(const Params& params, std::string_view key, const Region& fallback) {
  const std::vector<double> v = params.numbers(key, {fallback.x0, fallback.x1, fallback.y0, fallback.y1});
  if (v.size() != 4 || !(v[0] <= v[1] && v[2] <= v[3]) || !std::all_of(v.begin(), v.end(), [](double c) {
        return std::abs(c) < 10;
      })) {
    params.fail(key, "expected [x0, x1, y0, y1] metres with x0 <= x1, y0 <= y1");
  }
  return {v[0], v[1], v[2], v[3]};
}

// A count, or a [low, high] range to draw it from; each in 0..16.
std::array<std::int64_t, 2> read_count(const Params& params, std::string_view key, std::int64_t fallback) {
  std::vector<double> v;
  try {
    v = {static_cast<double>(params.integer(key, fallback))};
  } catch (const ConfigError&) {
    v = params.numbers(key);
  }
  if (v.size() == 1) v.push_back(v[0]);
  if (v.size() != 2 || !(v[0] >= 0 && v[0] <= v[1] && v[1] <= 16) || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])) {
    params.fail(key, "expected a count or [low, high], whole numbers in 0..16");
  }
  return {static_cast<std::int64_t>(v[0]), static_cast<std::int64_t>(v[1])};
}

cv::Vec3d normalized(const cv::Vec3d& v) { return v * (1.0 / cv::norm(v)); }

// --- rasterizing: pixel centres at integer coordinates, exact and allocation-free -------

// Writes `value` (1 or 3 channels used) into pixels [x0, x1] of row y, clipped.
void fill_span(cv::Mat& img, int y, double x_left, double x_right, const cv::Scalar& value) {
  if (y < 0 || y >= img.rows) return;
  const int x0 = std::max(0, static_cast<int>(std::ceil(x_left)));
  const int x1 = std::min(img.cols - 1, static_cast<int>(std::floor(x_right)));
  if (x0 > x1) return;
  if (img.channels() == 1) {
    std::uint8_t* row = img.ptr<std::uint8_t>(y);
    std::fill(row + x0, row + x1 + 1, static_cast<std::uint8_t>(value[0]));
  } else {
    cv::Vec3b* row = img.ptr<cv::Vec3b>(y);
    const cv::Vec3b c(static_cast<std::uint8_t>(value[0]), static_cast<std::uint8_t>(value[1]),
                      static_cast<std::uint8_t>(value[2]));
    std::fill(row + x0, row + x1 + 1, c);
  }
}

// A convex polygon: every pixel centre inside or on the boundary; `span(y, x0, x1)` fills
// the clipped pixel range [x0, x1] of row y.
template <typename SpanFill>
void fill_convex_spans(const cv::Mat& img, const cv::Point2d* pts, int n, SpanFill&& span) {
  if (n < 3) return;
  double min_y = pts[0].y, max_y = pts[0].y;
  for (int i = 1; i < n; ++i) {
    min_y = std::min(min_y, pts[i].y);
    max_y = std::max(max_y, pts[i].y);
  }
  const int y0 = std::max(0, static_cast<int>(std::ceil(min_y)));
  const int y1 = std::min(img.rows - 1, static_cast<int>(std::floor(max_y)));
  for (int y = y0; y <= y1; ++y) {
    double left = 1e300, right = -1e300;
    for (int i = 0; i < n; ++i) {
      const cv::Point2d& a = pts[i];
      const cv::Point2d& b = pts[(i + 1) % n];
      if ((y < a.y && y < b.y) || (y > a.y && y > b.y)) continue;
      if (a.y == b.y) {
        left = std::min({left, a.x, b.x});
        right = std::max({right, a.x, b.x});
      } else {
        const double x = a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
        left = std::min(left, x);
        right = std::max(right, x);
      }
    }
    if (left > right) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(left)));
    const int x1 = std::min(img.cols - 1, static_cast<int>(std::floor(right)));
    if (x0 <= x1) span(y, x0, x1);
  }
}

void fill_convex(cv::Mat& img, const cv::Point2d* pts, int n, const cv::Scalar& value) {
  fill_convex_spans(img, pts, n, [&](int y, int x0, int x1) { fill_span(img, y, x0, x1, value); });
}

// A fixed pseudo-random brightness in [-1, 1] per 1 cm cell of the table: texture that the
// optical flow (and a viewer) can hold on to, tied to the table, not to the image.
double table_texture(double x, double y) {
  const auto ix = static_cast<std::uint32_t>(static_cast<std::int32_t>(std::floor(x * 100)));
  const auto iy = static_cast<std::uint32_t>(static_cast<std::int32_t>(std::floor(y * 100)));
  std::uint32_t h = ix * 73856093u ^ iy * 19349663u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return static_cast<double>(h & 0xffff) / 32767.5 - 1.0;
}

void fill_disk(cv::Mat& img, cv::Point2d c, double r, const cv::Scalar& value) {
  const int y0 = static_cast<int>(std::ceil(c.y - r)), y1 = static_cast<int>(std::floor(c.y + r));
  for (int y = std::max(0, y0); y <= std::min(img.rows - 1, y1); ++y) {
    const double dy = y - c.y;
    const double half = std::sqrt(std::max(0.0, r * r - dy * dy));
    fill_span(img, y, c.x - half, c.x + half, value);
  }
}

// A segment of width `thickness` with round ends.
void fill_capsule(cv::Mat& img, cv::Point2d a, cv::Point2d b, double thickness, const cv::Scalar& value) {
  const double half = thickness / 2;
  const cv::Point2d d = b - a;
  const double len = std::hypot(d.x, d.y);
  if (len > 1e-9) {
    const cv::Point2d n(-d.y / len * half, d.x / len * half);
    const cv::Point2d quad[4] = {a + n, b + n, b - n, a - n};
    fill_convex(img, quad, 4, value);
  }
  fill_disk(img, a, half, value);
  fill_disk(img, b, half, value);
}

// A pinhole view of the world for one image size.
struct Projector {
  cv::Matx33d rotation;
  cv::Vec3d eye;
  double focal_px, cx, cy;

  cv::Vec3d to_camera(const cv::Vec3d& p) const { return rotation * (p - eye); }
  cv::Point2d project(const cv::Vec3d& c) const { return {cx + focal_px * c[0] / c[2], cy + focal_px * c[1] / c[2]}; }

  // Clips a world polygon against the near plane and projects it; returns the vertex count.
  int polygon(const cv::Vec3d* world, int n, cv::Point2d* out) const {
    cv::Vec3d cam[kMaxPolygon];
    for (int i = 0; i < n; ++i) cam[i] = to_camera(world[i]);
    int m = 0;
    for (int i = 0; i < n && m + 2 <= kMaxPolygon; ++i) {
      const cv::Vec3d& a = cam[i];
      const cv::Vec3d& b = cam[(i + 1) % n];
      const bool a_in = a[2] >= kNear, b_in = b[2] >= kNear;
      if (a_in) out[m++] = project(a);
      if (a_in != b_in) {
        const double s = (kNear - a[2]) / (b[2] - a[2]);
        out[m++] = project(a + (b - a) * s);
      }
    }
    return m;
  }

  // A sphere (drawn as its projected disc); false when behind the camera.
  bool sphere(const cv::Vec3d& centre, double radius, cv::Point2d& c, double& r) const {
    const cv::Vec3d p = to_camera(centre);
    if (p[2] < kNear + radius) return false;
    c = project(p);
    r = focal_px * radius / p[2];
    return true;
  }

  // A round-ended rod between two world points, clipped against the near plane.
  bool rod(cv::Vec3d a, cv::Vec3d b, double width, cv::Point2d& pa, cv::Point2d& pb, double& thickness) const {
    cv::Vec3d ca = to_camera(a), cb = to_camera(b);
    if (ca[2] < kNear && cb[2] < kNear) return false;
    if (ca[2] < kNear) ca = ca + (cb - ca) * ((kNear - ca[2]) / (cb[2] - ca[2]));
    if (cb[2] < kNear) cb = cb + (ca - cb) * ((kNear - cb[2]) / (ca[2] - cb[2]));
    pa = project(ca);
    pb = project(cb);
    thickness = focal_px * width / (0.5 * (ca[2] + cb[2]));
    return true;
  }
};

// A box standing on the table, centre (x, y), footprint `size` square, `height` tall: the
// faces that look towards the eye, each convex, shaded by facing (masks: `color` flat).
void paint_block(const Projector& pr, const cv::Vec3d& eye, cv::Mat& img, cv::Point2d* pts, const cv::Vec3d& block,
                 double height, const cv::Scalar& color) {
  const double h = block[2] / 2, x = block[0], y = block[1], z = height;
  const cv::Vec3d c[8] = {{x - h, y - h, 0}, {x + h, y - h, 0}, {x + h, y + h, 0}, {x - h, y + h, 0},
                          {x - h, y - h, z}, {x + h, y - h, z}, {x + h, y + h, z}, {x - h, y + h, z}};
  struct Face {
    int v[4];
    cv::Vec3d normal;
    double shade;
  };
  const Face faces[5] = {{{0, 1, 5, 4}, {0, -1, 0}, 0.85}, {{1, 2, 6, 5}, {1, 0, 0}, 0.7},
                         {{2, 3, 7, 6}, {0, 1, 0}, 0.6},  {{3, 0, 4, 7}, {-1, 0, 0}, 0.7},
                         {{4, 5, 6, 7}, {0, 0, 1}, 1.0}};
  for (const Face& f : faces) {
    if ((eye - c[f.v[0]]).dot(f.normal) <= 0) continue;  // faces away: hidden by the others
    const cv::Vec3d quad[4] = {c[f.v[0]], c[f.v[1]], c[f.v[2]], c[f.v[3]]};
    const bool mask = img.channels() == 1;
    fill_convex(img, pts, pr.polygon(quad, 4, pts), mask ? color : color * f.shade);
  }
}

cv::Matx33d look_at(const cv::Vec3d& eye, const cv::Vec3d& target) {
  const cv::Vec3d forward = normalized(target - eye);
  cv::Vec3d right = forward.cross(cv::Vec3d(0, 0, 1));
  if (cv::norm(right) < 1e-9) right = cv::Vec3d(1, 0, 0);  // looking straight down
  right = normalized(right);
  const cv::Vec3d down = forward.cross(right);
  return cv::Matx33d(right[0], right[1], right[2], down[0], down[1], down[2], forward[0], forward[1], forward[2]);
}

// The elbow's world position for the arm joints.
cv::Vec3d elbow_position(std::span<const double> q) {
  const double rho = kLink1 * std::cos(q[1]);
  return {rho * std::sin(q[0]), kShoulderY + rho * std::cos(q[0]), kShoulderZ + kLink1 * std::sin(q[1])};
}

}  // namespace

Viewpoint parse_viewpoint(const Params& params, std::string_view key) {
  const std::string v = params.choice(key, {"head", "chest", "wrist"}, "head");
  if (v == "chest") return Viewpoint::kChest;
  if (v == "wrist") return Viewpoint::kWrist;
  return Viewpoint::kHead;
}

cv::Vec3d SyntheticScene::hand_position_for(std::span<const double> q) {
  // (if + throw, not check(): the message must not be built, i.e. allocated, on every call)
  if (q.size() < kArmJoints) {
    throw Error("synthetic scene: the state has " + std::to_string(q.size()) + " values, fewer than the " +
                std::to_string(kArmJoints) + " arm joints");
  }
  const double rho = kLink1 * std::cos(q[1]) + kLink2 * std::cos(q[1] - q[3]);
  const double z = kShoulderZ + kLink1 * std::sin(q[1]) + kLink2 * std::sin(q[1] - q[3]);
  return {rho * std::sin(q[0]), kShoulderY + rho * std::cos(q[0]), z};
}

void SyntheticScene::joints_for(const cv::Vec3d& p, std::span<double> q) {
  const double dx = p[0], dy = p[1] - kShoulderY, dz = p[2] - kShoulderZ;
  const double phi = std::atan2(dx, dy);
  const double rho = std::hypot(dx, dy);
  const double d = std::clamp(std::hypot(rho, dz), 0.05, kLink1 + kLink2 - 1e-6);
  const double cos_e = std::clamp((d * d - kLink1 * kLink1 - kLink2 * kLink2) / (2 * kLink1 * kLink2), -1.0, 1.0);
  const double e = std::acos(cos_e);
  q[0] = phi;
  q[1] = std::atan2(dz, rho) + std::atan2(kLink2 * std::sin(e), kLink1 + kLink2 * std::cos(e));
  q[2] = 0;
  q[3] = e;
  q[4] = -phi;
  q[5] = 0;
  q[6] = 0;
}

bool SyntheticScene::within_grasp(const cv::Vec3d& palm, const cv::Vec3d& object) {
  const cv::Vec3d d = object - palm;
  return std::hypot(d[0], d[1]) < kGraspReach && std::abs(d[2]) < kGraspHeight;
}

SyntheticScene::SyntheticScene(const Params& scene, std::int64_t episode) {
  name_ = scene.string("name", "scene");
  seed_ = scene.integer("seed", 7) + episode;
  const std::int64_t width = scene.integer("width", 640), height = scene.integer("height", 480);
  if (width < 16 || width > 8192) scene.fail("width", "must lie in 16..8192");
  if (height < 16 || height > 8192) scene.fail("height", "must lie in 16..8192");
  default_size_ = cv::Size(static_cast<int>(width), static_cast<int>(height));
  table_color_ = read_color(scene, "table_color", cv::Scalar(150, 140, 120));
  floor_color_ = read_color(scene, "floor_color", cv::Scalar(70, 70, 70));
  const std::vector<double> table = scene.numbers("table_size", {1.0, 0.8});
  if (table.size() != 2 || !(table[0] > 0.2 && table[1] > 0.2 && table[0] < 10 && table[1] < 10)) {
    scene.fail("table_size", "expected [width, depth] in metres, each 0.2..10");
  }
  table_size_ = {table[0], table[1]};
  arm_color_ = cv::Scalar(110, 110, 110);

  // Every random choice of the episode comes from this one generator, in a fixed order.
  std::mt19937 rng(static_cast<std::uint32_t>(seed_));
  const Params object = scene.child("object");
  object_color_ = read_color(object, "color", cv::Scalar(30, 30, 200));
  object_radius_ = positive(object, "radius", 0.035);
  const Region object_region = read_region(object, "region", {-0.12, 0.12, 0.36, 0.46});
  cv::Vec2d object_xy = object_region.sample(rng);
  if (object.has("position")) {
    const std::vector<double> p = object.numbers("position");
    if (p.size() != 2 || !std::isfinite(p[0]) || !std::isfinite(p[1])) object.fail("position", "expected [x, y] in metres");
    object_xy = {p[0], p[1]};
  } else {
    object.numbers("position", {});
  }
  object.reject_unknown();
  object_ = {object_xy[0], object_xy[1], object_radius_};

  const Params distractors = scene.child("distractors");
  const std::array<std::int64_t, 2> count_range = read_count(distractors, "count", 3);
  const std::int64_t count =
      count_range[0] + static_cast<std::int64_t>(rng() % static_cast<std::uint32_t>(count_range[1] - count_range[0] + 1));
  const double size = positive(distractors, "size", 0.05);
  const Region distractor_region = read_region(distractors, "region", {-0.4, 0.4, 0.12, 0.7});
  std::vector<cv::Scalar> colors = {cv::Scalar(200, 90, 40), cv::Scalar(60, 160, 60), cv::Scalar(180, 60, 140)};
  if (distractors.has("colors")) {
    // A flat list of BGR triples: [b, g, r, b, g, r, ...] (Params reads flat number lists).
    const std::vector<double> flat = distractors.numbers("colors");
    if (flat.empty() || flat.size() % 3 != 0) distractors.fail("colors", "expected BGR triples: [b, g, r, b, g, r, ...]");
    colors.clear();
    for (std::size_t i = 0; i < flat.size(); i += 3) {
      for (std::size_t k = 0; k < 3; ++k) {
        if (!(flat[i + k] >= 0 && flat[i + k] <= 255)) distractors.fail("colors", "colour components must lie in 0..255");
      }
      colors.emplace_back(flat[i], flat[i + 1], flat[i + 2]);
    }
  } else {
    distractors.numbers("colors", {});
  }
  distractors.reject_unknown();
  for (std::int64_t i = 0; i < count; ++i) {
    Distractor d;
    d.size = size;
    d.round = (i % 2) == 1;
    d.color = colors[static_cast<std::size_t>(i) % colors.size()];
    for (int attempt = 0; attempt < 1000; ++attempt) {
      d.position = distractor_region.sample(rng);
      bool free = cv::norm(d.position - object_xy) > 0.14;
      for (const Distractor& other : distractors_) free = free && cv::norm(d.position - other.position) > 0.12;
      if (free) break;
    }
    distractors_.push_back(d);
  }

  const Params hand = scene.child("hand");
  hand_color_ = read_color(hand, "color", cv::Scalar(120, 170, 230));
  hand_shade_ = hand_color_ * 0.8;
  palm_radius_ = positive(hand, "palm_radius", 0.03);
  finger_length_ = positive(hand, "finger_length", 0.07);
  hand.reject_unknown();

  // Lighting: every drawn colour times a gain (seeded within the range), plus a tint.
  const Params lighting = scene.child("lighting");
  const std::vector<double> gain = lighting.numbers("gain", {1.0, 1.0});
  if (gain.size() != 2 || !(gain[0] > 0 && gain[0] <= gain[1] && gain[1] <= 4)) {
    lighting.fail("gain", "expected [low, high] with 0 < low <= high <= 4");
  }
  const double light = uniform(rng, gain[0], gain[1]);
  const std::vector<double> tint = lighting.numbers("tint", {0, 0, 0});
  if (tint.size() != 3) lighting.fail("tint", "expected [b, g, r] offsets");
  for (double t : tint) {
    if (!(t >= -255 && t <= 255)) lighting.fail("tint", "offsets must lie in -255..255");
  }
  lighting.reject_unknown();
  const auto lit = [&](cv::Scalar& c) {
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(c[k] * light + tint[static_cast<std::size_t>(k)], 0.0, 255.0);
  };
  for (cv::Scalar* c : {&table_color_, &floor_color_, &object_color_, &hand_color_, &hand_shade_, &arm_color_}) lit(*c);
  for (Distractor& d : distractors_) lit(d.color);
  texture_gain_ = 10 * light;

  // Obstruction: a block standing in front of the object (between the robot and it), drawn
  // over it: it hides part of the object from the fixed views. It does not collide.
  const Params obstruction = scene.child("obstruction");
  if (obstruction.flag("enabled", false)) {
    const double block = positive(obstruction, "size", 0.05);
    obstruction_height_ = positive(obstruction, "height", 0.09);
    const double side = uniform(rng, -1, 1) * object_radius_;
    obstruction_ = {object_xy[0] + side, object_xy[1] - object_radius_ - block / 2 - 0.01, block};
    obstruction_color_ = cv::Scalar(40, 140, 170);
    lit(obstruction_color_);
  } else {
    obstruction.number("size", 0);
    obstruction.number("height", 0);
  }
  obstruction.reject_unknown();

  // Dynamic impact: the object slides once, when the palm first comes this close to it.
  const Params push = scene.child("push");
  if (push.flag("enabled", false)) {
    push_at_ = positive(push, "at_distance", 0.12);
    const std::vector<double> distance = push.numbers("distance", {0.03, 0.05});
    if (distance.size() != 2 || !(distance[0] >= 0 && distance[0] <= distance[1] && distance[1] < 0.3)) {
      push.fail("distance", "expected [low, high] metres, 0 <= low <= high < 0.3");
    }
    const double angle = uniform(rng, 0, 2 * kPi), length = uniform(rng, distance[0], distance[1]);
    push_ = {length * std::cos(angle), length * std::sin(angle), 0};
  } else {
    push.number("at_distance", 0);
    push.numbers("distance", {});
  }
  push.reject_unknown();

  joints_for(cv::Vec3d(0.0, 0.22, 0.22), home_);
  if (scene.has("home")) {
    const std::vector<double> h = scene.numbers("home");
    if (h.size() != kStateDim) scene.fail("home", "expected " + std::to_string(kStateDim) + " numbers");
    std::copy(h.begin(), h.end(), home_.begin());
  } else {
    scene.numbers("home", {});
  }

  const Params viewpoints = scene.child("viewpoints");
  const auto fixed_camera = [&](std::string_view name, cv::Vec3d eye, cv::Vec3d target) {
    const Params v = viewpoints.child(name);
    Camera c;
    c.eye = read_vec3(v, "eye", eye);
    const cv::Vec3d t = read_vec3(v, "target", target);
    if (cv::norm(t - c.eye) < 1e-6) v.fail("target", "must differ from eye");
    c.rotation = look_at(c.eye, t);
    c.focal = positive(v, "focal", 0.9);
    v.reject_unknown();
    return c;
  };
  head_ = fixed_camera("head", {0, -0.30, 0.90}, {0, 0.40, 0});
  chest_ = fixed_camera("chest", {0, -0.32, 0.62}, {0, 0.45, 0});
  const Params wrist = viewpoints.child("wrist");
  wrist_back_ = wrist.number("back", 0.05);
  wrist_up_ = positive(wrist, "up", 0.12);
  wrist_ahead_ = positive(wrist, "ahead", 0.25);
  wrist_focal_ = positive(wrist, "focal", 0.8);
  wrist.reject_unknown();
  viewpoints.reject_unknown();
  scene.reject_unknown();

  q_ = home_;
}

void SyntheticScene::step(std::span<const double> q) {
  if (q.size() < kStateDim) {
    throw Error("synthetic scene: the state has " + std::to_string(q.size()) + " values, it needs " +
                std::to_string(kStateDim) + " (7 arm joints, 6 hand DOF)");
  }
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < kStateDim; ++i) q_[i] = std::isfinite(q[i]) ? q[i] : q_[i];
  const cv::Vec3d hand = hand_position_for(q_);
  double closure = 0;
  for (std::size_t i = 0; i < 5; ++i) closure += std::clamp(q_[kArmJoints + i], 0.0, 1.0);
  closure /= 5;
  if (held_) {
    if (closure < 0.4) {
      held_ = false;
      object_ = {object_[0], object_[1], object_radius_};
    } else {
      object_ = hand + held_offset_;
    }
  } else {
    const cv::Vec3d d = object_ - hand;
    if (push_at_ > 0 && !pushed_ && std::hypot(d[0], d[1]) < push_at_) {
      pushed_ = true;
      object_ += push_;
      return;
    }
    if (closure > 0.6 && within_grasp(hand, object_)) {
      held_ = true;
      held_offset_ = d;
    }
  }
}

SyntheticScene::Camera SyntheticScene::camera_for(Viewpoint view) const {
  if (view == Viewpoint::kHead) return head_;
  if (view == Viewpoint::kChest) return chest_;
  // The wrist camera rides behind and above the palm, looking ahead and down along the hand.
  const cv::Vec3d hand = hand_position_for(q_);
  const double heading = q_[0] + q_[4];
  const cv::Vec3d dir(std::sin(heading), std::cos(heading), 0);
  Camera c;
  c.eye = hand - dir * wrist_back_ + cv::Vec3d(0, 0, wrist_up_);
  cv::Vec3d target = hand + dir * wrist_ahead_;
  target[2] = 0;
  c.rotation = look_at(c.eye, target);
  c.focal = wrist_focal_;
  return c;
}

void SyntheticScene::paint(Viewpoint view, cv::Size size, cv::Mat& img, bool mask_of_layer, Layer only) const {
  std::lock_guard lock(mutex_);
  const Camera camera = camera_for(view);
  const Projector pr{camera.rotation, camera.eye, camera.focal * size.width, size.width / 2.0, size.height / 2.0};
  const auto value = [&](Layer layer, const cv::Scalar& color) {
    if (!mask_of_layer) return color;
    return layer == only ? cv::Scalar::all(255) : cv::Scalar::all(0);
  };
  img.setTo(mask_of_layer ? cv::Scalar::all(0) : floor_color_);
  cv::Point2d pts[kMaxPolygon];

  const double half_w = table_size_[0] / 2;
  const cv::Vec3d table[4] = {{-half_w, 0, 0}, {half_w, 0, 0}, {half_w, table_size_[1], 0}, {-half_w, table_size_[1], 0}};
  const int table_n = pr.polygon(table, 4, pts);
  if (mask_of_layer) {
    fill_convex(img, pts, table_n, value(Layer::kTable, table_color_));
  } else {
    // Each pixel's ray meets the table plane at (x, y): its cell's brightness offset.
    const cv::Vec3d right(camera.rotation(0, 0), camera.rotation(0, 1), camera.rotation(0, 2));
    const cv::Vec3d down(camera.rotation(1, 0), camera.rotation(1, 1), camera.rotation(1, 2));
    const cv::Vec3d forward(camera.rotation(2, 0), camera.rotation(2, 1), camera.rotation(2, 2));
    fill_convex_spans(img, pts, table_n, [&](int y, int x0, int x1) {
      const cv::Vec3d row_ray = down * ((y - pr.cy) / pr.focal_px) + forward;
      cv::Vec3b* row = img.ptr<cv::Vec3b>(y);
      for (int x = x0; x <= x1; ++x) {
        const cv::Vec3d ray = row_ray + right * ((x - pr.cx) / pr.focal_px);
        double offset = 0;
        if (ray[2] < -1e-9) {
          const double t = -camera.eye[2] / ray[2];
          offset = texture_gain_ * table_texture(camera.eye[0] + t * ray[0], camera.eye[1] + t * ray[1]);
        }
        row[x] = cv::Vec3b(cv::saturate_cast<std::uint8_t>(table_color_[0] + offset),
                           cv::saturate_cast<std::uint8_t>(table_color_[1] + offset),
                           cv::saturate_cast<std::uint8_t>(table_color_[2] + offset));
      }
    });
  }

  for (const Distractor& d : distractors_) {
    cv::Vec3d shape[kRoundSegments];
    int n = 4;
    if (d.round) {
      n = kRoundSegments;
      for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        shape[i] = {d.position[0] + d.size / 2 * std::cos(a), d.position[1] + d.size / 2 * std::sin(a), 0.001};
      }
    } else {
      const double h = d.size / 2;
      shape[0] = {d.position[0] - h, d.position[1] - h, 0.001};
      shape[1] = {d.position[0] + h, d.position[1] - h, 0.001};
      shape[2] = {d.position[0] + h, d.position[1] + h, 0.001};
      shape[3] = {d.position[0] - h, d.position[1] + h, 0.001};
    }
    fill_convex(img, pts, pr.polygon(shape, n, pts), value(Layer::kDistractor, d.color));
  }

  cv::Point2d c;
  double r = 0;
  if (pr.sphere(object_, object_radius_, c, r)) fill_disk(img, c, r, value(Layer::kObject, object_color_));
  if (obstruction_[2] > 0) paint_block(pr, camera.eye, img, pts, obstruction_, obstruction_height_, value(Layer::kObstruction, obstruction_color_));

  // The forearm as a grey rod (not part of the hand mask; the upper arm is out of the way).
  const cv::Vec3d hand = hand_position_for(q_);
  const double heading = q_[0] + q_[4];
  const cv::Vec3d dir(std::sin(heading), std::cos(heading), 0);
  const cv::Vec3d side(dir[1], -dir[0], 0);
  const cv::Vec3d elbow = elbow_position(q_);
  const cv::Vec3d wrist = hand - dir * palm_radius_;
  cv::Point2d a, b;
  double thickness = 0;
  if (pr.rod(elbow, wrist, kArmThickness, a, b, thickness)) fill_capsule(img, a, b, thickness, value(Layer::kArm, arm_color_));

  // The hand: palm disc, four fingers fanning out ahead, the thumb at the side; a closing
  // finger shortens, curls down and folds towards the middle.
  if (pr.sphere(hand, palm_radius_, c, r)) fill_disk(img, c, r, value(Layer::kHand, hand_color_));
  static constexpr double kSpread[4] = {-0.45, -0.15, 0.15, 0.45};  // little, ring, middle, index (rad)
  for (int f = 0; f < 5; ++f) {
    const double closure = std::clamp(q_[kArmJoints + static_cast<std::size_t>(f)], 0.0, 1.0);
    double angle = 0, length = finger_length_ * (1 - 0.55 * closure);
    if (f < 4) {
      angle = kSpread[f] * (1 - 0.6 * closure);
    } else {
      const double rotation = std::clamp(q_[kArmJoints + 5], 0.0, 1.0);
      angle = 1.4 - 0.8 * rotation;  // towards the palm's front as it opposes
      length *= 0.8;
    }
    const cv::Vec3d fdir = dir * std::cos(angle) + side * std::sin(angle);
    const cv::Vec3d base = hand + fdir * (palm_radius_ * 0.8);
    const cv::Vec3d tip = base + fdir * length + cv::Vec3d(0, 0, -0.025 * closure);
    // A knuckle spot where the finger meets the palm: a feature moving with the hand.
    if (pr.sphere(hand + fdir * (palm_radius_ * 0.45) + cv::Vec3d(0, 0, 0.002), 0.005, c, r)) {
      fill_disk(img, c, r, value(Layer::kHand, hand_shade_));
    }
    if (pr.rod(base, tip, kFingerThickness, a, b, thickness)) {
      fill_capsule(img, a, b, thickness, value(Layer::kHand, hand_color_));
      // A darker crease along each finger gives the optical flow some texture to hold on to.
      fill_capsule(img, a + (b - a) * 0.35, b, std::max(1.0, thickness * 0.3), value(Layer::kHand, hand_shade_));
    }
  }
}

void SyntheticScene::render(Viewpoint view, cv::Size size, cv::Mat& bgr) const {
  bgr.create(size, CV_8UC3);
  paint(view, size, bgr, false, Layer::kTable);
}

void SyntheticScene::hand_mask(Viewpoint view, cv::Size size, cv::Mat& mask) const {
  mask.create(size, CV_8UC1);
  paint(view, size, mask, true, Layer::kHand);
}

void SyntheticScene::object_mask(Viewpoint view, cv::Size size, cv::Mat& mask) const {
  mask.create(size, CV_8UC1);
  paint(view, size, mask, true, Layer::kObject);
}

cv::Rect SyntheticScene::object_box(Viewpoint view, cv::Size size) const {
  std::lock_guard lock(mutex_);
  const Camera camera = camera_for(view);
  const Projector pr{camera.rotation, camera.eye, camera.focal * size.width, size.width / 2.0, size.height / 2.0};
  cv::Point2d c;
  double r = 0;
  if (!pr.sphere(object_, object_radius_, c, r)) return {};
  // The same pixel rule as fill_disk: centres within r.
  const int x0 = static_cast<int>(std::ceil(c.x - r)), x1 = static_cast<int>(std::floor(c.x + r));
  const int y0 = static_cast<int>(std::ceil(c.y - r)), y1 = static_cast<int>(std::floor(c.y + r));
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & cv::Rect(0, 0, size.width, size.height);
}

cv::Matx33d SyntheticScene::table_to_pixels(Viewpoint view, cv::Size size) const {
  check(view != Viewpoint::kWrist, "synthetic scene: the wrist view moves with the hand; it has no fixed table homography");
  const Camera c = camera_for(view);
  const double f = c.focal * size.width;
  const cv::Matx33d k(f, 0, size.width / 2.0, 0, f, size.height / 2.0, 0, 0, 1);
  const cv::Vec3d t = -(c.rotation * c.eye);
  const cv::Matx33d rt(c.rotation(0, 0), c.rotation(0, 1), t[0], c.rotation(1, 0), c.rotation(1, 1), t[1],
                       c.rotation(2, 0), c.rotation(2, 1), t[2]);
  return k * rt;
}

cv::Vec3d SyntheticScene::hand_position() const {
  std::lock_guard lock(mutex_);
  return hand_position_for(q_);
}

cv::Vec3d SyntheticScene::object_position() const {
  std::lock_guard lock(mutex_);
  return object_;
}

bool SyntheticScene::object_held() const {
  std::lock_guard lock(mutex_);
  return held_;
}

double SyntheticScene::hand_closure() const {
  std::lock_guard lock(mutex_);
  double closure = 0;
  for (std::size_t i = 0; i < 5; ++i) closure += std::clamp(q_[kArmJoints + i], 0.0, 1.0);
  return closure / 5;
}

}  // namespace omni::robot
