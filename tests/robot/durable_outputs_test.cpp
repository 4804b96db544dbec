// Every output the tools write is durable: written under PATH.tmp, fsynced, renamed; a write
// error is reported naming the file (every time it is asked) and no partial file carries the
// final name. The app's (actions.npy, episodes, JSON, PNG, the video) and the runtime's and
// converter's (.omni, .npy). Write errors come from a file-size limit (RLIMIT_FSIZE: a full disk as the writer
// sees it) and from an output folder removed mid-run.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/params.h"
#include "loop/action_log.h"
#include "omni/durable_file.h"
#include "omni/graph/model_file.h"
#include "omni/npy.h"
#include "record/episode_file.h"
#include "test_files.h"
#include "tiny_policy.h"
#include "viz/annotator.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;

// Writes past `bytes` fail with EFBIG while this lives (SIGXFSZ ignored).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = saved_;
    limit.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_);
  }

 private:
  rlimit saved_{};
  void (*previous_)(int) = nullptr;
};

void append_rows(ActionLog& log, int rows) {
  const std::vector<double> command(13, 0.25);
  for (int i = 0; i < rows; ++i) log.append(i * 0.01, command);
}

TEST(DurableOutputs, ActionLogIsRenamedOnlyWhenComplete) {
  const fs::path dir = testing::scratch_dir("durable_ok");
  const fs::path path = dir / "actions.npy";
  ActionLog log(path.string(), 13);
  append_rows(log, 50);
  EXPECT_FALSE(fs::exists(path)) << "the final name appears only at close";
  log.close();
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir / "actions.npy.tmp"));
  EXPECT_EQ(fs::file_size(path), 128u + 50u * 14u * sizeof(double));
}

TEST(DurableOutputs, AFullDiskIsReportedEveryTimeAndLeavesNoFile) {
  const fs::path dir = testing::scratch_dir("durable_full");
  const fs::path path = dir / "actions.npy";
  {
    FileSizeLimit limit(4096);
    ActionLog log(path.string(), 13);
    append_rows(log, 2000);  // 224 kB
    try {
      log.close();
      ADD_FAILURE() << "close() reported no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
    // A caller closing again (ControlLoop::finish closes first) still sees the error.
    EXPECT_THROW(log.close(), Error);
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir / "actions.npy.tmp"));

  FileSizeLimit limit(100);
  EXPECT_THROW(write_file_durably((dir / "metrics.json").string(), std::string(1000, 'x')), Error);
  EXPECT_FALSE(fs::exists(dir / "metrics.json"));
  EXPECT_FALSE(fs::exists(dir / "metrics.json.tmp"));
}

TEST(DurableOutputs, AnOutputFolderRemovedMidRunIsAnError) {
  const fs::path dir = testing::scratch_dir("durable_gone");
  ActionLog log((dir / "actions.npy").string(), 13);
  append_rows(log, 10);
  fs::remove_all(dir);
  EXPECT_THROW(log.close(), Error);
  EXPECT_THROW(write_file_durably((dir / "eval.json").string(), "{}"), Error);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(DurableOutputs, AnEpisodeNeverClosedKeepsItsTemporaryName) {
  const fs::path dir = testing::scratch_dir("durable_episode");
  const std::vector<cv::Mat> frames = {cv::Mat(8, 10, CV_8UC3, cv::Scalar(1, 2, 3))};
  const std::vector<double> q(13, 0.5);
  {
    EpisodeWriter unfinished((dir / "episode_0.hdf5").string(), {{"cam", 8, 10}}, 13, true);
    unfinished.append(frames, q, q);
    unfinished.flush();
  }  // destroyed without close(): an error path
  EXPECT_FALSE(fs::exists(dir / "episode_0.hdf5"));
  EXPECT_TRUE(fs::exists(dir / "episode_0.hdf5.tmp")) << "kept, readable up to its last flush";
  EXPECT_EQ(EpisodeReader((dir / "episode_0.hdf5.tmp").string()).length(), 1u);

  EpisodeWriter finished((dir / "episode_1.hdf5").string(), {{"cam", 8, 10}}, 13, true);
  finished.append(frames, q, q);
  finished.close();
  EXPECT_TRUE(fs::exists(dir / "episode_1.hdf5"));
  EXPECT_FALSE(fs::exists(dir / "episode_1.hdf5.tmp"));
}

TEST(DurableOutputs, ModelAndNpyFilesReportAFullDisk) {
  const fs::path dir = testing::scratch_dir("durable_runtime");
  const graph::Graph policy = graph::read_model_file(testing::tiny_policy_model());
  const std::vector<float> values(1000, 1.5f);
  FileSizeLimit limit(2000);
  for (const fs::path& path : {dir / "policy.omni", dir / "output.npy"}) {
    try {
      if (path.extension() == ".omni") {
        graph::write_model_file(policy, path.string());
      } else {
        write_npy(path.string(), DType::kFloat32, {1000}, values.data());
      }
      ADD_FAILURE() << path << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  }
}

void add_frames(Annotator& annotator, int frames) {
  AnnotatedTick tick;
  tick.views = {cv::Mat(48, 64, CV_8UC3, cv::Scalar(40, 90, 160))};
  tick.chunk.assign(4 * 13, 0.1f);
  tick.command.assign(13, 0.2);
  for (int i = 0; i < frames; ++i) {
    tick.tick = static_cast<std::uint64_t>(i);
    annotator.add(tick);
  }
}

TEST(DurableOutputs, TheVideoAppearsWholeOrNotAtAll) {
  const fs::path dir = testing::scratch_dir("durable_video");
  const Params outputs(YAML::Load("{video: true, snapshot_every: 0}"), "outputs");
  {
    Annotator annotator(outputs, dir.string(), {"cam"}, 4, 13);
    add_frames(annotator, 20);
    EXPECT_FALSE(fs::exists(dir / "annotated.avi")) << "the final name appears only at finish";
    EXPECT_EQ(annotator.finish(), std::vector<std::string>{(dir / "annotated.avi").string()});
    EXPECT_TRUE(fs::exists(dir / "annotated.avi"));
    EXPECT_FALSE(fs::exists(dir / "annotated.tmp.avi"));
  }
  fs::remove(dir / "annotated.avi");
  Annotator annotator(outputs, dir.string(), {"cam"}, 4, 13);
  {
    FileSizeLimit limit(30000);  // a few frames fit, not all, and not the index
    add_frames(annotator, 40);
    try {
      annotator.finish();
      ADD_FAILURE() << "finish() reported no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("annotated.avi"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir / "annotated.avi"));
  EXPECT_FALSE(fs::exists(dir / "annotated.tmp.avi"));
}

}  // namespace
}  // namespace omni::robot
