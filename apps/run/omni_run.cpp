// omni-run: runs a model file on given or random inputs, writes the outputs as .npy files and
// prints per-run latency and the arena size (as text, or as one JSON line with --json).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "omni/npy.h"
#include "omni/omni.h"

namespace {

constexpr const char* kUsage = R"(usage: omni-run MODEL.omni [options]

Runs a model, writes each output as DIR/NAME.npy and prints latency and memory.

options:
  --input NAME=FILE.npy  feed input NAME from a .npy file (repeatable)
  --random-inputs        fill every input not given by --input with random data:
                         float32 uniform in [-1, 1), integers 0, bool false
  --seed N               seed for --random-inputs (default 0)
  --output-dir DIR       write outputs to DIR/NAME.npy (DIR is created; characters of
                         NAME other than letters, digits, '.', '_' and '-' become '_')
  --runs N               timed runs after one warm-up run (default 10)
  --threads N            threads for run() (default 1)
  --reference            use the reference kernels only (the oracle; slow)
  --isa NAME             the best instruction set the kernels may use: avx512, avx2, neon or
                         reference (default: the CPU's best; OMNI_ISA caps it too)
  --precision fp32|bf16|int8
                         the arithmetic of Gemm, MatMul and the im2col/1x1 convolutions,
                         for every layer but the output heads (default: each layer's from
                         the model file, float32 unless omni-convert --precision lowered
                         it); bf16 rounds their operands to bfloat16 and sums in float32
                         (AVX512-BF16's vdpbf16ps where the CPU has it); int8 quantizes the
                         Gemm and im2col/1x1 convolution layers that carry a calibrated
                         input_scale (omni-convert --precision int8) and sums in int32
                         (AVX512-VNNI), the others float32; every other op (Winograd
                         convolutions and convolutions of fewer than 64 filters included)
                         stays float32
  --task NAME            run task NAME (one of the model metadata's task_names): sets
                         the task input (metadata task_input), which then needs no --input
  --dabn freeze|adapt    what the DABN layers do with their statistics: freeze (default)
                         uses the task's running statistics; adapt normalizes with each
                         run's batch statistics and updates the running ones, so every
                         run (warm-up included) adapts and the outputs are the last run's
  --steps                list each step with the kernel chosen for it
  --profile              after the timed runs, time each step over --runs more runs and
                         list the steps by median time (slowest first) with their share
  --json                 print the result as one JSON line instead of text: model, steps,
                         threads, runs, latency_ms {median, min, p99, warmup}, arena_bytes,
                         unshared_bytes, outputs [{name, dtype, shape, file}], task, dabn
  -h, --help             show this help
)";

struct Options {
  std::string model;
  std::vector<std::pair<std::string, std::string>> inputs;
  bool random_inputs = false;
  uint32_t seed = 0;
  std::string output_dir;
  int runs = 10;
  omni::SessionOptions session;
  bool list_steps = false;
  bool profile = false;
  bool json = false;
  std::string task;
  std::optional<omni::DabnMode> dabn;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "omni-run: %s\n(see omni-run --help)\n", message.c_str());
  std::exit(2);
}

long parse_int(const std::string& flag, const char* text, long lo, long hi) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text, &end, 10);
  if (errno || end == text || *end || v < lo || v > hi) {
    usage_error(flag + " takes an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + text + "'");
  }
  return v;
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--input") {
      const std::string v = next();
      const size_t eq = v.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == v.size()) usage_error("--input takes NAME=FILE.npy, got '" + v + "'");
      o.inputs.emplace_back(v.substr(0, eq), v.substr(eq + 1));
    } else if (a == "--random-inputs") {
      o.random_inputs = true;
    } else if (a == "--seed") {
      o.seed = static_cast<uint32_t>(parse_int(a, next(), 0, UINT32_MAX));
    } else if (a == "--output-dir") {
      o.output_dir = next();
    } else if (a == "--runs") {
      o.runs = static_cast<int>(parse_int(a, next(), 1, 1'000'000));
    } else if (a == "--threads") {
      o.session.threads = static_cast<int>(parse_int(a, next(), 1, 256));
    } else if (a == "--reference") {
      o.session.kernels = omni::KernelChoice::kReference;
    } else if (a == "--isa") {
      const std::string v = next();
      const std::optional<omni::kernels::Isa> isa = omni::kernels::parse_isa(v);
      if (!isa) usage_error("--isa takes avx512, avx2, neon or reference, got '" + v + "'");
      o.session.max_isa = *isa;
    } else if (a == "--precision") {
      const std::string v = next();
      const std::optional<omni::kernels::Precision> precision = omni::kernels::parse_precision(v);
      if (!precision) usage_error("--precision takes fp32, bf16 or int8, got '" + v + "'");
      o.session.precision = *precision;
    } else if (a == "--task") {
      o.task = next();
    } else if (a == "--dabn") {
      const std::string v = next();
      if (v != "freeze" && v != "adapt") usage_error("--dabn takes freeze or adapt, got '" + v + "'");
      o.dabn = v == "adapt" ? omni::DabnMode::kAdapt : omni::DabnMode::kFreeze;
    } else if (a == "--steps") {
      o.list_steps = true;
    } else if (a == "--profile") {
      o.profile = true;
    } else if (a == "--json") {
      o.json = true;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (o.model.empty()) {
      o.model = a;
    } else {
      usage_error("more than one model given ('" + o.model + "', '" + a + "')");
    }
  }
  if (o.model.empty()) usage_error("no model file given");
  if (o.json && (o.list_steps || o.profile)) usage_error("--json prints one result line: it does not combine with --steps or --profile");
  return o;
}

std::string shape_text(std::span<const int64_t> shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

void fill_random(const omni::TensorView& t, std::mt19937& rng) {
  if (t.dtype() == omni::DType::kFloat32) {
    std::uniform_real_distribution<float> dist(-1.0f, 1.0f);
    for (float& x : t.values<float>()) x = dist(rng);
  } else {
    std::memset(t.data(), 0, t.bytes());
  }
}

void feed(const omni::TensorView& t, const std::string& path) {
  const omni::NpyArray a = omni::read_npy(path);
  const std::vector<int64_t> want(t.shape().begin(), t.shape().end());
  omni::check(a.dtype == t.dtype() && a.shape == want,
              "input '" + std::string(t.name()) + "' is " + std::string(omni::dtype_name(t.dtype())) + shape_text(want) +
                  ", but '" + path + "' holds " + std::string(omni::dtype_name(a.dtype)) + shape_text(a.shape));
  std::memcpy(t.data(), a.data.data(), a.data.size());
}

std::string file_name_for(std::string_view name) {
  std::string s(name);
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  }
  if (s.empty() || s == "." || s == "..") s = "_" + s;
  return s;
}

// Times every step over `runs` runs; lists the steps by median time, slowest first.
void print_profile(omni::Session& session, int runs) {
  const std::vector<omni::StepInfo> steps = session.steps();
  std::vector<std::vector<double>> seconds(steps.size(), std::vector<double>(runs));
  std::vector<double> one_run(steps.size());
  for (int r = 0; r < runs; ++r) {
    session.run_timed(one_run);
    for (size_t k = 0; k < steps.size(); ++k) seconds[k][r] = one_run[k];
  }
  std::vector<double> median(steps.size());
  for (size_t k = 0; k < steps.size(); ++k) {
    std::sort(seconds[k].begin(), seconds[k].end());
    median[k] = seconds[k][seconds[k].size() / 2];
  }
  std::vector<size_t> order(steps.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return median[a] > median[b]; });
  double total = 0;
  for (double m : median) total += m;
  std::printf("profile over %d runs (median per step; sum of medians %.3f ms):\n", runs, total * 1e3);
  std::printf("  %9s %6s  %-40s %s\n", "ms", "share", "step", "kernel");
  for (size_t k : order) {
    std::printf("  %9.3f %5.1f%%  %-40s %s\n", median[k] * 1e3, total > 0 ? 100 * median[k] / total : 0.0,
                steps[k].node.c_str(), steps[k].kernel.c_str());
  }
}

int run(const Options& o) {
  omni::Session session = omni::Session::load(o.model, o.session);

  std::map<std::string, std::string> given(o.inputs.begin(), o.inputs.end());
  std::string task_input;  // the input --task writes
  if (!o.task.empty()) {
    const auto& meta = session.metadata();
    const auto it = meta.find("task_input");
    const auto* name = it == meta.end() ? nullptr : std::get_if<std::string>(&it->second);
    task_input = name && !name->empty() ? *name : "task";
    if (given.count(task_input)) throw omni::Error("--task and --input " + task_input + "=... both set the task: give one");
  }
  std::mt19937 rng(o.seed);
  std::vector<std::string> missing;
  for (size_t i = 0; i < session.num_inputs(); ++i) {
    const omni::TensorView t = session.input(i);
    auto it = given.find(std::string(t.name()));
    if (t.name() == task_input) {
      continue;  // set_task below
    } else if (it != given.end()) {
      feed(t, it->second);
      given.erase(it);
    } else if (o.random_inputs) {
      fill_random(t, rng);
    } else {
      missing.push_back(std::string(t.name()) + " " + std::string(omni::dtype_name(t.dtype())) + shape_text(t.shape()));
    }
  }
  if (!given.empty()) session.input(given.begin()->first);  // throws, naming the model's inputs
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += "\n  " + m;
    throw omni::Error("no data for these inputs (give --input NAME=FILE.npy or --random-inputs):" + list);
  }
  if (!o.task.empty()) session.set_task(o.task);
  if (o.dabn) session.set_dabn_mode(*o.dabn);

  if (o.list_steps) {
    for (const omni::StepInfo& s : session.steps()) std::printf("  %-40s %s\n", s.node.c_str(), s.kernel.c_str());
  }

  using clock = std::chrono::steady_clock;
  auto ms_since = [](clock::time_point t0) { return std::chrono::duration<double, std::milli>(clock::now() - t0).count(); };
  auto t0 = clock::now();
  session.run();
  const double warmup_ms = ms_since(t0);
  std::vector<double> times;
  for (int r = 0; r < o.runs; ++r) {
    t0 = clock::now();
    session.run();
    times.push_back(ms_since(t0));
  }
  std::sort(times.begin(), times.end());
  auto quantile = [&](double q) { return times[std::min(times.size() - 1, static_cast<size_t>(q * (times.size() - 1) + 0.5))]; };

  const bool dabn_adapt = session.dabn_mode() == omni::DabnMode::kAdapt;
  // The precision asked for, or without --precision the model's: float32, or the layers its
  // converter lowered (counted by the kernels that run them).
  const std::vector<omni::StepInfo> steps = session.steps();
  auto steps_with = [&](std::string_view dtype) {
    return std::count_if(steps.begin(), steps.end(),
                         [&](const omni::StepInfo& s) { return s.kernel.find(dtype) != std::string::npos; });
  };
  const auto bf16_steps = steps_with("bf16"), int8_steps = steps_with("qs8");
  const std::string precision = o.session.precision ? std::string(omni::kernels::precision_name(*o.session.precision))
                                : bf16_steps + int8_steps == 0 ? "fp32"
                                                               : "mixed";
  nlohmann::json outputs = nlohmann::json::array();
  if (!o.json) {
    const std::string described = precision == "mixed"
                                      ? "as converted: " + std::to_string(bf16_steps) + " steps bf16" +
                                            (int8_steps ? ", " + std::to_string(int8_steps) + " int8" : "")
                                      : precision;
    std::printf("model: %s  (%zu steps, %d thread%s, %s)\n", o.model.c_str(), steps.size(), o.session.threads,
                o.session.threads == 1 ? "" : "s", described.c_str());
    if (!o.task.empty() || o.dabn) {
      std::printf("task: %s  dabn: %s\n", o.task.empty() ? "(from the inputs)" : o.task.c_str(), dabn_adapt ? "adapt" : "freeze");
    }
  }
  for (size_t i = 0; i < session.num_outputs(); ++i) {
    const omni::TensorView t = session.output(i);
    std::string path;
    if (!o.output_dir.empty()) {
      std::filesystem::create_directories(o.output_dir);
      path = (std::filesystem::path(o.output_dir) / (file_name_for(t.name()) + ".npy")).string();
      omni::write_npy(path, t.dtype(), std::vector<int64_t>(t.shape().begin(), t.shape().end()), t.data());
    }
    if (o.json) {
      outputs.push_back({{"name", std::string(t.name())},
                         {"dtype", std::string(omni::dtype_name(t.dtype()))},
                         {"shape", std::vector<int64_t>(t.shape().begin(), t.shape().end())},
                         {"file", path.empty() ? nlohmann::json() : nlohmann::json(path)}});
      continue;
    }
    std::printf("output %s: %s%s", std::string(t.name()).c_str(), std::string(omni::dtype_name(t.dtype())).c_str(),
                shape_text(t.shape()).c_str());
    if (t.dtype() == omni::DType::kFloat32 && t.numel()) {
      const auto v = t.values<const float>();
      std::printf("  first values:");
      for (size_t k = 0; k < std::min<size_t>(6, v.size()); ++k) std::printf(" %.6g", v[k]);
    }
    std::printf("\n");
    if (!path.empty()) std::printf("  wrote %s\n", path.c_str());
  }
  if (o.json) {
    const nlohmann::json result = {
        {"model", o.model},
        {"steps", session.steps().size()},
        {"threads", o.session.threads},
        {"precision", precision},
        {"bf16_steps", bf16_steps},
        {"runs", o.runs},
        {"latency_ms", {{"median", quantile(0.5)}, {"min", times.front()}, {"p99", quantile(0.99)}, {"warmup", warmup_ms}}},
        {"arena_bytes", session.arena_bytes()},
        {"unshared_bytes", session.unshared_bytes()},
        {"outputs", outputs},
        {"task", o.task.empty() ? nlohmann::json() : nlohmann::json(o.task)},
        {"dabn", dabn_adapt ? "adapt" : "freeze"}};
    std::printf("%s\n", result.dump().c_str());
    return 0;
  }
  std::printf("latency over %d runs: median %.3f ms, min %.3f ms, p99 %.3f ms (warm-up run %.3f ms)\n", o.runs,
              quantile(0.5), times.front(), quantile(0.99), warmup_ms);
  std::printf("arena: %zu bytes (%zu bytes if no buffer were reused)\n", session.arena_bytes(), session.unshared_bytes());
  if (o.profile) print_profile(session, o.runs);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omni-run: error: %s\n", e.what());
    return 1;
  }
}
