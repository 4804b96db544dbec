#include "policy_parity.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "omni/graph/model_file.h"
#include "omni/npy.h"
#include "omni/onnx_import/convert.h"
#include "omni/onnx_import/optimize.h"

namespace omni::parity {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string shape_text(std::span<const int64_t> shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

NpyArray load(const fs::path& path) {
  check(fs::exists(path), "parity: missing file " + path.string());
  return read_npy(path.string());
}

// Copies element block `index` of `a` (its first dim split into equal blocks) into `t`.
void feed(const TensorView& t, const NpyArray& a, size_t index = 0, size_t blocks = 1) {
  check(a.dtype == t.dtype() && a.data.size() == t.bytes() * blocks,
        "parity: input '" + std::string(t.name()) + "' is " + std::string(dtype_name(t.dtype())) + shape_text(t.shape()) +
            ", the file holds " + std::string(dtype_name(a.dtype)) + shape_text(a.shape) +
            (blocks > 1 ? " (" + std::to_string(blocks) + " of them)" : ""));
  std::memcpy(t.data(), a.data.data() + index * t.bytes(), t.bytes());
}

Comparison compare(const std::string& name, const TensorView& out, const NpyArray& expected, size_t index = 0,
                   size_t blocks = 1) {
  Comparison c{name};
  std::vector<int64_t> want(expected.shape.begin() + (blocks > 1 ? 1 : 0), expected.shape.end());
  if (expected.dtype != DType::kFloat32 || out.dtype() != DType::kFloat32 ||
      std::vector<int64_t>(out.shape().begin(), out.shape().end()) != want) {
    c.problem = "ours is " + std::string(dtype_name(out.dtype())) + shape_text(out.shape()) + ", expected " +
                std::string(dtype_name(expected.dtype)) + shape_text(want);
    return c;
  }
  const auto ours = out.values<const float>();
  c.ours.assign(ours.begin(), ours.end());
  const float* ref = reinterpret_cast<const float*>(expected.data.data()) + index * ours.size();
  double largest = 0;
  for (size_t i = 0; i < ours.size(); ++i) {
    const double e = std::abs(double(ours[i]) - ref[i]);
    c.max_abs_error = std::isnan(e) ? std::numeric_limits<double>::infinity() : std::max(c.max_abs_error, e);
    if (std::isinf(c.max_abs_error)) break;
    largest = std::max(largest, std::abs(double(ref[i])));
  }
  c.bound = 1e-4 * std::max(1.0, largest);
  return c;
}

}  // namespace

bool PolicyReport::all_passed() const {
  for (const Comparison& c : comparisons) {
    if (c.required && !c.passed()) return false;
  }
  return !comparisons.empty();
}

std::string describe(const Comparison& c) {
  char text[160];
  if (!c.problem.empty()) return c.name + ": " + c.problem + " FAIL";
  std::snprintf(text, sizeof text, ": max abs error %.3g (bound %.3g) %s", c.max_abs_error, c.bound,
                c.required ? (c.passed() ? "PASS" : "FAIL") : (c.passed() ? "within (reported only)" : "over (reported only)"));
  return c.name + text;
}

PolicyReport check_policy(const std::string& dir_name, const std::string& variant, const PolicyOptions& options) {
  const fs::path dir(dir_name);
  PolicyReport report;

  const fs::path work = options.work_dir.empty() ? fs::temp_directory_path() : fs::path(options.work_dir);
  fs::create_directories(work);
  const fs::path model_path = work / (variant + "_" + std::to_string(getpid()) + ".omni");
  auto t0 = Clock::now();
  graph::Graph g = onnx_import::convert_file((dir / (variant + ".onnx")).string());
  if (options.optimize) onnx_import::optimize(g);
  graph::write_model_file(g, model_path.string());
  report.convert_seconds = seconds_since(t0);
  report.model_file_bytes = fs::file_size(model_path);

  t0 = Clock::now();
  Session s = Session::load(model_path.string(), options.session);
  report.load_seconds = seconds_since(t0);
  if (options.work_dir.empty()) fs::remove(model_path);  // mapped: stays readable until the session ends
  for (const StepInfo& step : s.steps()) report.dabn_layers += step.node.rfind("DABN ", 0) == 0;
  const auto names_it = s.metadata().find("task_names");
  check(names_it != s.metadata().end() && std::holds_alternative<std::vector<std::string>>(names_it->second),
        "parity: the converted model has no task_names list in its metadata");
  report.task_names = std::get<std::vector<std::string>>(names_it->second);

  const NpyArray images = load(dir / "images.npy");
  const NpyArray qpos = load(dir / "qpos.npy");
  feed(s.input("images"), images);
  feed(s.input("qpos"), qpos);
  auto timed_run = [&]() {
    const auto start = Clock::now();
    s.run();
    report.run_seconds += seconds_since(start);
    ++report.runs;
  };
  const bool has_attention = [&] {
    for (size_t i = 0; i < s.num_outputs(); ++i) {
      if (s.output(i).name() == "spatial_attention") return true;
    }
    return false;
  }();

  // Each trained task, frozen.
  const size_t tasks = options.max_tasks < 0 ? report.task_names.size()
                                             : std::min<size_t>(report.task_names.size(), options.max_tasks);
  for (size_t k = 0; k < tasks; ++k) {
    const std::string prefix = variant + "_task" + std::to_string(k);
    s.set_task(report.task_names[k]);
    timed_run();
    report.comparisons.push_back(compare("task" + std::to_string(k) + " actions", s.output("actions"),
                                         load(dir / (prefix + "_actions.npy"))));
    if (has_attention && fs::exists(dir / (prefix + "_spatial_attention.npy"))) {
      report.comparisons.push_back(compare("task" + std::to_string(k) + " spatial_attention",
                                           s.output("spatial_attention"),
                                           load(dir / (prefix + "_spatial_attention.npy"))));
      report.comparisons.back().required = options.attention_required;
    }
  }

  // An unseen embedding with task 0's statistics.
  if (fs::exists(dir / "unseen_embedding.npy")) {
    const NpyArray e = load(dir / "unseen_embedding.npy");
    check(e.dtype == DType::kFloat32, "parity: unseen_embedding.npy is not float32");
    s.set_task(report.task_names[0]);
    s.set_task_embedding(std::span(reinterpret_cast<const float*>(e.data.data()), e.data.size() / sizeof(float)));
    timed_run();
    report.comparisons.push_back(compare("unseen embedding actions", s.output("actions"),
                                         load(dir / (variant + "_unseen_actions.npy"))));
  }

  // Adapt-mode runs from the trained statistics on task 0, then a frozen run with the
  // adapted statistics, then reset: task 0 frozen again gives its trained actions.
  if (fs::exists(dir / "adapt_images.npy")) {
    const NpyArray adapt_images = load(dir / "adapt_images.npy");
    const NpyArray adapt_actions = load(dir / (variant + "_adapt_actions.npy"));
    check(!adapt_images.shape.empty() && adapt_images.shape[0] >= 1, "parity: adapt_images.npy has no runs");
    const auto steps = static_cast<size_t>(adapt_images.shape[0]);
    s.reset_dabn();
    s.set_task(report.task_names[0]);
    s.set_dabn_mode(DabnMode::kAdapt);
    for (size_t step = 0; step < steps; ++step) {
      feed(s.input("images"), adapt_images, step, steps);
      s.run();
      report.comparisons.push_back(compare("adapt run " + std::to_string(step) + " actions", s.output("actions"),
                                           adapt_actions, step, steps));
    }
    s.set_dabn_mode(DabnMode::kFreeze);
    feed(s.input("images"), images);
    s.run();
    report.comparisons.push_back(compare("after adapt actions", s.output("actions"),
                                         load(dir / (variant + "_after_adapt_actions.npy"))));
    s.reset_dabn();
    s.run();
    report.comparisons.push_back(compare("task0 actions after reset_dabn", s.output("actions"),
                                         load(dir / (variant + "_task0_actions.npy"))));
  }
  if (report.runs) report.run_seconds /= static_cast<double>(report.runs);
  return report;
}

}  // namespace omni::parity
