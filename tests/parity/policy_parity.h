// Parity of the OmniAdapt policy: convert an exported ONNX policy with the converter library,
// run it with the runtime, compare with PyTorch's outputs. The cases and their files are
// the golden layout of converters/torch/omniadapt/golden.py (tests/golden/omniadapt_tiny,
// or a full-size directory written by full_size_parity.py):
//
//   {variant}.onnx; images.npy, qpos.npy                      the inputs of every case
//   {variant}_task{k}_actions.npy [+ _spatial_attention.npy]  freeze, set_task(task_names[k])
//   unseen_embedding.npy, {variant}_unseen_actions.npy        task 0 + set_task_embedding
//   adapt_images.npy [S, ...], {variant}_adapt_actions.npy    a fresh session, task 0, S
//   {variant}_after_adapt_actions.npy                         adapt runs, then one frozen run
//
// Each comparison passes when max |ours - expected| <= 1e-4 * max(1, max |expected|).
#pragma once

#include <string>
#include <vector>

#include "omni/omni.h"

namespace omni::parity {

struct Comparison {
  std::string name;          // "task1 actions", "adapt run 2 actions", ...
  double max_abs_error = 0;  // NaN-safe: a NaN anywhere makes it infinite
  double bound = 0;          // 1e-4 * max(1, max |expected|)
  std::string problem;       // a shape/dtype mismatch; empty if the values were compared
  bool required = true;      // false: reported only (see PolicyOptions::attention_required)
  std::vector<float> ours;   // the runtime's output (empty on a shape/dtype mismatch)

  bool passed() const { return problem.empty() && max_abs_error <= bound; }
};

struct PolicyReport {
  std::vector<Comparison> comparisons;
  size_t model_file_bytes = 0;  // the converted .omni file
  double convert_seconds = 0;   // ONNX -> optimized graph -> .omni file
  double load_seconds = 0;      // Session::load of that file
  double run_seconds = 0;       // the mean of the timed run() calls
  size_t runs = 0;
  size_t dabn_layers = 0;
  std::vector<std::string> task_names;
  bool all_passed() const;  // every required comparison
};

struct PolicyOptions {
  SessionOptions session;
  std::string work_dir;  // where the .omni file stays; empty: a temp file, removed after load
  bool optimize = true;  // run the graph passes, as omni-convert does
  // Which trained tasks to compare (-1: every task in task_names).
  int max_tasks = -1;
  // The spatial_attention output is compared with the same bound; false reports it without
  // failing. (Its float32 noise floor at full size, PyTorch's as much as ours against a
  // float64 run, comes within 2x of the bound: the criterion is meant for the actions.)
  bool attention_required = true;
};

// Runs every case of `dir` for `variant` ("act" or "hit"). Throws omni::Error when a file is
// missing or the conversion fails.
PolicyReport check_policy(const std::string& dir, const std::string& variant, const PolicyOptions& options);

// "task1 actions: max abs error 2.1e-06 (bound 1.8e-04) PASS"
std::string describe(const Comparison& c);

}  // namespace omni::parity
