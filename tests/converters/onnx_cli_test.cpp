// The omni-convert tool, run as a process: success writes a loadable model file; any error
// exits non-zero with the reason on stderr and leaves no output file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "omni/graph/model_file.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/quantize.h"
#include "omni/npy.h"
#include "onnx_builder.h"

namespace omni::testing {
namespace {

namespace fs = std::filesystem;
using onnx::TensorProto;

struct Result {
  int exit_code = -1;
  std::string out, err;
};

class OnnxCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("omni_convert_cli_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  Result convert(const std::string& args) const {
    const std::string command = std::string(OMNI_CONVERT_PATH) + " " + args + " > " + (dir_ / "stdout").string() +
                                " 2> " + (dir_ / "stderr").string();
    const int status = std::system(command.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read(dir_ / "stdout");
    r.err = read(dir_ / "stderr");
    return r;
  }

  fs::path write_model(const std::string& name, const OnnxModel& m) const {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << m.bytes();
    return path;
  }

  static OnnxModel relu_model(const std::vector<int64_t>& dims = {1, 3}) {
    OnnxModel m(13, "cli_graph");
    m.input("x", TensorProto::FLOAT, dims);
    m.node("Relu", {"x"}, {"y"}, "relu");
    m.output("y");
    return m;
  }

  // x [1, 2] -> Gemm (body) -> Relu -> Gemm (head) -> y, every weight 1: y = 2 (x0 + x1).
  static OnnxModel two_layers() {
    OnnxModel m(13, "two_layers");
    m.input("x", TensorProto::FLOAT, {1, 2});
    set_floats(m.initializer("w1"), {2, 2}, {1, 1, 1, 1});
    set_floats(m.initializer("w2"), {2, 1}, {1, 1});
    m.node("Gemm", {"x", "w1"}, {"h"}, "body");
    m.node("Relu", {"h"}, {"r"}, "relu");
    m.node("Gemm", {"r", "w2"}, {"y"}, "head");
    m.output("y");
    return m;
  }

  // The precision of each node named `name` in a written model.
  static std::string precision_of(const graph::Graph& g, const std::string& name) {
    for (const graph::Node& n : g.nodes) {
      if (n.name == name) return std::string(dtype_name(n.precision));
    }
    return "(no node " + name + ")";
  }

  fs::path dir_;
};

TEST_F(OnnxCli, ConvertsAndReports) {
  const fs::path in = write_model("good.onnx", relu_model());
  const fs::path out = dir_ / "good.omni";
  const Result r = convert(in.string() + " -o " + out.string() + " --report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("before:   1 nodes: Relu 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("after:    1 nodes: Relu 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("passes:   none fired"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("opset 13"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("producer 'onnx-builder' 1.0"), std::string::npos) << r.out;
  const graph::Graph g = graph::read_model_file(out.string());
  EXPECT_EQ(std::get<std::string>(g.metadata.at("producer")), "omni-convert");
  EXPECT_EQ(std::get<std::string>(g.metadata.at("model_name")), "cli_graph");
  EXPECT_EQ(g.value(g.outputs[0]).name, "y");
}

TEST_F(OnnxCli, NoOptimizeSaysNoPassesRan) {
  const fs::path in = write_model("good.onnx", relu_model());
  const Result r = convert(in.string() + " --no-optimize --report -o " + (dir_ / "out.omni").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("none ran (--no-optimize)"), std::string::npos) << r.out;
}

TEST_F(OnnxCli, InputShapeFixesADynamicDim) {
  const fs::path in = write_model("dynamic.onnx", relu_model({-1, 3}));
  const fs::path out = dir_ / "dynamic.omni";
  Result r = convert(in.string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("dynamic"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  r = convert(in.string() + " -o " + out.string() + " --input-shape x=5,3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const graph::Graph g = graph::read_model_file(out.string());
  EXPECT_EQ(g.value(g.inputs[0]).shape, (graph::Shape{5, 3}));
}

TEST_F(OnnxCli, UnsupportedOpsFailWithoutWritingOutput) {
  OnnxModel m = relu_model();
  m.node("MysteryOp", {"y"}, {"z"}, "mystery_node");
  m.node("OtherMystery", {"z"}, {"w"}, "other_node");
  m.output("w");
  const fs::path in = write_model("unsupported.onnx", m);
  const fs::path out = dir_ / "unsupported.omni";
  const Result r = convert(in.string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("MysteryOp (node 'mystery_node')"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("OtherMystery (node 'other_node')"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
}

TEST_F(OnnxCli, CorruptedInputFailsWithoutWritingOutput) {
  std::string bytes = relu_model().bytes();
  bytes.resize(bytes.size() / 2);
  const fs::path in = dir_ / "truncated.onnx";
  std::ofstream(in, std::ios::binary) << bytes;
  const fs::path out = dir_ / "truncated.omni";
  Result r = convert(in.string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("omni-convert: error:"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  r = convert((dir_ / "does_not_exist.onnx").string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(OnnxCli, AFailedConversionLeavesAnExistingOutputAlone) {
  const fs::path out = dir_ / "keep.omni";
  std::ofstream(out) << "previous";
  OnnxModel m = relu_model();
  m.node("MysteryOp", {"y"}, {"z"});
  const Result r = convert(write_model("bad.onnx", m).string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(read(out), "previous");
}

TEST_F(OnnxCli, PrecisionBf16StoresTheLayersBelowTheHeadAndReportsTheirAccuracy) {
  const fs::path in = write_model("two.onnx", two_layers()), out = dir_ / "two.omni";
  const Result r = convert(in.string() + " -o " + out.string() + " --precision bf16");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("precision: bf16: 1 of 2 layers in bf16 (float32: 1 output head)"), std::string::npos) << r.out;
#if defined(__x86_64__)  // the body's Gemm has a bf16 kernel here
  EXPECT_EQ(r.out.find("run float32 here"), std::string::npos) << r.out;
#endif
  EXPECT_NE(r.out.find("on 4 random inputs (standard normal, seed 0)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("output y: max |error| "), std::string::npos) << r.out;
  const graph::Graph g = graph::read_model_file(out.string());
  EXPECT_EQ(precision_of(g, "body"), "bfloat16");
  EXPECT_EQ(precision_of(g, "head"), "float32");
}

TEST_F(OnnxCli, PrecisionBf16StoresAsBfloat16TheWeightsOnlyBf16KernelsRead) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "bf16 kernels are x86's: elsewhere no weight is stored as bfloat16";
#endif
  auto stored_as_bf16 = [](const graph::Graph& g, const std::string& name) {
    return g.value(g.find_value(name)).constant->stored_as_bf16();
  };
  fs::path in = write_model("two.onnx", two_layers()), out = dir_ / "two.omni";
  Result r = convert(in.string() + " -o " + out.string() + " --precision bf16");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 weight stored as bfloat16 (read only by bf16 kernels): 0.0 MB less"), std::string::npos)
      << r.out;
  graph::Graph g = graph::read_model_file(out.string());
  EXPECT_TRUE(stored_as_bf16(g, "w1"));   // the body's, in bf16
  EXPECT_FALSE(stored_as_bf16(g, "w2"));  // the head's, float32

  // One weight read by the bf16 body and by the float32 head stays float32.
  OnnxModel shared(13, "shared_weight");
  shared.input("x", TensorProto::FLOAT, {1, 2});
  set_floats(shared.initializer("w"), {2, 2}, {0.1f, 0.2f, 0.3f, 0.4f});
  shared.node("Gemm", {"x", "w"}, {"h"}, "body");
  shared.node("Gemm", {"h", "w"}, {"y"}, "head");
  shared.output("y");
  in = write_model("shared.onnx", shared);
  out = dir_ / "shared.omni";
  r = convert(in.string() + " -o " + out.string() + " --precision bf16");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("stored as bfloat16"), std::string::npos) << r.out;
  g = graph::read_model_file(out.string());
  EXPECT_EQ(precision_of(g, "body"), "bfloat16");
  EXPECT_FALSE(stored_as_bf16(g, "w"));
}

TEST_F(OnnxCli, PrecisionBf16SaysWhichLayersHaveNoBf16KernelHere) {
  // A 1x1 conv of 4 filters (bf16 convs need 64: conv.cpp) below a Gemm head.
  OnnxModel m(13, "small_conv");
  m.input("x", TensorProto::FLOAT, {1, 2, 3, 3});
  set_floats(m.initializer("w"), {4, 2, 1, 1}, {1, 0, 0, 1, 1, 1, 1, -1});
  m.node("Conv", {"x", "w"}, {"c"}, "body");
  m.node("Flatten", {"c"}, {"f"}, "flatten");
  set_floats(m.initializer("w2"), {36, 1}, std::vector<float>(36, 0.5f));
  m.node("Gemm", {"f", "w2"}, {"y"}, "head");
  m.output("y");
  const fs::path in = write_model("small_conv.onnx", m), out = dir_ / "small_conv.omni";
  const Result r = convert(in.string() + " -o " + out.string() + " --precision bf16");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("precision: bf16: 1 of 2 layers in bf16 (float32: 1 output head); 1 of them run float32 "
                       "here, having no bf16 kernel"),
            std::string::npos)
      << r.out;
  const graph::Graph g = graph::read_model_file(out.string());
  EXPECT_EQ(precision_of(g, "body"), "bfloat16");  // as asked: stored
  EXPECT_FALSE(g.value(g.find_value("w")).constant->stored_as_bf16()) << "read by a float32 kernel here";
}

TEST_F(OnnxCli, PrecisionAutoKeepsALayerThatBf16WouldPushOverTheBound) {
  // x = [257, -256]: bfloat16 has 8 significant bits, so 257 rounds to 256 (a tie, to even) and
  // the body's sums 257 - 256 = 1 become 0: y = 0 instead of 2, far over the bound (0.02).
  const fs::path in = write_model("two.onnx", two_layers());
  const std::string x = (dir_ / "x.npy").string();
  const std::vector<float> values = {257.0f, -256.0f};
  write_npy(x, DType::kFloat32, {1, 2}, values.data());
  Result r = convert(in.string() + " -o " + (dir_ / "bf16.omni").string() + " --precision bf16 --calibrate x=" + x);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("on 1 calibration inputs (--calibrate)"), std::string::npos) << r.out;
#if defined(__x86_64__)  // where bf16 kernels run (elsewhere a bf16 layer runs float32: no error)
  EXPECT_NE(r.out.find("output y: max |error| 2, mean 2 against float32 (bound 0.02: OVER)"), std::string::npos)
      << r.out;
#endif
  const fs::path out = dir_ / "auto.omni";
  r = convert(in.string() + " -o " + out.string() + " --precision auto --calibrate x=" + x);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("precision: auto: 0 of 2 layers in bf16"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("output y: max |error| 0, mean 0 against float32 (bound 0.02: within)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("omni-convert: precision: "), std::string::npos) << r.err;  // progress
  EXPECT_EQ(precision_of(graph::read_model_file(out.string()), "body"), "float32");

  // The same input from a calibration folder (what omni-robot replay writes: NAME.npy).
  fs::create_directories(dir_ / "calibration");
  write_npy((dir_ / "calibration" / "x.npy").string(), DType::kFloat32, {1, 2}, values.data());
  const Result from_folder =
      convert(in.string() + " -o " + out.string() + " --precision auto --calibrate " + (dir_ / "calibration").string());
  ASSERT_EQ(from_folder.exit_code, 0) << from_folder.err;
  for (const char* line : {"precision: auto: 0 of 2 layers in bf16", "on 1 calibration inputs (--calibrate)",
                           "output y: max |error| 0, mean 0 against float32 (bound 0.02: within)"}) {
    EXPECT_NE(from_folder.out.find(line), std::string::npos) << from_folder.out;
  }
}

TEST_F(OnnxCli, PrecisionAutoTakesWhatStaysWithinTheBound) {
  // Small values in [0, 1): bf16's rounding moves y by far less than the bound. Whether a
  // layer is chosen depends on this machine's timing; the chosen model is within the bound.
  const fs::path in = write_model("two.onnx", two_layers()), out = dir_ / "auto.omni";
  const Result r = convert(in.string() + " -o " + out.string() + " --precision auto");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("precision: auto: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(": within)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("OVER"), std::string::npos) << r.out;
  EXPECT_EQ(precision_of(graph::read_model_file(out.string()), "head"), "float32");
}

TEST_F(OnnxCli, PrecisionInt8QuantizesTheGemmLayersWithScalesFromTheCalibrationInputs) {
  // Two samples; the largest |x| is 2.5, so the body's input_scale is 2.5 / 127. The head stays
  // float32. y = 2 (x0 + x1): 6 and 2.5, the int8 body's sums within the bound of them.
  const fs::path in = write_model("two.onnx", two_layers()), out = dir_ / "int8.omni";
  const std::string x = (dir_ / "x.npy").string();
  const std::vector<float> values = {0.5f, 2.5f, 1.0f, 0.25f};
  write_npy(x, DType::kFloat32, {2, 1, 2}, values.data());
  const Result r = convert(in.string() + " -o " + out.string() + " --precision int8 --calibrate x=" + x);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("on 2 calibration inputs (--calibrate)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(": within)"), std::string::npos) << r.out;
  const graph::Graph g = graph::read_model_file(out.string());
  EXPECT_EQ(precision_of(g, "head"), "float32");
  // Without an int8 kernel (OMNI_ISA=avx2 caps the kernels; no AVX512-VNNI), the body goes to
  // bf16 as bf16 mode would put it.
  setenv("OMNI_ISA", "avx2", 1);
  const Result capped =
      convert(in.string() + " -o " + (dir_ / "capped.omni").string() + " --precision int8 --calibrate x=" + x);
  unsetenv("OMNI_ISA");
  ASSERT_EQ(capped.exit_code, 0) << capped.err;
  EXPECT_NE(capped.out.find("precision: int8: 0 of 2 layers in int8, 1 in bf16"), std::string::npos) << capped.out;
  EXPECT_NE(capped.out.find("1 Gemm or convolution layers have no int8 kernel here"), std::string::npos) << capped.out;
  EXPECT_EQ(precision_of(graph::read_model_file((dir_ / "capped.omni").string()), "body"), "bfloat16");
  if (!kernels::cpu_features().avx512_vnni) return;
  EXPECT_NE(r.out.find("precision: int8: 1 of 2 layers in int8, 0 in bf16 (float32: 1 output head)"), std::string::npos)
      << r.out;
  EXPECT_EQ(precision_of(g, "body"), "int8");
  for (const graph::Node& n : g.nodes) {
    if (n.name == "body") {
      EXPECT_EQ(n.attr_float("input_scale", 0.0f), kernels::int8_scale(2.5f));
    }
  }
}

TEST_F(OnnxCli, PrecisionAutoWithCalibrationInputsTakesInt8WhereItStaysWithinTheBound) {
  // The body in int8 moves y by 0.016 at most on these inputs (bound 0.06): auto takes it (after
  // bf16, which it replaces). x = [257, -256] (the test above) is over the bound in int8 too.
  const fs::path in = write_model("two.onnx", two_layers()), out = dir_ / "auto8.omni";
  const std::string x = (dir_ / "x.npy").string();
  const std::vector<float> values = {0.5f, 2.5f, 1.0f, 0.25f};
  write_npy(x, DType::kFloat32, {2, 1, 2}, values.data());
  const Result r = convert(in.string() + " -o " + out.string() + " --precision auto --calibrate x=" + x);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(": within)"), std::string::npos) << r.out;
  const graph::Graph g = graph::read_model_file(out.string());
  if (kernels::cpu_features().avx512_vnni) {
    EXPECT_NE(r.out.find("precision: auto: 0 of 2 layers in bf16, 1 in int8"), std::string::npos) << r.out;
    EXPECT_EQ(precision_of(g, "body"), "int8");
  }
  EXPECT_EQ(precision_of(g, "head"), "float32");
}

TEST_F(OnnxCli, PrecisionErrorsNameWhatIsWrong) {
  const std::string in = write_model("two.onnx", two_layers()).string(), out = (dir_ / "p.omni").string();
  Result r = convert(in + " -o " + out + " --precision int8");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--precision int8 needs --calibrate"), std::string::npos) << r.err;
  r = convert(in + " -o " + out + " --precision fp16");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--precision fp16 is not available yet"), std::string::npos) << r.err;
  r = convert(in + " -o " + out + " --precision double");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--precision takes fp32, bf16, int8 or auto, got 'double'"), std::string::npos) << r.err;
  r = convert(in + " -o " + out + " --calibrate x=a.npy");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--calibrate is for a lower --precision"), std::string::npos) << r.err;
  r = convert(in + " -o " + out + " --precision bf16 --calibrate images=a.npy");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("the model has no input 'images' (its inputs: x)"), std::string::npos) << r.err;
  const std::string wrong = (dir_ / "wrong.npy").string();
  const std::vector<float> three = {1, 2, 3};
  write_npy(wrong, DType::kFloat32, {1, 3}, three.data());
  r = convert(in + " -o " + out + " --precision auto --calibrate x=" + wrong);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("shape [1, 3] is neither the input's [1, 2] nor N of them"), std::string::npos) << r.err;
  const std::string folder = (dir_ / "empty_folder").string();
  fs::create_directories(folder);
  r = convert(in + " -o " + out + " --precision auto --calibrate " + folder);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--calibrate " + folder + ": the folder holds none of the model's inputs (x.npy)"),
            std::string::npos)
      << r.err;
  r = convert(in + " -o " + out + " --precision auto --calibrate " + folder + "_missing");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(": no such folder"), std::string::npos) << r.err;
  r = convert(in + " -o " + out + " --precision auto --calibrate " + folder + " --calibrate x=" + wrong);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--calibrate takes a folder or NAME=FILE.npy pairs, not both"), std::string::npos) << r.err;
  r = convert(in + " -o " + out + " --calibrate " + folder);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--calibrate is for a lower --precision"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(OnnxCli, UsageErrorsExitTwo) {
  const std::string in = write_model("good.onnx", relu_model()).string();
  for (const std::string& args : {std::string(""), in, in + " -o", in + " -o x.omni --frobnicate",
                                 in + " -o x.omni --input-shape x", in + " -o x.omni --input-shape x=1,a",
                                 in + " " + in + " -o x.omni"}) {
    const Result r = convert(args);
    EXPECT_EQ(r.exit_code, 2) << "args: " << args;
    EXPECT_NE(r.err.find("--help"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists("x.omni"));
}

TEST_F(OnnxCli, HelpDocumentsEveryFlag) {
  const Result r = convert("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"-o, --output", "--input-shape", "--no-optimize", "--precision fp32|bf16|int8|auto",
                           "--calibrate NAME=FILE.npy", "--calibrate DIR", "--report", "--help", "Exit status"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
}

}  // namespace
}  // namespace omni::testing
