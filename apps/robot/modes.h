// The four things omni-robot does; main.cpp parses the command line and the config, then
// calls one. Each reads its sections of the config (rejecting unknown keys) before it starts
// any device, so a config error never leaves a robot half started.
#pragma once

#include <string>

#include "core/params.h"

namespace omni::robot {

struct AppOptions {
  std::string config_dir;       // relative paths in the config resolve against it
  std::string output_dir;       // metrics, recordings, pictures
  double duration_s = 0;        // 0: until SIGINT/SIGTERM or the end of the input
  bool quiet = false;           // no progress lines
};

int run_closed_loop(const Params& config, const AppOptions& options);  // loop/run_mode.cpp
int run_record(const Params& config, const AppOptions& options);       // record/record_mode.cpp
int run_replay(const Params& config, const AppOptions& options);       // record/replay_mode.cpp
int run_eval(const Params& config, const AppOptions& options);         // eval/eval_mode.cpp

// Set by SIGINT/SIGTERM (main installs the handlers); every mode polls it and stops cleanly.
bool stop_requested();

}  // namespace omni::robot
