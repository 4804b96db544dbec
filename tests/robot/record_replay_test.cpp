// Record -> replay round trip: the motion-energy filter on hand-made sequences, `record` with
// the simulated robot and the synthetic scene on the simulated clock (the ACT layout, still
// frames dropped, repeatable to the byte), and `replay` of those episodes with the tiny
// golden policy (tests/golden/omniadapt_tiny/act.onnx, converted by omni-convert): a finite
// error table in replay.json, and bit-identical actions from two replays.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "modes.h"
#include "omni/npy.h"
#include "record/episode_file.h"
#include "record/motion_filter.h"
#include "tiny_policy.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

fs::path temp_dir(const std::string& name) { return testing::scratch_dir(name); }

std::vector<bool> arm7_hand6() {
  std::vector<bool> is_hand(13, false);
  for (int d = 7; d < 13; ++d) is_hand[d] = true;
  return is_hand;
}

// ---------------------------------------------------------------------------------------------
// The filter

TEST(MotionFilter, ScaleCountsArmsInDegreesAndHandsInPercent) {
  const std::vector<double> degrees = motion_energy_scale(arm7_hand6(), MotionUnits::kDegrees);
  ASSERT_EQ(degrees.size(), 13u);
  EXPECT_DOUBLE_EQ(degrees[0], 180.0 / kPi);
  EXPECT_DOUBLE_EQ(degrees[6], 180.0 / kPi);
  EXPECT_DOUBLE_EQ(degrees[7], 100.0);
  EXPECT_DOUBLE_EQ(degrees[12], 100.0);
  const std::vector<double> app = motion_energy_scale(arm7_hand6(), MotionUnits::kApp);
  for (double s : app) EXPECT_EQ(s, 1.0);
}

TEST(MotionFilter, DropsStillFramesAndSamplesSlowMotionAgainstTheLastKeptFrame) {
  MotionEnergyFilter filter(motion_energy_scale(arm7_hand6(), MotionUnits::kDegrees), 0.1);
  std::vector<double> q(13, 0.0);
  std::vector<int> kept;
  int frame = 0;
  auto step = [&] {
    if (filter.keep(q)) kept.push_back(frame);
    ++frame;
  };
  step();                                   // frame 0: the first frame is always kept
  for (int i = 0; i < 4; ++i) step();       // frames 1-4: still
  // Frames 5-13: joint 0 creeps 0.002 rad (0.1146 deg) per frame. Against the last kept
  // frame the energy after n frames is (0.1146 n)^2: 0.0131, 0.0525, 0.118 -> every 3rd.
  for (int i = 0; i < 9; ++i) {
    q[0] += 0.002;
    step();
  }
  // Frames 14-16: the hand closes 0.004 (0.4 %) per frame: 0.16 > 0.1 every frame.
  for (int i = 0; i < 3; ++i) {
    q[9] += 0.004;
    step();
  }
  // Frames 17-19: still again.
  for (int i = 0; i < 3; ++i) step();
  EXPECT_EQ(kept, (std::vector<int>{0, 7, 10, 13, 14, 15, 16}));

  // The energy is against the last kept state, by hand: frame 16 was kept, 0.001 rad later
  // E = (0.001 * 180 / pi)^2.
  q[2] += 0.001;
  EXPECT_NEAR(filter.energy(q), std::pow(0.001 * 180 / kPi, 2), 1e-15);

  // A new episode keeps its first frame even without motion.
  filter.reset();
  EXPECT_TRUE(filter.keep(q));
  EXPECT_FALSE(filter.keep(q));
}

TEST(MotionFilter, AppUnitsNeedMuchLargerMotion) {
  MotionEnergyFilter filter(motion_energy_scale(arm7_hand6(), MotionUnits::kApp), 0.1);
  std::vector<double> q(13, 0.0);
  ASSERT_TRUE(filter.keep(q));
  q[0] = 0.3;  // 0.09 rad^2
  EXPECT_FALSE(filter.keep(q));
  q[8] = 0.09;  // + 0.0081
  EXPECT_FALSE(filter.keep(q));
  q[8] = 0.11;  // + 0.0121
  EXPECT_TRUE(filter.keep(q));
}

// ---------------------------------------------------------------------------------------------
// record

// The sim robot (arm 7 + hand 6), the synthetic scene, two 80x64 views named as the golden
// model's, the simulated clock.
std::string record_config(int episodes, double episode_s) {
  return R"(
cameras:
  - {name: cam_high, source: synthetic, viewpoint: head, width: 80, height: 64}
  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 80, height: 64}
scene: {seed: 3}
robot:
  limbs:
    - driver: sim_arm
      name: right_arm
      dof: 7
      limits: {lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1, 3.1]}
    - driver: sim_hand
      name: right_hand
      dof: 6
      limits: {lower: [0, 0, 0, 0, 0, 0], upper: [1, 1, 1, 1, 1, 1]}
rates: {camera_hz: 30}
loop: {clock: simulated}
task: {name: task_a, keep: [hand, apple]}
record: {episodes: )" + std::to_string(episodes) + ", episode_s: " + std::to_string(episode_s) + R"(, reset_s: 1.5}
)";
}

int record_into(const fs::path& dir, const std::string& yaml) {
  const YAML::Node root = YAML::Load(yaml);
  AppOptions options;
  options.config_dir = dir.string();
  options.output_dir = dir.string();
  options.quiet = true;
  return run_record(Params(root, ""), options);
}

std::vector<char> file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The energy of the paper's formula between two states, written out independently of the
// filter: arm in degrees, hand in percent.
double energy_degrees(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (int d = 0; d < 7; ++d) e += std::pow((a[d] - b[d]) * 180 / kPi, 2);
  for (int d = 7; d < 13; ++d) e += std::pow((a[d] - b[d]) * 100, 2);
  return e;
}

class RecordReplay : public ::testing::Test {
 protected:
  // Recorded once for the whole suite: two 7 s episodes (210 ticks each).
  static void SetUpTestSuite() {
    recording_ = temp_dir("recording");
    record_status_ = record_into(recording_, record_config(2, 7.0));
  }
  static fs::path recording_;
  static int record_status_;
};
fs::path RecordReplay::recording_;
int RecordReplay::record_status_ = -1;

TEST_F(RecordReplay, RecordWritesActLayoutEpisodesAndDropsStillFrames) {
  ASSERT_EQ(record_status_, 0);
  for (int e = 0; e < 2; ++e) {
    const fs::path path = recording_ / ("episode_" + std::to_string(e) + ".hdf5");
    ASSERT_TRUE(fs::exists(path)) << path;
    EpisodeReader reader(path.string());
    EXPECT_TRUE(reader.sim());
    EXPECT_EQ(reader.task(), "task_a");
    EXPECT_EQ(reader.qpos_dim(), 13u);
    EXPECT_EQ(reader.action_dim(), 13u);
    ASSERT_EQ(reader.cameras().size(), 2u);
    EXPECT_EQ(reader.cameras()[0].name, "cam_high");
    EXPECT_EQ(reader.cameras()[1].name, "cam_wrist");
    EXPECT_EQ(reader.cameras()[0].height, 64);
    EXPECT_EQ(reader.cameras()[0].width, 80);
    // The demonstration moves for 6.5 of the 7 s and stands still at its start and end:
    // some frames are dropped, most are kept.
    EXPECT_LT(reader.length(), 210u);
    EXPECT_GT(reader.length(), 60u);

    std::vector<double> previous(13), qpos(13), action(13);
    cv::Mat first_frame, frame;
    reader.read_bgr(0, 0, first_frame);
    bool frames_change = false;
    for (std::size_t t = 0; t < reader.length(); ++t) {
      reader.read_qpos(t, qpos);
      reader.read_action(t, action);
      for (int d = 0; d < 13; ++d) {
        ASSERT_TRUE(std::isfinite(qpos[d]) && std::isfinite(action[d]));
        EXPECT_GE(action[d], d < 7 ? -3.1 : 0.0);
        EXPECT_LE(action[d], d < 7 ? 3.1 : 1.0);
      }
      // Every kept row moved more than the threshold since the previous kept row.
      if (t > 0) {
        EXPECT_GT(energy_degrees(qpos, previous), 0.1) << "row " << t;
      }
      previous = qpos;
      reader.read_bgr(0, t, frame);
      frames_change = frames_change || cv::norm(frame, first_frame, cv::NORM_INF) > 0;
    }
    EXPECT_TRUE(frames_change) << "the synthetic head view shows the arm moving";
  }
  EXPECT_FALSE(fs::exists(recording_ / "episode_2.hdf5"));
}

TEST_F(RecordReplay, RecordingTwiceGivesTheSameBytes) {
  ASSERT_EQ(record_status_, 0);
  const fs::path again = temp_dir("recording_again");
  ASSERT_EQ(record_into(again, record_config(2, 7.0)), 0);
  for (const char* name : {"episode_0.hdf5", "episode_1.hdf5"}) {
    EXPECT_TRUE(file_bytes(recording_ / name) == file_bytes(again / name)) << name;
  }
}

TEST_F(RecordReplay, RecordRejectsBadSettingsBeforeStartingAnything) {
  const fs::path dir = temp_dir("bad_record");
  std::string yaml = record_config(1, 1.0);
  yaml.replace(yaml.find("reset_s: 1.5"), 12, "reset_s: 1.5, motion_threshold: -1");
  try {
    record_into(dir, yaml);
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("record.motion_threshold"), std::string::npos) << e.what();
  }
  yaml = record_config(1, 1.0);
  yaml.replace(yaml.find("reset_s: 1.5"), 12, "reset_s: 1.5, episods: 3");
  EXPECT_THROW(record_into(dir, yaml), ConfigError);
  EXPECT_FALSE(fs::exists(dir / "episode_0.hdf5"));
}

TEST_F(RecordReplay, PassiveRecordingKeepsOnlyMotionAndUsesTheNextStateAsAction) {
  // Nobody moves the passive robot: the first frame is kept, every later one is still.
  const fs::path dir = temp_dir("passive");
  std::string yaml = record_config(1, 2.0);
  yaml.replace(yaml.find("reset_s: 1.5"), 12, "reset_s: 0, teleop: passive");
  ASSERT_EQ(record_into(dir, yaml), 0);
  EpisodeReader reader((dir / "episode_0.hdf5").string());
  ASSERT_EQ(reader.length(), 1u);
  std::vector<double> qpos(13), action(13);
  reader.read_qpos(0, qpos);
  reader.read_action(0, action);
  EXPECT_EQ(qpos, action);  // the last row's action is its own state (nothing came after it)
  EXPECT_EQ(qpos, std::vector<double>(13, 0.0));  // the sim limbs' initial position
}

TEST_F(RecordReplay, MaskedRecordingKeepsOnlyTheHandAndTheObject) {
  const fs::path dir = temp_dir("masked");
  std::string yaml = record_config(1, 1.0);
  yaml.replace(yaml.find("reset_s: 1.5"), 12, "reset_s: 1.5, store: masked");
  yaml += "masking: {mode: background, hand_dilation_px: 3}\n";
  ASSERT_EQ(record_into(dir, yaml), 0);
  EpisodeReader masked((dir / "episode_0.hdf5").string());
  EpisodeReader raw((recording_ / "episode_0.hdf5").string());
  cv::Mat m, r;
  masked.read_rgb(0, 0, m);  // cam_high, first frame: the scene from the same seed and home pose
  raw.read_rgb(0, 0, r);
  ASSERT_EQ(m.size(), r.size());
  std::size_t black = 0, kept = 0, other = 0;
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      const cv::Vec3b pm = m.at<cv::Vec3b>(y, x);
      if (pm == cv::Vec3b(0, 0, 0)) {
        ++black;
      } else if (pm == r.at<cv::Vec3b>(y, x)) {
        ++kept;  // a kept pixel is the camera's pixel, unchanged
      } else {
        ++other;
      }
    }
  }
  EXPECT_EQ(other, 0u);
  EXPECT_GT(kept, 0u);                       // the hand and the apple are there
  EXPECT_GT(black, m.total() / 2);           // the table and the floor are gone
}

// ---------------------------------------------------------------------------------------------
// replay

// Pictures off unless asked for (they are the slow part).
std::string replay_config(const std::string& model, const std::string& episodes,
                          const std::string& outputs = "{video: false, snapshot_every: 0}") {
  return "policy: {model: " + model + ", task: task_a}\n" + "outputs: " + outputs + "\n" +
         "task: {name: task_a, keep: [hand, apple]}\n"
         "masking: {mode: background}\n"
         "rates: {camera_hz: 30}\n"
         "smoothing: {ensemble_k: 0.01}\n"
         "replay: {episodes: " + episodes + ", actions: true}\n";
}

int replay_into(const fs::path& out, const std::string& yaml) {
  const YAML::Node root = YAML::Load(yaml);
  AppOptions options;
  options.output_dir = out.string();
  options.quiet = true;
  return run_replay(Params(root, ""), options);
}

TEST_F(RecordReplay, ReplayGivesAFiniteErrorTableAndRepeatsBitForBit) {
  ASSERT_EQ(record_status_, 0);
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());

  const fs::path first = temp_dir("replay_1"), second = temp_dir("replay_2");
  ASSERT_EQ(replay_into(first, replay_config(model, recording_.string(), "{tile_width: 96, snapshot_every: 100}")), 0);
  ASSERT_EQ(replay_into(second, replay_config(model, "[" + (recording_ / "episode_1.hdf5").string() + ", " +
                                                         (recording_ / "episode_0.hdf5").string() + "]")),
            0);

  std::size_t total = 0;
  std::vector<std::size_t> lengths;
  for (int e = 0; e < 2; ++e) {
    lengths.push_back(EpisodeReader((recording_ / ("episode_" + std::to_string(e) + ".hdf5")).string()).length());
    total += lengths.back();
  }
  const YAML::Node report = YAML::LoadFile((first / "replay.json").string());
  EXPECT_EQ(report["joints"].as<int>(), 13);
  EXPECT_EQ(report["steps"].as<std::size_t>(), total);
  for (const char* kind : {"first", "ensembled"}) {
    const YAML::Node table = report[kind];
    ASSERT_TRUE(table.IsMap()) << kind;
    EXPECT_EQ(table["nonfinite_steps"].as<int>(), 0);
    ASSERT_EQ(table["mae"].size(), 13u);
    for (std::size_t j = 0; j < 13; ++j) {
      // Every number is finite (non-finite ones are written as null) and the three agree:
      // 0 < MAE <= RMSE <= max (an untrained policy does not reproduce the demonstration).
      const double mae = table["mae"][j].as<double>(), rmse = table["rmse"][j].as<double>(),
                   max = table["max"][j].as<double>();
      EXPECT_GT(mae, 0) << kind << " joint " << j;
      EXPECT_LE(mae, rmse * (1 + 1e-12)) << kind << " joint " << j;
      EXPECT_LE(rmse, max * (1 + 1e-12)) << kind << " joint " << j;
    }
  }
  ASSERT_EQ(report["episodes"].size(), 2u);
  EXPECT_EQ(report["episodes"][0]["steps"].as<std::size_t>(), lengths[0]);
  // The tiny policy's chunk is 4: its steps k = 2 and k = 4 against the actions recorded
  // then, over every step that has them (k - 1 fewer per episode).
  for (const auto& [k, missing] : {std::pair{"2", 1u}, std::pair{"4", 3u}}) {
    const YAML::Node table = report["chunk_steps"][k];
    ASSERT_TRUE(table.IsMap()) << "chunk step " << k;
    EXPECT_EQ(table["steps"].as<std::size_t>(), total - 2 * missing) << "chunk step " << k;
    EXPECT_GT(table["mae_all"].as<double>(), 0) << "chunk step " << k;
  }

  // The same episode replayed by the two runs (episode_0 is the first of one, the second of
  // the other): the same actions, bit for bit.
  const std::vector<char> a = file_bytes(first / "replay_actions_0.npy"), b = file_bytes(second / "replay_actions_1.npy");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b);
  // npy float64 [T, 1 + 2 * 13]: the header, then T rows.
  EXPECT_EQ(a.size() - 128, lengths[0] * (1 + 2 * 13) * sizeof(double));

  // The pictures of the run: one video frame per replayed step, a snapshot every 100 steps.
  ASSERT_EQ(report["pictures"].size(), 1 + (total + 99) / 100);
  EXPECT_TRUE(fs::exists(first / "snapshot_000100.png"));
  cv::VideoCapture video(report["pictures"][0].as<std::string>());
  ASSERT_TRUE(video.isOpened());
  cv::Mat frame;
  std::size_t frames = 0;
  while (video.read(frame)) ++frames;
  EXPECT_EQ(frames, total);
}

TEST_F(RecordReplay, ReplayWritesThePolicyInputsOfEvenlySpreadStepsForCalibration) {
  ASSERT_EQ(record_status_, 0);
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  const fs::path out = temp_dir("replay_calibration");
  std::string yaml = replay_config(model, recording_.string());
  yaml.replace(yaml.find("actions: true"), 13, "actions: false, calibration: 5");
  ASSERT_EQ(replay_into(out, yaml), 0);

  std::vector<std::size_t> lengths;
  for (int e = 0; e < 2; ++e) {
    lengths.push_back(EpisodeReader((recording_ / ("episode_" + std::to_string(e) + ".hdf5")).string()).length());
  }
  const std::size_t total = lengths[0] + lengths[1];
  const NpyArray images = read_npy((out / "calibration" / "images.npy").string());
  const NpyArray qpos = read_npy((out / "calibration" / "qpos.npy").string());
  EXPECT_EQ(images.dtype, DType::kUInt8);
  EXPECT_EQ(images.shape, (std::vector<int64_t>{5, 1, 2, 3, 32, 40}));  // the tiny policy's 2 views
  ASSERT_EQ(qpos.dtype, DType::kFloat32);
  ASSERT_EQ(qpos.shape, (std::vector<int64_t>{5, 1, 13}));
  // Sample k is step floor(k * total / 5): its recorded qpos, in float32 as the policy got it.
  std::vector<double> recorded(13);
  for (std::size_t k = 0; k < 5; ++k) {
    const std::size_t step = k * total / 5;
    const int e = step < lengths[0] ? 0 : 1;
    EpisodeReader((recording_ / ("episode_" + std::to_string(e) + ".hdf5")).string())
        .read_qpos(e == 0 ? step : step - lengths[0], recorded);
    const float* row = reinterpret_cast<const float*>(qpos.data.data()) + k * 13;
    for (std::size_t j = 0; j < 13; ++j) EXPECT_EQ(row[j], static_cast<float>(recorded[j])) << "sample " << k;
  }
  // The views as the policy saw them (masked: mostly black, not all).
  const std::size_t per_sample = images.data.size() / 5;
  for (std::size_t k = 0; k < 5; ++k) {
    const auto first = images.data.begin() + static_cast<std::ptrdiff_t>(k * per_sample);
    EXPECT_GT(std::count_if(first, first + static_cast<std::ptrdiff_t>(per_sample), [](uint8_t v) { return v > 0; }), 0)
        << "sample " << k;
  }
  const YAML::Node report = YAML::LoadFile((out / "replay.json").string());
  EXPECT_EQ(report["calibration_inputs"].as<int>(), 5);
  EXPECT_EQ(report["calibration_files"].size(), 2u);

  // What they are for: the policy's ONNX file converted in a lower precision, calibrated on them.
  const fs::path converted = out / "tiny_auto.omni", log = out / "convert.txt";
  const std::string command = "'" + testing::build_tool("omni-convert").string() + "' '" +
                              (testing::golden_dir() / "act.onnx").string() + "' -o '" + converted.string() +
                              "' --precision auto --calibrate '" + (out / "calibration").string() + "' > '" +
                              log.string() + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const std::vector<char> text = file_bytes(log);
  EXPECT_NE(std::string(text.begin(), text.end()).find("on 5 calibration inputs (--calibrate)"), std::string::npos)
      << std::string(text.begin(), text.end());
  EXPECT_TRUE(fs::exists(converted));

  // Asked for more than there are steps: one per step.
  const fs::path few = temp_dir("replay_calibration_few");
  yaml = replay_config(model, (recording_ / "episode_0.hdf5").string());
  yaml.replace(yaml.find("actions: true"), 13, "actions: false, max_steps: 3, calibration: 10");
  ASSERT_EQ(replay_into(few, yaml), 0);
  EXPECT_EQ(read_npy((few / "calibration" / "qpos.npy").string()).shape, (std::vector<int64_t>{3, 1, 13}));
  yaml.replace(yaml.find("calibration: 10"), 15, "calibration: -1");
  try {
    replay_into(temp_dir("replay_calibration_bad"), yaml);
    ADD_FAILURE() << "a negative replay.calibration was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("replay.calibration"), std::string::npos) << e.what();
  }
}

TEST_F(RecordReplay, ReplayRejectsEpisodesThatDoNotFitThePolicy) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  const fs::path dir = temp_dir("replay_reject");
  {
    EpisodeWriter writer((dir / "short_state.hdf5").string(), {{"cam_high", 32, 40}, {"cam_wrist", 32, 40}}, 14, true);
    const cv::Mat frame(32, 40, CV_8UC3, cv::Scalar(0, 0, 0));
    const std::vector<double> row(14, 0.0);
    writer.append(std::vector<cv::Mat>{frame, frame}, row, row);
    writer.close();
  }
  try {
    replay_into(dir / "out", replay_config(model, (dir / "short_state.hdf5").string()));
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short_state.hdf5: qpos has 14 values"), std::string::npos) << e.what();
  }
  {
    EpisodeWriter writer((dir / "other_cameras.hdf5").string(), {{"top", 32, 40}}, 13, true);
    const std::vector<double> row(13, 0.0);
    writer.append(std::vector<cv::Mat>{cv::Mat(32, 40, CV_8UC3, cv::Scalar(0, 0, 0))}, row, row);
    writer.close();
  }
  try {
    replay_into(dir / "out", replay_config(model, (dir / "other_cameras.hdf5").string()));
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("replay.cameras.cam_high"), std::string::npos) << e.what();
  }
  EXPECT_THROW(replay_into(dir / "out", replay_config(model, (dir / "nothing").string())), ConfigError);
}

}  // namespace
}  // namespace omni::robot
