// omni-convert: ONNX model -> .omni model file (convert, optimize, write atomically).
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omni/graph/model_file.h"
#include "omni/onnx_import/convert.h"
#include "omni/onnx_import/optimize.h"
#include "omni/onnx_import/precision.h"

namespace {

constexpr const char* kHelp = R"(Usage: omni-convert IN.onnx -o OUT.omni [options]

Converts an ONNX model (default-domain opsets 1 to 17) into an OminiAdapt model file:
initializers become constants, graph inputs and outputs keep their names, every node is
brought to the opset-17 form of our IR, shapes are inferred and checked, the graph passes
run, and the file is written atomically (on any error no output file is left).

Options:
  -o, --output OUT.omni          the model file to write (required)
  --input-shape NAME=D0,D1,...   the static shape of graph input NAME, for inputs declared
                                 with dynamic dims (e.g. --input-shape images=1,3,224,224;
                                 "NAME=" is a scalar); repeat for several inputs
  --no-optimize                  write the converted graph without running the graph passes
  --precision fp32|bf16|int8|auto
                                 the arithmetic of the layers (Gemm, MatMul, Conv), stored per
                                 layer in the model file (a session runs it unless told a
                                 precision): fp32 (default); bf16 for every layer but the
                                 output heads; int8 for the Gemm and convolution layers with
                                 int8 kernels on this machine (AVX512-VNNI; convolutions of 64
                                 filters or more), their activations' scales from
                                 the calibration inputs (--calibrate is required), the other
                                 layers as bf16; auto for the layers with bf16 kernels on this
                                 machine that save most (multiply-adds) per accuracy lost, as
                                 many as keep every output within 1e-2 x max(1, max |float32
                                 output|) of float32 on the calibration inputs (a session per
                                 layer: minutes for a large model). Below fp32 the accuracy
                                 against float32 is printed.
                                 (fp16 is not available yet.)
  --calibrate NAME=FILE.npy      calibration values of graph input NAME: one input's shape, or
                                 N of them stacked [N, ...]; repeat for each input (the same N).
                                 Default: 4 inputs of standard normal values (seed 0)
  --calibrate DIR                a folder of NAME.npy files, one per graph input it calibrates:
                                 what `omni-robot replay --set replay.calibration=N` writes
                                 (DIR = its output folder's calibration/), the policy's inputs
                                 at N steps of recorded episodes, as the closed loop feeds them
  --report                       print the ONNX model's producer, opset and graph name, the
                                 op counts and constant bytes before and after the passes
                                 (beside the ONNX initializers' bytes), the passes that
                                 fired, and the metadata written
  -h, --help                     print this help and exit

Ops without a schema in our op set, legacy op versions, unsupported dtypes or attribute
kinds, dynamic input dims and external data outside the model's folder are refused with a
message naming them (every unsupported op type and its nodes, in one message).

Exit status: 0 on success, 1 if the model cannot be converted (the reason on stderr),
2 for a usage error.
)";

struct UsageError {
  std::string message;
};

struct Args {
  std::string input;
  std::string output;
  bool optimize = true;
  bool report = false;
  omni::onnx_import::PrecisionMode precision = omni::onnx_import::PrecisionMode::kFp32;
  std::map<std::string, std::string> calibrate;  // input name -> .npy
  std::string calibrate_dir;                     // or a folder of NAME.npy
  omni::onnx_import::ConvertOptions options;
};

omni::graph::Shape parse_dims(std::string_view text, const std::string& flag_value) {
  omni::graph::Shape shape;
  if (text.empty()) return shape;  // a scalar
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    const std::string_view part = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    int64_t dim = -1;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), dim);
    if (ec != std::errc() || end != part.data() + part.size() || part.empty() || dim < 0) {
      throw UsageError{"--input-shape " + flag_value + ": '" + std::string(part) + "' is not a dimension (a non-negative integer)"};
    }
    shape.push_back(dim);
    if (comma == std::string_view::npos) return shape;
    start = comma + 1;
  }
}

void add_input_shape(Args& args, const std::string& value) {
  const size_t eq = value.rfind('=');
  if (eq == std::string::npos || eq == 0) throw UsageError{"--input-shape wants NAME=D0,D1,..., got '" + value + "'"};
  const std::string name = value.substr(0, eq);
  if (args.options.input_shapes.count(name)) throw UsageError{"--input-shape " + name + " is given twice"};
  args.options.input_shapes[name] = parse_dims(std::string_view(value).substr(eq + 1), value);
}

void set_precision(Args& args, const std::string& value) {
  const auto mode = omni::onnx_import::parse_precision_mode(value);
  if (!mode) {
    throw UsageError{value == "fp16" ? "--precision fp16 is not available yet (fp32, bf16, int8 or auto)"
                                     : "--precision takes fp32, bf16, int8 or auto, got '" + value + "'"};
  }
  args.precision = *mode;
}

void add_calibration(Args& args, const std::string& value) {
  const size_t eq = value.find('=');
  if (eq == std::string::npos && !value.empty()) {
    if (!args.calibrate_dir.empty()) throw UsageError{"--calibrate takes one folder"};
    args.calibrate_dir = value;
    return;
  }
  if (eq == std::string::npos || eq == 0 || eq + 1 == value.size()) {
    throw UsageError{"--calibrate wants NAME=FILE.npy or a folder, got '" + value + "'"};
  }
  if (!args.calibrate.emplace(value.substr(0, eq), value.substr(eq + 1)).second) {
    throw UsageError{"--calibrate " + value.substr(0, eq) + " is given twice"};
  }
}

// Returns nullopt for --help.
std::optional<Args> parse_args(int argc, char** argv) {
  Args args;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const std::string& flag) -> std::string {
      if (i + 1 >= argc) throw UsageError{flag + " needs a value"};
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") {
      return std::nullopt;
    } else if (arg == "-o" || arg == "--output") {
      if (!args.output.empty()) throw UsageError{"the output is given twice"};
      args.output = value(arg);
    } else if (arg.starts_with("--output=")) {
      if (!args.output.empty()) throw UsageError{"the output is given twice"};
      args.output = arg.substr(9);
    } else if (arg == "--input-shape") {
      add_input_shape(args, value(arg));
    } else if (arg.starts_with("--input-shape=")) {
      add_input_shape(args, arg.substr(14));
    } else if (arg == "--precision") {
      set_precision(args, value(arg));
    } else if (arg.starts_with("--precision=")) {
      set_precision(args, arg.substr(12));
    } else if (arg == "--calibrate") {
      add_calibration(args, value(arg));
    } else if (arg.starts_with("--calibrate=")) {
      add_calibration(args, arg.substr(12));
    } else if (arg == "--no-optimize") {
      args.optimize = false;
    } else if (arg == "--report") {
      args.report = true;
    } else if (arg.size() > 1 && arg[0] == '-') {
      throw UsageError{"unknown option '" + arg + "'"};
    } else {
      positional.push_back(arg);
    }
  }
  if (positional.size() != 1) {
    throw UsageError{positional.empty() ? "no input ONNX file given" : "more than one input file given"};
  }
  args.input = positional[0];
  if (args.output.empty()) throw UsageError{"no output file given (-o OUT.omni)"};
  if (!args.calibrate.empty() && !args.calibrate_dir.empty()) {
    throw UsageError{"--calibrate takes a folder or NAME=FILE.npy pairs, not both"};
  }
  if ((!args.calibrate.empty() || !args.calibrate_dir.empty()) &&
      args.precision == omni::onnx_import::PrecisionMode::kFp32) {
    throw UsageError{"--calibrate is for a lower --precision (bf16, int8 or auto)"};
  }
  if (args.calibrate.empty() && args.calibrate_dir.empty() &&
      args.precision == omni::onnx_import::PrecisionMode::kInt8) {
    throw UsageError{
        "--precision int8 needs --calibrate (a folder or NAME=FILE.npy): the activations' int8 scales "
        "come from real inputs"};
  }
  return args;
}

std::string op_counts(const omni::graph::Graph& g) {
  std::map<std::string, int> counts;
  for (const auto& node : g.nodes) ++counts[node.op];
  std::string text = std::to_string(g.nodes.size()) + " nodes";
  for (size_t k = 0; const auto& [op, n] : counts) text += (k++ ? ", " : ": ") + op + " " + std::to_string(n);
  return text;
}

// "N constants, B bytes" of the graph's constant values.
std::string constant_bytes(const omni::graph::Graph& g) {
  size_t count = 0, bytes = 0;
  for (const auto& v : g.values) {
    if (!v.is_constant()) continue;
    ++count;
    bytes += v.constant->size();
  }
  return std::to_string(count) + " constants, " + std::to_string(bytes) + " bytes";
}

std::string meta_to_string(const omni::graph::MetaValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>) {
          return "\"" + v + "\"";
        } else if constexpr (std::is_same_v<T, int64_t> || std::is_same_v<T, double>) {
          return std::to_string(v);
        } else {
          std::string s = "[";
          for (size_t i = 0; i < v.size(); ++i) {
            if (i) s += ", ";
            if constexpr (std::is_same_v<T, std::vector<std::string>>) {
              s += "\"" + v[i] + "\"";
            } else {
              s += std::to_string(v[i]);
            }
          }
          return s + "]";
        }
      },
      value);
}

int convert(const Args& args) {
  const onnx::ModelProto model = omni::onnx_import::read_model(args.input);
  omni::onnx_import::ConvertOptions options = args.options;
  const std::filesystem::path parent = std::filesystem::path(args.input).parent_path();
  options.model_dir = parent.empty() ? "." : parent.string();
  omni::graph::Graph graph = omni::onnx_import::convert_model(model, options);

  const std::string before = op_counts(graph) + "; " + constant_bytes(graph);
  std::vector<std::string> fired;
  if (args.optimize) fired = omni::onnx_import::optimize(graph);
  std::string precision_report;
  if (args.precision != omni::onnx_import::PrecisionMode::kFp32) {
    const std::map<std::string, std::string> files =
        args.calibrate_dir.empty() ? args.calibrate
                                   : omni::onnx_import::calibration_files_in(graph, args.calibrate_dir);
    const auto samples = omni::onnx_import::calibration_samples(graph, files);
    const auto report = omni::onnx_import::choose_precision(
        graph, args.precision, samples, !files.empty(),
        [](const std::string& m) { std::fprintf(stderr, "omni-convert: precision: %s\n", m.c_str()); });
    precision_report = omni::onnx_import::describe(report, samples.size(), !files.empty());
  }
  omni::graph::write_model_file(graph, args.output);
  std::fputs(precision_report.c_str(), stdout);

  if (args.report) {
    int64_t opset = 0;
    for (const auto& import : model.opset_import()) {
      if (import.domain().empty() || import.domain() == "ai.onnx") opset = import.version();
    }
    std::printf("input:    %s (ONNX ir_version %lld, opset %lld, producer '%s' %s, graph '%s')\n", args.input.c_str(),
                static_cast<long long>(model.ir_version()), static_cast<long long>(opset), model.producer_name().c_str(),
                model.producer_version().c_str(), model.graph().name().c_str());
    std::printf("before:   %s\n", before.c_str());
    std::string passes;
    if (!args.optimize) {
      passes = "none ran (--no-optimize)";
    } else if (fired.empty()) {
      passes = "none fired";
    } else {
      for (const std::string& p : fired) passes += (passes.empty() ? "fired: " : ", ") + p;
    }
    std::printf("passes:   %s\n", passes.c_str());
    size_t initializer_bytes = 0;
    for (const onnx::TensorProto& t : model.graph().initializer()) {
      initializer_bytes += t.has_raw_data() ? t.raw_data().size() : 0;
    }
    std::printf("after:    %s; %s (the ONNX initializers' raw data: %zu bytes)\n", op_counts(graph).c_str(),
                constant_bytes(graph).c_str(), initializer_bytes);
    for (size_t k = 0; const auto& [key, value] : graph.metadata) {
      std::printf("%s%s = %s\n", k++ ? "          " : "metadata: ", key.c_str(), meta_to_string(value).c_str());
    }
    std::error_code ec;
    const auto size = std::filesystem::file_size(args.output, ec);
    std::printf("output:   %s (%llu bytes)\n", args.output.c_str(), static_cast<unsigned long long>(ec ? 0 : size));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<Args> args;
  try {
    args = parse_args(argc, argv);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "omni-convert: %s\nTry 'omni-convert --help'.\n", e.message.c_str());
    return 2;
  }
  if (!args) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  try {
    return convert(*args);
  } catch (const std::exception& e) {  // omni::Error, and std::bad_alloc for a model too large
    std::fprintf(stderr, "omni-convert: error: %s\n", e.what());
    return 1;
  }
}
