// Untrusted ONNX input: truncated and bit-flipped files, inconsistent tensors, and external
// data that tries to leave the model's folder. Every case ends in success or omni::Error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <span>
#include <unistd.h>

#include "omni/onnx_import/convert.h"
#include "onnx_builder.h"
#include "op_test.h"

namespace omni::testing {
namespace {

namespace fs = std::filesystem;
using onnx::TensorProto;
using onnx_import::convert_model;
using onnx_import::ConvertOptions;
using onnx_import::parse_model;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// A model touching most of the converter: initializers (raw and typed), a Constant node,
// attributes, an opset-11 Squeeze upgrade, several outputs.
std::string sample_model_bytes() {
  OnnxModel m(11, "sample");
  m.input("x", TensorProto::FLOAT, {1, 4});
  set_raw<float>(m.initializer("w"), TensorProto::FLOAT, {1, 4}, {0.5f, -1.0f, 2.0f, 0.0f});
  set_int64s(m.initializer("shape"), {1}, {4});
  set_floats(attr_tensor(m.node("Constant", {}, {"c"}, "const"), "value"), {4}, {1, 2, 3, 4});
  m.node("Add", {"x", "w"}, {"s"}, "add");
  m.node("Mul", {"s", "c"}, {"p"}, "mul");
  attr_ints(m.node("Squeeze", {"p"}, {"q"}, "squeeze"), "axes", {0});
  m.node("Relu", {"q"}, {"r"}, "relu");
  m.node("Reshape", {"r", "shape"}, {"out"}, "reshape");
  m.output("out").output("s");
  return m.bytes();
}

// Converts (and, when small enough, runs) the bytes; only omni::Error may come out.
// Returns whether it converted.
bool convert_untrusted(std::span<const std::byte> bytes) {
  try {
    graph::Graph g = convert_model(parse_model(bytes));
    for (const graph::Value& v : g.values) {
      if (graph::numel(v.shape) > (1 << 20)) return true;  // valid but large: not worth running here
    }
    Session s = Session::from_graph(std::move(g), OpTest::reference_options());
    s.run();
    return true;
  } catch (const Error&) {
    return false;  // the expected outcome for most corruptions
  }
}

std::span<const std::byte> as_bytes(const std::string& s) { return std::as_bytes(std::span(s.data(), s.size())); }

TEST(OnnxHostile, TheSampleModelConverts) {
  const std::string bytes = sample_model_bytes();
  graph::Graph g = convert_model(parse_model(as_bytes(bytes)));
  EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{4}));
}

TEST(OnnxHostile, EveryTruncationIsAnErrorOrAValidModel) {
  const std::string bytes = sample_model_bytes();
  for (size_t size = 0; size < bytes.size(); ++size) {
    SCOPED_TRACE(size);
    convert_untrusted(as_bytes(bytes).first(size));
  }
}

TEST(OnnxHostile, RandomBitFlipsNeverCrash) {
  const std::string original = sample_model_bytes();
  std::mt19937 rng(1234);
  int converted = 0;
  constexpr int kTrials = 3000;
  for (int trial = 0; trial < kTrials; ++trial) {
    std::string bytes = original;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) bytes[rng() % bytes.size()] ^= static_cast<char>(1u << (rng() % 8));
    SCOPED_TRACE(trial);
    converted += convert_untrusted(as_bytes(bytes));
  }
  // Both outcomes occur (flips in weights or names keep the model valid): the corruption
  // reaches past the protobuf parser into the converter and the session.
  EXPECT_GT(converted, 0);
  EXPECT_LT(converted, kTrials);
  std::printf("%d of %d bit-flipped models converted\n", converted, kTrials);
}

TEST(OnnxHostile, GarbageIsNotAModel) {
  EXPECT_THROW(parse_model(as_bytes(std::string("\xff\xff\xff\xff garbage", 12))), Error);
  EXPECT_THROW(convert_model(parse_model({})), Error);  // empty: a ModelProto without a graph
}

TEST(OnnxHostile, InconsistentTensorsAreClearErrors) {
  auto model_with = [](const std::function<void(TensorProto&)>& fill) {
    OnnxModel m;
    fill(m.initializer("bad"));
    m.output("bad");
    return m;
  };
  struct Case {
    const char* expect;
    std::function<void(TensorProto&)> fill;
  };
  const Case cases[] = {
      {"raw_data holds 8 bytes", [](TensorProto& t) { set_raw<float>(t, TensorProto::FLOAT, {3}, {1, 2}); }},
      {"holds 2 elements", [](TensorProto& t) { set_floats(t, {3}, {1, 2}); }},
      {"has no data", [](TensorProto& t) { set_floats(t, {3}, {}); }},
      {"negative dimension", [](TensorProto& t) { set_floats(t, {-1}, {}); }},
      {"too many elements", [](TensorProto& t) { set_floats(t, {int64_t{1} << 31, int64_t{1} << 31, 4}, {}); }},
      {"has no data type", [](TensorProto& t) { set_dims(t, {1}); t.add_float_data(1); }},
      {"does not match its dtype", [](TensorProto& t) { set_floats(t, {1}, {1}); t.set_data_type(TensorProto::INT64); }},
      {"raw_data and a typed", [](TensorProto& t) { set_raw<float>(t, TensorProto::FLOAT, {1}, {1}); t.add_float_data(1); }},
  };
  for (const Case& c : cases) {
    const std::string msg = message_of([&] { convert_model(model_with(c.fill).proto); });
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "expected \"" << c.expect << "\" in: " << msg;
    EXPECT_NE(msg.find("'bad'"), std::string::npos) << msg;
  }
}

TEST(OnnxHostile, BrokenNodesAndNamesAreClearErrors) {
  {
    OnnxModel m;
    m.input("x", TensorProto::FLOAT, {1});
    m.node("", {"x"}, {"y"}, "nameless_op");
    m.output("y");
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("no op type"), std::string::npos);
  }
  {
    OnnxModel m;
    m.node("Constant", {}, {}, "no_output");
    m.graph().add_output()->set_name("y");
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("'no_output'"), std::string::npos);
  }
  {
    OnnxModel m;
    set_floats(m.initializer(""), {1}, {1});
    m.output("y");
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("no name"), std::string::npos);
  }
  {
    OnnxModel m;
    m.input("x", TensorProto::FLOAT, {1});
    m.node("Relu", {"x"}, {"y"});
    m.output("y");
    m.graph().mutable_input(0)->mutable_type()->mutable_tensor_type()->mutable_shape()->mutable_dim(0)->set_dim_value(-4);
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("negative"), std::string::npos);
  }
  {
    OnnxModel m;
    m.proto.mutable_opset_import(0)->set_version(0);
    m.input("x", TensorProto::FLOAT, {1});
    m.node("Relu", {"x"}, {"y"});
    m.output("y");
    EXPECT_THROW(convert_model(m.proto), Error);
  }
}

// ---- external data ----

class OnnxExternalData : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("omni_onnx_external_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "model");
    const std::vector<float> weights = {1.0f, 2.0f, 3.0f, 4.0f};
    std::string bytes(8, 'x');  // 8 bytes of padding, then the 4 floats
    bytes.append(reinterpret_cast<const char*>(weights.data()), 16);
    write(root_ / "model" / "weights.bin", bytes);
    write(root_ / "secret.bin", std::string(16, 's'));
  }
  void TearDown() override { fs::remove_all(root_); }

  static void write(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
  }

  // A model whose initializer 'w' (float32 [4]) is external at `location`.
  static OnnxModel model(const std::string& location, const std::string& offset = "8", const std::string& length = "16") {
    OnnxModel m;
    TensorProto& t = m.initializer("w");
    t.set_data_type(TensorProto::FLOAT);
    t.add_dims(4);
    t.set_data_location(TensorProto::EXTERNAL);
    auto entry = [&](const std::string& key, const std::string& value) {
      if (value.empty()) return;
      auto* e = t.add_external_data();
      e->set_key(key);
      e->set_value(value);
    };
    entry("location", location);
    entry("offset", offset);
    entry("length", length);
    m.output("w");
    return m;
  }

  std::string convert_error(const OnnxModel& m) const {
    ConvertOptions options;
    options.model_dir = (root_ / "model").string();
    return message_of([&] { convert_model(m.proto, options); });
  }

  fs::path root_;
};

TEST_F(OnnxExternalData, LoadsFromInsideTheModelFolder) {
  ConvertOptions options;
  options.model_dir = (root_ / "model").string();
  const graph::Graph g = convert_model(model("weights.bin").proto, options);
  const graph::Value& w = g.value(g.find_value("w"));
  ASSERT_TRUE(w.is_constant());
  ASSERT_EQ(w.constant->size(), 16u);
  EXPECT_EQ(std::vector<float>(w.constant->as<float>(), w.constant->as<float>() + 4), (std::vector<float>{1, 2, 3, 4}));

  // convert_file finds the folder itself.
  write(root_ / "model" / "m.onnx", model("weights.bin").bytes());
  EXPECT_NO_THROW(onnx_import::convert_file((root_ / "model" / "m.onnx").string()));
}

TEST_F(OnnxExternalData, PathsLeavingTheFolderAreRejected) {
  EXPECT_NE(convert_error(model("../secret.bin", "0")).find("leaves the model's folder"), std::string::npos);
  EXPECT_NE(convert_error(model("sub/../../secret.bin", "0")).find("leaves the model's folder"), std::string::npos);
  EXPECT_NE(convert_error(model((root_ / "secret.bin").string(), "0")).find("absolute"), std::string::npos);
  fs::create_symlink(root_ / "secret.bin", root_ / "model" / "link.bin");
  EXPECT_NE(convert_error(model("link.bin", "0")).find("outside the model's folder"), std::string::npos);
}

TEST_F(OnnxExternalData, OffsetAndLengthAreCheckedAgainstTheFile) {
  EXPECT_NE(convert_error(model("weights.bin", "100")).find("past the end"), std::string::npos);
  EXPECT_NE(convert_error(model("weights.bin", "16", "16")).find("runs past the end"), std::string::npos);
  EXPECT_NE(convert_error(model("weights.bin", "0", "8")).find("its type needs 16"), std::string::npos);
  EXPECT_EQ(convert_error(model("weights.bin", "8", "")), "(no error)");  // no length: the rest of the file
  EXPECT_NE(convert_error(model("weights.bin", "-8")).find("not a number"), std::string::npos);
  EXPECT_NE(convert_error(model("missing.bin")).find("cannot open"), std::string::npos);
  EXPECT_NE(convert_error(model("")).find("no location"), std::string::npos);
}

TEST_F(OnnxExternalData, RefusedWithoutAModelFolder) {
  EXPECT_THROW(convert_model(model("weights.bin").proto), onnx_import::UnsupportedError);
}

}  // namespace
}  // namespace omni::testing
