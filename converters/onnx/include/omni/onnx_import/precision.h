// omni-convert --precision: which layers of a converted graph compute below float32, stored
// per node in the model file (graph::Node::precision), and how accurate that choice is.
//
//   fp32  every node float32 (the default).
//   bf16  every layer with bf16 kernels (Gemm, MatMul, Conv, FusedConv) in bf16 but the output
//         heads (omni/graph/output_heads.h).
//   int8  the Gemm and convolution layers with int8 kernels on this machine in int8, their
//         activations' scales calibrated on the calibration inputs (kernels/quantize.h), every
//         other layer as bf16 does, the output heads float32. Needs real calibration inputs.
//   auto  of those layers, the ones that save most for the accuracy they cost, as many as keep
//         every output within the accuracy bound on the calibration inputs: the layers with a
//         bf16 kernel on this machine, ordered by their multiply-adds (what bf16 halves) per
//         share of the bound that the layer alone in bf16 costs (measured: one session per
//         layer; deterministic, not timed), then the longest prefix of that order whose
//         outputs stay within the bound, found by bisection and measured, so the bound holds
//         for the layers chosen on those inputs. With real calibration inputs (--calibrate),
//         then the same for int8 over that choice: the layers with int8 kernels here, by
//         their worth in int8, the longest prefix that keeps the outputs within the bound.
//
// The accuracy bound (issue 14): every output element within 1e-2 x max(1, max |float32
// output|) of the float32 session's, the maximum over every calibration input. Errors are
// measured by running the graph through the runtime, at float32 and as chosen, on the same
// inputs.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::onnx_import {

enum class PrecisionMode { kFp32, kBf16, kInt8, kAuto };

// "fp32", "bf16", "int8", "auto"; nullopt for anything else.
std::optional<PrecisionMode> parse_precision_mode(std::string_view name);

// One input of the graph per calibration sample: the raw bytes of each named graph input
// (its dtype and shape); inputs not named keep zeros.
using CalibrationSample = std::map<std::string, std::vector<unsigned char>>;

// The samples from `files` (input name -> .npy file): an array of the input's dtype and
// shape is one sample, one with an extra leading dimension N is N samples; every named input
// must give the same number. Without files, `random_samples` samples of standard normal
// values in every float32 input (seeded, so a conversion is reproducible).
std::vector<CalibrationSample> calibration_samples(const graph::Graph& graph,
                                                   const std::map<std::string, std::string>& files,
                                                   int random_samples = 4);

// The files of a calibration folder: DIR/NAME.npy for each graph input NAME that has one (what
// `omni-robot replay` writes with replay.calibration). Throws omni::Error if `dir` is not a
// folder or holds a file for none of the inputs.
std::map<std::string, std::string> calibration_files_in(const graph::Graph& graph, const std::string& dir);

struct OutputError {
  std::string name;
  double max_abs_error = 0.0, mean_abs_error = 0.0;
  double bound = 0.0;  // 1e-2 x max(1, max |float32 output|)
};

struct PrecisionReport {
  PrecisionMode mode = PrecisionMode::kFp32;
  int layers = 0;         // layers with a lower-precision form (heads included)
  int heads = 0;          // of them, output heads (always float32)
  int bf16_layers = 0;    // chosen
  int int8_layers = 0;    // chosen (int8, and auto with_int8)
  int no_int8_kernel = 0;  // int8, auto with_int8: Gemm and convolution layers without an int8 kernel here
  int no_kernel = 0;      // of the non-heads, those with no bf16 kernel on this machine
  int over_bound = 0;     // auto: left float32 to keep within the bound
  // Float32 constants read only by layers running a bf16 kernel here, in operands those
  // kernels round: rounded to bfloat16 and stored so in the model file (exactly what the
  // kernels computed with anyway). Their number, and the bytes of file that saves.
  int bf16_weights = 0;
  size_t bf16_weight_bytes_saved = 0;
  double fp32_ms = 0.0, chosen_ms = 0.0;  // one thread, median over the samples
  std::vector<OutputError> outputs;
  bool within_bound() const;
};

// Sets graph.nodes[i].precision for `mode` and measures the result against float32 on the
// samples (which must not be empty); then stores as bfloat16 the weights only bf16 kernels
// read (PrecisionReport::bf16_weights). `with_int8` (the samples are real inputs, not random
// ones): auto also puts layers in int8, as many of those with int8 kernels here, by their
// worth (as for bf16), as keep the bf16 choice within the bound. The graph must be shape-inferred and valid (after the
// passes). `progress`, if given, is told each step of a long choice.
PrecisionReport choose_precision(graph::Graph& graph, PrecisionMode mode, const std::vector<CalibrationSample>& samples,
                                 bool with_int8 = false, void (*progress)(const std::string& message) = nullptr);

// The report as lines for omni-convert's output.
std::string describe(const PrecisionReport& report, size_t samples, bool calibrated);

}  // namespace omni::onnx_import
