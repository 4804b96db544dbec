#include "omni/onnx_import/precision.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <span>

#include "omni/error.h"
#include "omni/graph/output_heads.h"
#include "omni/kernels/half.h"
#include "omni/kernels/precision.h"
#include "omni/kernels/quantize.h"
#include "omni/npy.h"
#include "omni/omni.h"

namespace omni::onnx_import {

std::optional<PrecisionMode> parse_precision_mode(std::string_view name) {
  if (name == "fp32") return PrecisionMode::kFp32;
  if (name == "bf16") return PrecisionMode::kBf16;
  if (name == "int8") return PrecisionMode::kInt8;
  if (name == "auto") return PrecisionMode::kAuto;
  return std::nullopt;
}

namespace {

std::string_view mode_name(PrecisionMode mode) {
  switch (mode) {
    case PrecisionMode::kBf16:
      return "bf16";
    case PrecisionMode::kInt8:
      return "int8";
    case PrecisionMode::kAuto:
      return "auto";
    default:
      return "fp32";
  }
}

std::string shape_text(std::span<const int64_t> shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

// Every graph output of one run, as float64 (non-float outputs are not compared).
using Outputs = std::vector<std::vector<double>>;

struct Runner {
  graph::Graph graph;  // a copy whose node precisions the choice sets
  const std::vector<CalibrationSample>& samples;

  // What a session of the graph at one precision computed and how long it took.
  struct Result {
    std::vector<Outputs> outputs;  // per sample
    double median_ms = 0.0;        // of whole runs
  };

  // Per node, the kernel a session at `precision` chooses for it (nothing is run).
  std::vector<std::string> kernels(kernels::Precision precision) const {
    SessionOptions options;
    options.precision = precision;
    std::vector<std::string> out(graph.nodes.size());
    for (const StepInfo& step : Session::from_graph(graph, options).steps()) out[step.node_index] = step.kernel;
    return out;
  }

  // Sets the nodes in `bf16` to bfloat16, those in `int8` to int8 and every other to float32.
  void set_precisions(std::span<const size_t> bf16, std::span<const size_t> int8 = {}) {
    for (graph::Node& node : graph.nodes) node.precision = DType::kFloat32;
    for (size_t i : bf16) graph.nodes[i].precision = DType::kBFloat16;
    for (size_t i : int8) graph.nodes[i].precision = DType::kInt8;
  }

  // The largest |element| of each value over the samples, run at float32 (a copy of the graph
  // with the values as extra outputs).
  std::vector<float> max_abs(std::span<const graph::ValueId> values) const {
    graph::Graph probed = graph;
    const size_t first = probed.outputs.size();
    probed.outputs.insert(probed.outputs.end(), values.begin(), values.end());
    SessionOptions options;
    options.precision = kernels::Precision::kFloat32;
    Session session = Session::from_graph(probed, options);
    std::vector<float> out(values.size(), 0.0f);
    for (const CalibrationSample& sample : samples) {
      for (const auto& [name, bytes] : sample) std::memcpy(session.input(name).data(), bytes.data(), bytes.size());
      session.run();
      for (size_t v = 0; v < values.size(); ++v) {
        for (float x : session.output(first + v).values<const float>()) out[v] = std::max(out[v], std::fabs(x));
      }
    }
    return out;
  }

  // Runs the samples through a session of the graph at `precision` (unset: the nodes' own),
  // one thread; `timed`: at least kTimedRuns runs (the samples in turn).
  Result run(std::optional<kernels::Precision> precision, bool timed = false) const {
    constexpr size_t kTimedRuns = 3;
    SessionOptions options;
    options.precision = precision;
    Session session = Session::from_graph(graph, options);
    Result result;
    std::vector<double> totals;
    for (size_t r = 0; r < std::max(timed ? kTimedRuns : 1, samples.size()); ++r) {
      const CalibrationSample& sample = samples[r % samples.size()];
      for (const auto& [name, bytes] : sample) std::memcpy(session.input(name).data(), bytes.data(), bytes.size());
      const auto start = std::chrono::steady_clock::now();
      session.run();
      totals.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      if (r >= samples.size()) continue;
      Outputs outputs;
      for (size_t i = 0; i < session.num_outputs(); ++i) {
        const TensorView t = session.output(i);
        std::vector<double> values;
        if (t.dtype() == DType::kFloat32) {
          for (float v : t.values<const float>()) values.push_back(v);
        }
        outputs.push_back(std::move(values));
      }
      result.outputs.push_back(std::move(outputs));
    }
    std::sort(totals.begin(), totals.end());
    result.median_ms = totals[totals.size() / 2];
    return result;
  }
};

std::vector<OutputError> compare(const graph::Graph& graph, const std::vector<Outputs>& want,
                                 const std::vector<Outputs>& got) {
  std::vector<OutputError> errors;
  for (size_t i = 0; i < graph.outputs.size(); ++i) {
    OutputError e{.name = graph.value(graph.outputs[i]).name};
    double largest = 0.0, sum = 0.0;
    size_t count = 0;
    for (size_t s = 0; s < want.size(); ++s) {
      for (size_t j = 0; j < want[s][i].size(); ++j) {
        const double d = std::fabs(want[s][i][j] - got[s][i][j]);
        e.max_abs_error = std::max(e.max_abs_error, std::isnan(d) ? INFINITY : d);
        sum += d;
        ++count;
        largest = std::max(largest, std::fabs(want[s][i][j]));
      }
    }
    if (count == 0) continue;  // not a float output
    e.mean_abs_error = sum / static_cast<double>(count);
    e.bound = 1e-2 * std::max(1.0, largest);
    errors.push_back(e);
  }
  return errors;
}

// The multiply-adds of a layer: its output's elements times the length of each one's sum.
double multiply_adds(const graph::Graph& graph, const graph::Node& node) {
  const graph::Shape& a = graph.value(node.inputs[0]).shape;
  const graph::Shape& w = graph.value(node.inputs[1]).shape;
  double sum_length = 1.0;
  if (node.op == "Gemm") {
    sum_length = static_cast<double>(node.attr_int("transA", 0) ? a.front() : a.back());
  } else if (node.op == "MatMul") {
    sum_length = static_cast<double>(a.back());
  } else if (node.op == "Conv" || node.op == "FusedConv") {
    for (size_t d = 1; d < w.size(); ++d) sum_length *= static_cast<double>(w[d]);  // C / group x kernel
  } else {
    return 0.0;  // LSTM, GRU: no bf16 kernels
  }
  return static_cast<double>(graph::numel(graph.value(node.outputs[0]).shape)) * sum_length;
}

bool within(const std::vector<OutputError>& errors) {
  return std::all_of(errors.begin(), errors.end(), [](const OutputError& e) { return e.max_abs_error <= e.bound; });
}

}  // namespace

bool PrecisionReport::within_bound() const { return within(outputs); }

std::vector<CalibrationSample> calibration_samples(const graph::Graph& graph,
                                                   const std::map<std::string, std::string>& files,
                                                   int random_samples) {
  auto find_input = [&](const std::string& name) -> const graph::Value& {
    std::string known;
    for (graph::ValueId id : graph.inputs) {
      if (graph.value(id).name == name) return graph.value(id);
      known += (known.empty() ? "" : ", ") + graph.value(id).name;
    }
    throw Error("--calibrate " + name + ": the model has no input '" + name + "' (its inputs: " + known + ")");
  };
  std::vector<CalibrationSample> samples;
  if (files.empty()) {
    std::mt19937 rng(0);
    std::normal_distribution<float> normal;
    samples.resize(static_cast<size_t>(random_samples));
    for (CalibrationSample& sample : samples) {
      for (graph::ValueId id : graph.inputs) {
        const graph::Value& v = graph.value(id);
        if (v.dtype != DType::kFloat32) continue;
        std::vector<float> values(static_cast<size_t>(graph::numel(v.shape)));
        for (float& x : values) x = normal(rng);
        auto& bytes = sample[v.name];
        bytes.resize(values.size() * sizeof(float));
        std::memcpy(bytes.data(), values.data(), bytes.size());
      }
    }
    return samples;
  }
  std::optional<size_t> count;
  for (const auto& [name, path] : files) {
    const graph::Value& v = find_input(name);
    const NpyArray array = read_npy(path);
    const std::string where = "--calibrate " + name + "=" + path;
    check(array.dtype == v.dtype, where + ": " + std::string(dtype_name(array.dtype)) + " values for a " +
                                      std::string(dtype_name(v.dtype)) + " input");
    const bool one = array.shape == v.shape;
    const bool stacked = array.shape.size() == v.shape.size() + 1 &&
                         std::equal(v.shape.begin(), v.shape.end(), array.shape.begin() + 1) && array.shape[0] > 0;
    check(one || stacked, where + ": shape " + shape_text(array.shape) + " is neither the input's " +
                              shape_text(v.shape) + " nor N of them [N, ...]");
    const size_t n = one ? 1 : static_cast<size_t>(array.shape[0]);
    check(!count || *count == n, where + ": " + std::to_string(n) + " samples, but another input has " +
                                     std::to_string(count.value_or(0)));
    count = n;
    samples.resize(n);
    const size_t bytes = array.data.size() / n;
    for (size_t s = 0; s < n; ++s) {
      samples[s][name].assign(array.data.begin() + static_cast<std::ptrdiff_t>(s * bytes),
                              array.data.begin() + static_cast<std::ptrdiff_t>((s + 1) * bytes));
    }
  }
  return samples;
}

std::map<std::string, std::string> calibration_files_in(const graph::Graph& graph, const std::string& dir) {
  std::error_code ec;
  check(std::filesystem::is_directory(dir, ec), "--calibrate " + dir + ": no such folder");
  std::map<std::string, std::string> files;
  std::string names;
  for (graph::ValueId id : graph.inputs) {
    const std::string& name = graph.value(id).name;
    const std::filesystem::path path = std::filesystem::path(dir) / (name + ".npy");
    if (std::filesystem::is_regular_file(path, ec)) files[name] = path.string();
    names += (names.empty() ? "" : ", ") + name + ".npy";
  }
  check(!files.empty(), "--calibrate " + dir + ": the folder holds none of the model's inputs (" + names + ")");
  return files;
}

namespace {

// Rounds to bfloat16, and stores as bfloat16 (graph::TensorData::stored_as_bf16), each float32
// constant that only layers running a bf16 kernel read, and only in operands those
// kernels round (kernels::bf16_kernels_round_input): the kernels compute exactly what they did.
template <typename RunsBf16>
void store_bf16_weights(graph::Graph& graph, RunsBf16 runs_bf16, PrecisionReport& report) {
  std::vector<int> uses(graph.values.size(), 0);
  std::vector<bool> other_use(graph.values.size(), false);
  for (graph::ValueId id : graph.outputs) other_use[static_cast<size_t>(id)] = true;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const graph::Node& node = graph.nodes[i];
    for (size_t input = 0; input < node.inputs.size(); ++input) {
      if (!node.has_input(input)) continue;
      const auto id = static_cast<size_t>(node.inputs[input]);
      ++uses[id];
      if (!runs_bf16(i) || !kernels::bf16_kernels_round_input(node.op, input)) other_use[id] = true;
    }
  }
  for (size_t id = 0; id < graph.values.size(); ++id) {
    graph::Value& v = graph.values[id];
    if (!v.is_constant() || v.dtype != DType::kFloat32 || v.constant->stored_as_bf16() || uses[id] == 0 ||
        other_use[id]) {
      continue;
    }
    const size_t count = v.constant->size() / sizeof(float);
    const float* values = v.constant->as<float>();
    std::vector<uint16_t> halves(count);
    for (size_t k = 0; k < count; ++k) halves[k] = kernels::BFloat16::from_float(values[k]).bits;
    v.constant = graph::TensorData::bf16_copy_of(halves);
    ++report.bf16_weights;
    report.bf16_weight_bytes_saved += count * sizeof(uint16_t);
  }
}

// Of the Gemm and convolution layers among `candidates`, those with an int8 kernel here, each
// given its input's calibrated scale (the largest |input 0| over the samples at float32, over
// 127: the node attribute input_scale). The others are counted in report.no_int8_kernel.
template <typename Say>
std::vector<size_t> int8_layers(Runner& runner, std::span<const size_t> candidates, PrecisionReport& report,
                                const Say& say) {
  std::vector<size_t> layers;
  std::vector<graph::ValueId> inputs;
  for (size_t i : candidates) {
    const std::string& op = runner.graph.nodes[i].op;
    if (op != "Gemm" && op != "Conv" && op != "FusedConv") continue;
    layers.push_back(i);
    inputs.push_back(runner.graph.nodes[i].inputs[0]);
  }
  say("calibrating the inputs of " + std::to_string(layers.size()) + " Gemm and convolution layers for int8");
  const std::vector<float> max_abs = runner.max_abs(inputs);
  for (size_t l = 0; l < layers.size(); ++l) {
    runner.graph.nodes[layers[l]].attrs["input_scale"] = kernels::int8_scale(max_abs[l]);
  }
  const std::vector<std::string> kernels = runner.kernels(kernels::Precision::kInt8);
  std::vector<size_t> int8;
  for (size_t i : layers) {
    if (kernels[i].find("qs8") != std::string::npos) {
      int8.push_back(i);
    } else {
      runner.graph.nodes[i].attrs.erase("input_scale");
      ++report.no_int8_kernel;
    }
  }
  return int8;
}

// auto: reorders [begin, end) by worth, the multiply-adds (what a lower precision saves) per
// share of the bound that the layer alone in it costs (`alone(i)`: its errors), most first, and
// returns the length of the longest prefix whose errors (`prefix(n)`) stay within the bound
// (bisection: the empty prefix passes, as no layer always does). Shares are measured (one
// session per layer) and deterministic: outputs are bitwise reproducible, so a conversion does
// not depend on the machine's timing.
template <typename Alone, typename Prefix, typename Say>
size_t longest_prefix_within(const graph::Graph& graph, std::vector<size_t>::iterator begin,
                             std::vector<size_t>::iterator end, std::string_view precision, const Alone& alone,
                             const Prefix& prefix, const Say& say) {
  const size_t count = static_cast<size_t>(end - begin);
  std::vector<double> worth(graph.nodes.size(), 0.0);
  for (size_t c = 0; c < count; ++c) {
    const size_t i = begin[static_cast<std::ptrdiff_t>(c)];
    say("the accuracy of layer " + std::to_string(c + 1) + " of " + std::to_string(count) + " in " +
        std::string(precision) + " (" + graph.nodes[i].label() + ")");
    double share = 0.0;
    for (const OutputError& e : alone(i)) share = std::max(share, e.max_abs_error / e.bound);
    worth[i] = multiply_adds(graph, graph.nodes[i]) / std::max(share, 1e-9);
  }
  std::stable_sort(begin, end, [&](size_t a, size_t b) { return worth[a] > worth[b]; });
  size_t lo = 0, hi = count;
  say("trying all " + std::to_string(count) + " layers in " + std::string(precision));
  if (within(prefix(count))) return count;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    say("trying the first " + std::to_string(mid) + " in " + std::string(precision));
    (within(prefix(mid)) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

PrecisionReport choose_precision(graph::Graph& graph, PrecisionMode mode, const std::vector<CalibrationSample>& samples,
                                 bool with_int8, void (*progress)(const std::string& message)) {
  check(!samples.empty(), "choosing a precision needs at least one calibration input");
  auto say = [&](const std::string& message) {
    if (progress) progress(message);
  };
  PrecisionReport report{.mode = mode};
  const std::vector<bool> heads = graph::output_heads(graph);
  std::vector<size_t> candidates;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    graph.nodes[i].precision = DType::kFloat32;
    if (!graph::is_layer(graph.nodes[i].op)) continue;
    ++report.layers;
    if (heads[i]) {
      ++report.heads;
    } else {
      candidates.push_back(i);
    }
  }
  Runner runner{graph, samples};
  say("running " + std::to_string(samples.size()) + " calibration inputs at float32");
  const Runner::Result fp32 = runner.run(kernels::Precision::kFloat32, true);
  const std::vector<Outputs>& reference = fp32.outputs;
  report.fp32_ms = fp32.median_ms;

  // The errors against float32 with these nodes in bf16, those in int8, the others float32.
  auto errors_of = [&](std::span<const size_t> bf16, std::span<const size_t> int8 = {}) {
    runner.set_precisions(bf16, int8);
    return compare(graph, reference, runner.run(std::nullopt).outputs);
  };
  auto first = [&](size_t count) { return std::span<const size_t>(candidates.data(), count); };

  size_t chosen = 0;
  // The kernels a bf16 session picks (fp32 mode needs none: every layer stays float32).
  std::vector<std::string> bf16_kernels(graph.nodes.size());
  if (mode != PrecisionMode::kFp32) {
    say("finding the layers with bf16 kernels here");
    bf16_kernels = runner.kernels(kernels::Precision::kBf16);
  }
  auto has_bf16_kernel = [&](size_t i) { return bf16_kernels[i].find("bf16") != std::string::npos; };
  if (mode == PrecisionMode::kBf16) {
    chosen = candidates.size();
    report.no_kernel = static_cast<int>(std::count_if(candidates.begin(), candidates.end(),
                                                      [&](size_t i) { return !has_bf16_kernel(i); }));
  } else if (mode == PrecisionMode::kAuto) {
    const auto with_kernel_end = std::stable_partition(candidates.begin(), candidates.end(), has_bf16_kernel);
    const size_t with_kernel = static_cast<size_t>(with_kernel_end - candidates.begin());
    report.no_kernel = static_cast<int>(candidates.size() - with_kernel);
    chosen = longest_prefix_within(
        graph, candidates.begin(), with_kernel_end, "bf16",
        [&](size_t i) { return errors_of(std::span<const size_t>(&i, 1)); },
        [&](size_t n) { return errors_of(first(n)); }, say);
    report.over_bound = static_cast<int>(with_kernel - chosen);
  }
  std::vector<size_t> bf16(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(chosen));
  std::vector<size_t> int8;
  auto leave_bf16 = [&](std::span<const size_t> in_int8) {
    std::erase_if(bf16, [&](size_t i) { return std::find(in_int8.begin(), in_int8.end(), i) != in_int8.end(); });
  };
  if (mode == PrecisionMode::kInt8) {
    int8 = int8_layers(runner, candidates, report, say);
    bf16 = candidates;  // the others as bf16 mode
    leave_bf16(int8);
    report.no_kernel =
        static_cast<int>(std::count_if(bf16.begin(), bf16.end(), [&](size_t i) { return !has_bf16_kernel(i); }));
  } else if (mode == PrecisionMode::kAuto && with_int8) {
    // Then int8 over the bf16 choice: the layers with int8 kernels by worth, the longest
    // prefix within the bound.
    std::vector<size_t> able = int8_layers(runner, candidates, report, say);
    const size_t count = longest_prefix_within(
        graph, able.begin(), able.end(), "int8",
        [&](size_t i) { return errors_of({}, std::span<const size_t>(&i, 1)); },
        [&](size_t n) { return errors_of(bf16, std::span<const size_t>(able.data(), n)); }, say);
    for (size_t c = count; c < able.size(); ++c) runner.graph.nodes[able[c]].attrs.erase("input_scale");
    int8.assign(able.begin(), able.begin() + static_cast<std::ptrdiff_t>(count));
    leave_bf16(int8);
  }
  runner.set_precisions(bf16, int8);
  report.bf16_layers = static_cast<int>(bf16.size());
  report.int8_layers = static_cast<int>(int8.size());
  if (bf16.empty() && int8.empty()) {
    report.outputs = compare(graph, reference, reference);
    report.chosen_ms = report.fp32_ms;
  } else {
    say("measuring the choice");
    const Runner::Result result = runner.run(std::nullopt, true);
    report.outputs = compare(graph, reference, result.outputs);
    report.chosen_ms = result.median_ms;
  }
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    graph.nodes[i].precision = runner.graph.nodes[i].precision;
    graph.nodes[i].attrs = runner.graph.nodes[i].attrs;  // input_scale
  }
  store_bf16_weights(
      graph, [&](size_t i) { return graph.nodes[i].precision == DType::kBFloat16 && has_bf16_kernel(i); }, report);
  return report;
}

std::string describe(const PrecisionReport& r, size_t samples, bool calibrated) {
  char line[512];
  std::string out = "precision: " + std::string(mode_name(r.mode)) + ": " +
                    (r.mode == PrecisionMode::kInt8
                         ? std::to_string(r.int8_layers) + " of " + std::to_string(r.layers) + " layers in int8, " +
                               std::to_string(r.bf16_layers) + " in bf16"
                         : std::to_string(r.bf16_layers) + " of " + std::to_string(r.layers) + " layers in bf16" +
                               (r.int8_layers > 0 ? ", " + std::to_string(r.int8_layers) + " in int8" : "")) +
                    " (float32: " + std::to_string(r.heads) + " output head" + (r.heads == 1 ? "" : "s");
  if (r.mode == PrecisionMode::kAuto) {
    out += ", " + std::to_string(r.no_kernel) + " without a bf16 kernel here, " + std::to_string(r.over_bound) +
           " to stay within the accuracy bound";
  }
  out += ")";
  if (r.mode != PrecisionMode::kAuto && r.no_kernel > 0) {
    out += "; " + std::to_string(r.no_kernel) + (r.mode == PrecisionMode::kBf16 ? " of them" : " of the bf16 ones") +
           " run float32 here, having no bf16 kernel";
  }
  if (r.no_int8_kernel > 0) {
    out += "; " + std::to_string(r.no_int8_kernel) + " Gemm or convolution layers have no int8 kernel here";
  }
  out += "\n";
  if (r.bf16_weights > 0) {
    std::snprintf(line, sizeof(line),
                  "           %d weight%s stored as bfloat16 (read only by bf16 kernels): %.1f MB less\n",
                  r.bf16_weights, r.bf16_weights == 1 ? "" : "s", static_cast<double>(r.bf16_weight_bytes_saved) / 1e6);
    out += line;
  }
  std::snprintf(line, sizeof(line), "           on %zu %s: 1 thread %.3g ms at float32, %.3g ms as chosen (median runs)\n",
                samples, calibrated ? "calibration inputs (--calibrate)" : "random inputs (standard normal, seed 0)",
                r.fp32_ms, r.chosen_ms);
  out += line;
  for (const OutputError& e : r.outputs) {
    std::snprintf(line, sizeof(line),
                  "           output %s: max |error| %.4g, mean %.3g against float32 (bound %.4g: %s)\n", e.name.c_str(),
                  e.max_abs_error, e.mean_abs_error, e.bound, e.max_abs_error <= e.bound ? "within" : "OVER");
    out += line;
  }
  return out;
}

}  // namespace omni::onnx_import
