// The ACT-layout HDF5 episode reader on a hostile file (the input, written to a file of this
// process's own): open and validate, then read every frame of every camera, every qpos and
// action row, as training's data loader and omni-robot replay do. omni::Error is the only
// way to say no.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "fuzz_target.h"
#include "record/episode_file.h"

using namespace omni::robot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/omni_fuzz_episode_" + std::to_string(getpid()) + ".hdf5";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) __builtin_trap();
  try {
    EpisodeReader episode(path);
    std::vector<double> qpos(episode.qpos_dim()), action(episode.action_dim());
    cv::Mat frame;
    for (std::size_t t = 0; t < episode.length(); ++t) {
      for (std::size_t c = 0; c < episode.cameras().size(); ++c) episode.read_rgb(c, t, frame);
      episode.read_qpos(t, qpos);
      episode.read_action(t, action);
    }
  } catch (const omni::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
