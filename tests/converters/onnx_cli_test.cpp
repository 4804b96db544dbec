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
  for (const char* flag : {"-o, --output", "--input-shape", "--no-optimize", "--report", "--help", "Exit status"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
}

}  // namespace
}  // namespace omni::testing
