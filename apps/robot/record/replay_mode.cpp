// omni-robot replay: the policy over recorded episodes, offline. Each step t of an episode
// feeds its frames (through the ImagePipeline, as in the closed loop) and qpos[t] to the
// policy and compares with the recorded action[t]:
//   first      the chunk's first action (what the policy says for step t);
//   ensembled  ACT's temporal ensemble over the chunks predicted so far (loop/temporal_ensembler.h,
//              smoothing.ensemble_k), which is what the closed loop would aim at.
// Per joint: MAE, RMSE and max |error|, printed as a table and written to replay.json.
// The pictures follow the outputs section (viz/annotator.h: annotated.avi, snapshots), every
// step of every episode, the ensembled action as the command.
//
//   replay:
//     episodes: runs/rec          # a folder (its *.hdf5, sorted) or a list of files
//     cameras: {cam_high: top}    # optional: model view -> dataset name (default: the same name)
//     actions: true               # also write replay_actions_<i>.npy per episode: float64
//                                 #   [T, 1 + 2A], column 0 the step time (t / camera_hz), then
//                                 #   the first action, then the ensembled one, for bit-exact
//                                 #   comparison of two replays (cmp)
//     max_steps: 0                # per episode, 0 = all
//     calibration: 0              # N > 0: also write N of the policy's inputs, spread over the
//                                 #   replayed steps, to calibration/ (images.npy, qpos.npy) for
//                                 #   omni-convert --calibrate (record/calibration_inputs.h)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/config_path.h"
#include "loop/action_log.h"
#include "loop/control_loop.h"
#include "loop/temporal_ensembler.h"
#include "modes.h"
#include "omni/durable_file.h"
#include "policy/policy.h"
#include "policy/policy_stage.h"
#include "record/calibration_inputs.h"
#include "record/episode_file.h"
#include "vision/image_pipeline.h"
#include "viz/annotator.h"

namespace omni::robot {

namespace {

// Per-joint error sums of one kind of prediction.
struct ErrorTable {
  std::vector<double> sum_abs, sum_sq, max_abs;
  std::uint64_t steps = 0, nonfinite = 0;

  explicit ErrorTable(std::size_t joints) : sum_abs(joints, 0.0), sum_sq(joints, 0.0), max_abs(joints, 0.0) {}

  void add(std::span<const double> predicted, std::span<const double> recorded) {
    bool finite = true;
    for (std::size_t j = 0; j < sum_abs.size(); ++j) {
      const double e = std::abs(predicted[j] - recorded[j]);
      if (!std::isfinite(e)) {
        finite = false;
        max_abs[j] = std::numeric_limits<double>::infinity();
      }
      sum_abs[j] += e;
      sum_sq[j] += e * e;
      max_abs[j] = std::max(max_abs[j], e);
    }
    nonfinite += finite ? 0 : 1;
    ++steps;
  }
  double mae(std::size_t j) const { return steps ? sum_abs[j] / static_cast<double>(steps) : 0.0; }
  double rmse(std::size_t j) const { return steps ? std::sqrt(sum_sq[j] / static_cast<double>(steps)) : 0.0; }
  // Over all joints.
  double mae_all() const {
    double s = 0;
    for (double v : sum_abs) s += v;
    return steps ? s / static_cast<double>(steps * sum_abs.size()) : 0.0;
  }
  double rmse_all() const {
    double s = 0;
    for (double v : sum_sq) s += v;
    return steps ? std::sqrt(s / static_cast<double>(steps * sum_sq.size())) : 0.0;
  }
  double max_all() const { return max_abs.empty() ? 0.0 : *std::max_element(max_abs.begin(), max_abs.end()); }
};

// The episode files: replay.episodes is a folder or a file, or a list of them.
std::vector<std::string> episode_files(const Params& replay, const std::string& config_dir) {
  if (!replay.has("episodes")) replay.fail("episodes", "missing (a folder of .hdf5 episodes or a list of files)");
  std::vector<std::string> entries;
  try {
    entries = {replay.string("episodes")};
  } catch (const ConfigError&) {
    entries = replay.strings("episodes", {});
  }
  std::vector<std::string> files;
  for (const std::string& entry : entries) {
    const std::string path = resolve_config_path(config_dir, entry);
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      std::vector<std::string> found;
      for (const auto& item : std::filesystem::directory_iterator(path, ec)) {
        if (item.path().extension() == ".hdf5" || item.path().extension() == ".h5") found.push_back(item.path().string());
      }
      if (found.empty()) replay.fail("episodes", path + ": no .hdf5 files in this folder");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (std::filesystem::is_regular_file(path, ec)) {
      files.push_back(path);
    } else {
      replay.fail("episodes", path + ": no such file or folder");
    }
  }
  if (files.empty()) replay.fail("episodes", "lists no episode");
  return files;
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
      out += buffer;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_table(const ErrorTable& table) {
  std::string out = "{\"steps\": " + std::to_string(table.steps) + ", \"nonfinite_steps\": " +
                    std::to_string(table.nonfinite);
  auto list = [&](const char* name, auto&& value) {
    out += std::string(", \"") + name + "\": [";
    for (std::size_t j = 0; j < table.sum_abs.size(); ++j) out += (j ? ", " : "") + json_number(value(j));
    out += "]";
  };
  list("mae", [&](std::size_t j) { return table.mae(j); });
  list("rmse", [&](std::size_t j) { return table.rmse(j); });
  list("max", [&](std::size_t j) { return table.max_abs[j]; });
  out += ", \"mae_all\": " + json_number(table.mae_all()) + ", \"rmse_all\": " + json_number(table.rmse_all()) +
         ", \"max_all\": " + json_number(table.max_all()) + "}";
  return out;
}

void print_table(const ErrorTable& first, const ErrorTable& ensembled) {
  std::printf("%-6s %12s %12s %12s %12s %12s %12s\n", "joint", "MAE first", "RMSE first", "max first", "MAE ens",
              "RMSE ens", "max ens");
  for (std::size_t j = 0; j < first.sum_abs.size(); ++j) {
    std::printf("%-6zu %12.6f %12.6f %12.6f %12.6f %12.6f %12.6f\n", j, first.mae(j), first.rmse(j),
                first.max_abs[j], ensembled.mae(j), ensembled.rmse(j), ensembled.max_abs[j]);
  }
  std::printf("%-6s %12.6f %12.6f %12.6f %12.6f %12.6f %12.6f\n", "all", first.mae_all(), first.rmse_all(),
              first.max_all(), ensembled.mae_all(), ensembled.rmse_all(), ensembled.max_all());
}

}  // namespace

int run_replay(const Params& config, const AppOptions& options) {
  const Params replay = config.child("replay");
  const std::vector<std::string> files = episode_files(replay, options.config_dir);
  std::map<std::string, std::string> camera_map;  // model view -> dataset
  const Params cameras_section = replay.child("cameras");
  const bool write_actions = replay.flag("actions", true);
  const std::int64_t max_steps = replay.integer("max_steps", 0);
  if (max_steps < 0) replay.fail("max_steps", "must be 0 (all) or a number of steps");
  const std::int64_t calibration_samples = replay.integer("calibration", 0);
  if (calibration_samples < 0) replay.fail("calibration", "must be 0 (none) or a number of inputs to write");
  const LoopSettings loop = LoopSettings::from_config(config.child("rates"), config.child("smoothing"),
                                                      config.child("safety"), config.child("loop"));
  const std::vector<std::string> prompts = config.child("task").strings("keep", {});
  const std::string output_dir = options.output_dir.empty() ? std::string(".") : options.output_dir;

  Policy policy(config.child("policy"), options.config_dir);
  const PolicyInfo& info = policy.info();
  for (const std::string& view : info.camera_names) camera_map[view] = cameras_section.string(view, view);
  cameras_section.reject_unknown();
  replay.reject_unknown();
  ImagePipeline pipeline(config.child("masking"), prompts, info.camera_names, info.image_height, info.image_width,
                         options.config_dir);
  const RealtimeClock stopwatch;
  PolicyStage policy_stage(pipeline, policy, stopwatch);

  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  check(!ec, output_dir + ": cannot create the output folder (" + ec.message() + ")");
  Annotator annotator(config.child("outputs"), output_dir, info.camera_names, info.chunk_size, info.action_dim);
  AnnotatedTick picture;
  picture.views.resize(info.camera_names.size());
  picture.masks.resize(info.camera_names.size());
  picture.attention_height = info.attention_height;
  picture.attention_width = info.attention_width;
  std::uint64_t global_step = 0;

  const std::size_t views = info.camera_names.size();
  const std::size_t action_dim = static_cast<std::size_t>(info.action_dim);
  const std::size_t state_dim = static_cast<std::size_t>(info.state_dim);
  TemporalEnsembler ensembler(static_cast<std::size_t>(info.chunk_size), action_dim, loop.ensemble_k);
  ErrorTable first_total(action_dim), ensembled_total(action_dim);
  // The chunk's later steps against what was recorded then: a policy that copies its state
  // into its first action has a small first-action error and a fixed point anywhere; its
  // error at k = T/2 and k = T is large.
  const std::size_t chunk = static_cast<std::size_t>(info.chunk_size);
  const std::vector<std::size_t> later_steps = chunk >= 2 ? std::vector<std::size_t>{std::max<std::size_t>(2, chunk / 2), chunk}
                                                          : std::vector<std::size_t>{};
  std::vector<ErrorTable> later_total(later_steps.size(), ErrorTable(action_dim));
  Observation observation{std::vector<Frame>(views), std::vector<double>(state_dim)};
  std::vector<Frame>& frames = observation.frames;
  std::vector<double>& qpos = observation.state;
  std::vector<float> predicted(chunk * action_dim);
  std::vector<double> recorded(action_dim), first(action_dim), ensembled(action_dim), later(action_dim),
      row(2 * action_dim);
  std::vector<std::string> action_files;
  std::string episodes_json;

  // Every episode is opened and checked against the policy before the first inference (and
  // closed again: a data set of thousands of episodes must not hold thousands of files open).
  std::vector<std::vector<std::size_t>> cameras_of_views;  // [episode][view] -> camera index
  std::size_t total_steps = 0;
  for (const std::string& file : files) {
    EpisodeReader reader(file);
    total_steps +=
        max_steps > 0 ? std::min<std::size_t>(reader.length(), static_cast<std::size_t>(max_steps)) : reader.length();
    check(reader.qpos_dim() == state_dim, file + ": qpos has " + std::to_string(reader.qpos_dim()) +
                                              " values per step, the policy's state " + std::to_string(state_dim));
    check(reader.action_dim() == action_dim, file + ": action has " + std::to_string(reader.action_dim()) +
                                                 " values per step, the policy's " + std::to_string(action_dim));
    std::vector<std::size_t> camera_of_view(views);
    for (std::size_t v = 0; v < views; ++v) {
      try {
        camera_of_view[v] = reader.camera_index(camera_map[info.camera_names[v]]);
      } catch (const Error& error) {
        cameras_section.fail(info.camera_names[v], error.what());
      }
    }
    cameras_of_views.push_back(std::move(camera_of_view));
  }

  if (!options.quiet) {
    std::printf("replay: %zu episode%s, policy %d views %dx%d, chunk %d\n", files.size(), files.size() == 1 ? "" : "s",
                static_cast<int>(views), info.image_width, info.image_height, info.chunk_size);
  }
  CalibrationInputs calibration((std::filesystem::path(output_dir) / "calibration").string(),
                                static_cast<std::size_t>(calibration_samples), total_steps, info);
  bool stopped = false;
  for (std::size_t e = 0; e < files.size() && !stopped; ++e) {
    EpisodeReader reader(files[e]);  // checked above (its rows are size-checked on every read)
    const std::vector<std::size_t>& camera_of_view = cameras_of_views[e];
    policy_stage.reset();
    ensembler.clear();
    std::unique_ptr<ActionLog> actions;
    if (write_actions) {
      const std::string path =
          (std::filesystem::path(output_dir) / ("replay_actions_" + std::to_string(e) + ".npy")).string();
      actions = std::make_unique<ActionLog>(path, 2 * action_dim);
      action_files.push_back(path);
    }
    ErrorTable first_episode(action_dim), ensembled_episode(action_dim);
    std::size_t steps = reader.length();
    if (max_steps > 0) steps = std::min<std::size_t>(steps, static_cast<std::size_t>(max_steps));
    for (std::size_t t = 0; t < steps; ++t) {
      if (stop_requested()) {
        stopped = true;
        break;
      }
      const Nanos stamp = static_cast<Nanos>(t) * loop.camera_period;
      for (std::size_t v = 0; v < views; ++v) {
        reader.read_bgr(camera_of_view[v], t, frames[v].bgr);
        frames[v].stamp = stamp;
        frames[v].sequence = t;
      }
      reader.read_qpos(t, qpos);
      ActTiming timing;
      policy_stage.act(observation, predicted, timing);
      calibration.offer(static_cast<std::size_t>(global_step), policy.images(), policy.state());
      const std::span<const float> chunk = predicted;
      for (std::size_t d = 0; d < action_dim; ++d) first[d] = chunk[d];
      for (std::size_t i = 0; i < later_steps.size(); ++i) {
        const std::size_t k = later_steps[i];
        if (t + k - 1 >= reader.length()) continue;
        reader.read_action(t + k - 1, recorded);
        for (std::size_t d = 0; d < action_dim; ++d) later[d] = chunk[(k - 1) * action_dim + d];
        later_total[i].add(later, recorded);
      }
      ensembler.add(static_cast<std::int64_t>(t), chunk);
      if (!ensembler.action_at(static_cast<std::int64_t>(t), ensembled)) ensembled = first;
      reader.read_action(t, recorded);
      first_episode.add(first, recorded);
      ensembled_episode.add(ensembled, recorded);
      first_total.add(first, recorded);
      ensembled_total.add(ensembled, recorded);
      if (actions) {
        std::copy(first.begin(), first.end(), row.begin());
        std::copy(ensembled.begin(), ensembled.end(), row.begin() + static_cast<std::ptrdiff_t>(action_dim));
        actions->append(to_seconds(stamp), row);
      }
      for (std::size_t v = 0; v < views; ++v) {
        picture.views[v] = frames[v].bgr;  // headers: add() draws before the next step
        picture.masks[v] = pipeline.mask(v);
      }
      const std::span<const float> attention = policy.spatial_attention();
      picture.attention.assign(attention.begin(), attention.end());
      picture.chunk.assign(chunk.begin(), chunk.end());
      picture.command.assign(ensembled.begin(), ensembled.end());
      picture.stamp = stamp;
      picture.tick = global_step++;
      annotator.add(picture);
    }
    if (actions) actions->close();
    if (!options.quiet) {
      std::printf("replay: %s: %zu steps, MAE first %.6f ensembled %.6f\n", files[e].c_str(),
                  static_cast<std::size_t>(first_episode.steps), first_episode.mae_all(), ensembled_episode.mae_all());
    }
    episodes_json += std::string(episodes_json.empty() ? "" : ",\n    ") + "{\"path\": " + json_string(files[e]) +
                     ", \"steps\": " + std::to_string(first_episode.steps) + ", \"first\": " +
                     json_table(first_episode) + ", \"ensembled\": " + json_table(ensembled_episode) + "}";
  }

  const std::vector<std::string> pictures = annotator.finish();
  const std::vector<std::string> calibration_files = calibration.finish();
  if (!options.quiet) {
    print_table(first_total, ensembled_total);
    for (std::size_t i = 0; i < later_steps.size(); ++i) {
      std::printf("chunk step k=%zu (of %zu): MAE %.6f RMSE %.6f max %.6f over %llu steps\n", later_steps[i], chunk,
                  later_total[i].mae_all(), later_total[i].rmse_all(), later_total[i].max_all(),
                  static_cast<unsigned long long>(later_total[i].steps));
    }
  }
  const std::string json_path = (std::filesystem::path(output_dir) / "replay.json").string();
  {
    std::ostringstream json;
    json << "{\n  \"joints\": " << action_dim << ",\n  \"steps\": " << first_total.steps
         << ",\n  \"stopped\": " << (stopped ? "true" : "false") << ",\n  \"ensemble_k\": " << json_number(loop.ensemble_k)
         << ",\n  \"first\": " << json_table(first_total) << ",\n  \"ensembled\": " << json_table(ensembled_total)
         << ",\n  \"chunk_steps\": {";
    for (std::size_t i = 0; i < later_steps.size(); ++i) {
      json << (i ? ", " : "") << "\"" << later_steps[i] << "\": " << json_table(later_total[i]);
    }
    json << "}"
         << ",\n  \"episodes\": [\n    " << episodes_json << "\n  ],\n  \"action_files\": [";
    for (std::size_t i = 0; i < action_files.size(); ++i) json << (i ? ", " : "") << json_string(action_files[i]);
    json << "],\n  \"pictures\": [";
    for (std::size_t i = 0; i < pictures.size(); ++i) json << (i ? ", " : "") << json_string(pictures[i]);
    json << "],\n  \"calibration_inputs\": " << calibration.taken() << ",\n  \"calibration_files\": [";
    for (std::size_t i = 0; i < calibration_files.size(); ++i) {
      json << (i ? ", " : "") << json_string(calibration_files[i]);
    }
    json << "]\n}\n";
    write_file_durably(json_path, json.str());
  }
  if (!options.quiet) {
    std::printf("replay: wrote %s\n", json_path.c_str());
    if (!pictures.empty()) {
      std::printf("replay: pictures: %s and %zu more\n", pictures.front().c_str(), pictures.size() - 1);
    }
    if (!calibration_files.empty()) {
      const std::string dir = std::filesystem::path(calibration_files.front()).parent_path().string();
      std::printf(
          "replay: %zu calibration inputs in %s (omni-convert MODEL.onnx -o OUT.omni --precision auto "
          "--calibrate %s)\n",
          calibration.taken(), dir.c_str(), dir.c_str());
    }
  }
  return 0;
}

}  // namespace omni::robot
