// The ONNX converter: initializers, inputs, outputs, attributes, Constant nodes, metadata,
// static shapes and the errors for what it does not support.
#include <gtest/gtest.h>

#include <filesystem>
#include <span>
#include <unistd.h>

#include "omni/graph/model_file.h"
#include "omni/graph/op_schema.h"
#include "omni/onnx_import/convert.h"
#include "onnx_builder.h"
#include "op_test.h"

namespace omni::testing {
namespace {

using onnx::TensorProto;
using onnx_import::convert_model;
using onnx_import::ConvertOptions;
using onnx_import::UnsupportedError;

// An op of our own (domain ai.omni) with an attribute of every kind, to see each one arrive.
OMNI_REGISTER_OP(onnx_test_all_attrs, {.op = "OnnxTestAllAttrs",
                                       .attrs = {{"i", graph::AttrType::kInt},
                                                 {"f", graph::AttrType::kFloat},
                                                 {"s", graph::AttrType::kString},
                                                 {"is", graph::AttrType::kInts},
                                                 {"fs", graph::AttrType::kFloats},
                                                 {"ss", graph::AttrType::kStrings},
                                                 {"t", graph::AttrType::kTensor},
                                                 {"g", graph::AttrType::kInt}},
                                       .infer = graph::infer_same_as_input0});

template <typename T>
std::vector<T> constant_values(const graph::Graph& g, const std::string& name) {
  const graph::ValueId id = g.find_value(name);
  EXPECT_NE(id, graph::kNoValue) << name;
  if (id == graph::kNoValue || !g.value(id).is_constant()) return {};
  const graph::TensorData& data = *g.value(id).constant;
  std::vector<T> values(data.size() / sizeof(T));
  if (!values.empty()) std::memcpy(values.data(), data.data(), data.size());
  return values;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(OnnxConvert, InitializersInputsAndOutputsKeepTheirNames) {
  OnnxModel m(17, "tiny_policy");
  m.input("obs", TensorProto::FLOAT, {2, 3});
  set_raw<float>(m.initializer("bias"), TensorProto::FLOAT, {3}, {1.0f, -2.0f, 0.5f});
  m.node("Add", {"obs", "bias"}, {"shifted"}, "add0");
  m.node("Relu", {"shifted"}, {"action"}, "relu0");
  m.output("action").output("shifted");

  graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.inputs.size(), 1u);
  EXPECT_EQ(g.value(g.inputs[0]).name, "obs");
  EXPECT_EQ(g.value(g.inputs[0]).shape, (graph::Shape{2, 3}));
  ASSERT_EQ(g.outputs.size(), 2u);
  EXPECT_EQ(g.value(g.outputs[0]).name, "action");
  EXPECT_EQ(g.value(g.outputs[1]).name, "shifted");
  EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{2, 3}));
  EXPECT_EQ(constant_values<float>(g, "bias"), (std::vector<float>{1.0f, -2.0f, 0.5f}));
  ASSERT_EQ(g.nodes.size(), 2u);
  EXPECT_EQ(g.nodes[0].name, "add0");
  EXPECT_EQ(g.nodes[1].op, "Relu");

  Session s = Session::from_graph(std::move(g), OpTest::reference_options());
  const std::vector<float> obs = {0.0f, 1.0f, -1.0f, 3.0f, 1.0f, -1.0f};
  std::copy(obs.begin(), obs.end(), s.input("obs").values<float>().begin());
  s.run();
  const auto action = s.output("action").values<float>();
  EXPECT_EQ(std::vector<float>(action.begin(), action.end()), (std::vector<float>{1.0f, 0.0f, 0.0f, 4.0f, 0.0f, 0.0f}));
}

TEST(OnnxConvert, MetadataNamesProducerModelAndOpset) {
  OnnxModel m(13, "policy_v2");
  m.input("x", TensorProto::FLOAT, {1});
  m.node("Relu", {"x"}, {"y"});
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  EXPECT_EQ(std::get<std::string>(g.metadata.at("producer")), "omni-convert");
  EXPECT_EQ(std::get<std::string>(g.metadata.at("model_name")), "policy_v2");
  EXPECT_EQ(std::get<std::string>(g.metadata.at("onnx_producer_name")), "onnx-builder");
  EXPECT_EQ(std::get<std::string>(g.metadata.at("onnx_producer_version")), "1.0");
  EXPECT_EQ(std::get<int64_t>(g.metadata.at("onnx_opset")), 13);
  EXPECT_EQ(std::get<int64_t>(g.metadata.at("onnx_ir_version")), 8);
}

TEST(OnnxConvert, InitializersOfEveryDtypeFromRawAndTypedFields) {
  OnnxModel m;
  set_floats(m.initializer("f32_typed"), {2}, {1.5f, -3.0f});
  set_raw<int64_t>(m.initializer("i64_raw"), TensorProto::INT64, {2}, {int64_t{1} << 40, -5});
  set_int64s(m.initializer("i64_typed"), {1}, {-9});
  set_int32s(m.initializer("i32_typed"), TensorProto::INT32, {2}, {-7, 70000});
  set_int32s(m.initializer("i8_typed"), TensorProto::INT8, {2}, {-3, 127});
  set_int32s(m.initializer("u8_typed"), TensorProto::UINT8, {2}, {200, 0});
  set_int32s(m.initializer("bool_typed"), TensorProto::BOOL, {3}, {0, 5, 1});
  set_raw<uint8_t>(m.initializer("bool_raw"), TensorProto::BOOL, {3}, {0, 2, 1});
  set_int32s(m.initializer("f16_typed"), TensorProto::FLOAT16, {2}, {0x3C00, 0xC000});  // 1.0, -2.0
  set_raw<uint16_t>(m.initializer("bf16_raw"), TensorProto::BFLOAT16, {1}, {0x3F80});    // 1.0
  set_raw<float>(m.initializer("empty"), TensorProto::FLOAT, {0, 4}, {});
  set_floats(m.initializer("scalar"), {}, {2.5f});
  for (const auto& t : m.graph().initializer()) m.output(t.name());

  const graph::Graph g = convert_model(m.proto);
  auto dtype = [&](const std::string& name) { return g.value(g.find_value(name)).dtype; };
  EXPECT_EQ(constant_values<float>(g, "f32_typed"), (std::vector<float>{1.5f, -3.0f}));
  EXPECT_EQ(constant_values<int64_t>(g, "i64_raw"), (std::vector<int64_t>{int64_t{1} << 40, -5}));
  EXPECT_EQ(constant_values<int64_t>(g, "i64_typed"), (std::vector<int64_t>{-9}));
  EXPECT_EQ(constant_values<int32_t>(g, "i32_typed"), (std::vector<int32_t>{-7, 70000}));
  EXPECT_EQ(constant_values<int8_t>(g, "i8_typed"), (std::vector<int8_t>{-3, 127}));
  EXPECT_EQ(constant_values<uint8_t>(g, "u8_typed"), (std::vector<uint8_t>{200, 0}));
  EXPECT_EQ(constant_values<uint8_t>(g, "bool_typed"), (std::vector<uint8_t>{0, 1, 1}));
  EXPECT_EQ(constant_values<uint8_t>(g, "bool_raw"), (std::vector<uint8_t>{0, 1, 1}));  // normalized to 0/1
  EXPECT_EQ(constant_values<uint16_t>(g, "f16_typed"), (std::vector<uint16_t>{0x3C00, 0xC000}));
  EXPECT_EQ(constant_values<uint16_t>(g, "bf16_raw"), (std::vector<uint16_t>{0x3F80}));
  EXPECT_EQ(dtype("f32_typed"), DType::kFloat32);
  EXPECT_EQ(dtype("i32_typed"), DType::kInt32);
  EXPECT_EQ(dtype("i8_typed"), DType::kInt8);
  EXPECT_EQ(dtype("u8_typed"), DType::kUInt8);
  EXPECT_EQ(dtype("bool_raw"), DType::kBool);
  EXPECT_EQ(dtype("f16_typed"), DType::kFloat16);  // kept as float16, not widened
  EXPECT_EQ(dtype("bf16_raw"), DType::kBFloat16);
  EXPECT_EQ(g.value(g.find_value("empty")).shape, (graph::Shape{0, 4}));
  EXPECT_EQ(g.value(g.find_value("scalar")).shape, graph::Shape{});
  EXPECT_EQ(constant_values<float>(g, "scalar"), (std::vector<float>{2.5f}));
}

TEST(OnnxConvert, AnInitializerListedAsInputStaysAConstant) {
  OnnxModel m;
  m.input("x", TensorProto::FLOAT, {2});
  m.input("w", TensorProto::FLOAT, {2});  // IR < 4 style: initializers are inputs too
  set_floats(m.initializer("w"), {2}, {1.0f, 2.0f});
  m.node("Add", {"x", "w"}, {"y"});
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.inputs.size(), 1u);
  EXPECT_EQ(g.value(g.inputs[0]).name, "x");
  EXPECT_TRUE(g.value(g.find_value("w")).is_constant());
}

TEST(OnnxConvert, AttributesOfEveryKindSurviveTheModelFile) {
  OnnxModel m;
  m.proto.add_opset_import()->set_domain(onnx_import::kOmniDomain);
  m.input("x", TensorProto::FLOAT, {2});
  auto& n = m.node("OnnxTestAllAttrs", {"x"}, {"y"}, "all");
  n.set_domain(onnx_import::kOmniDomain);
  attr_int(n, "i", -42);
  attr_float(n, "f", 0.25f);
  attr_string(n, "s", "SAME_UPPER");
  attr_ints(n, "is", {1, -2, 3});
  attr_floats(n, "fs", {0.5f, -1.5f});
  attr_strings(n, "ss", {"a", "bc"});
  set_int64s(attr_tensor(n, "t"), {2, 1}, {7, 8});
  // An old model may leave the kind unset; the filled field tells it.
  auto* untyped = n.add_attribute();
  untyped->set_name("g");
  untyped->set_i(5);
  m.output("y");

  const graph::Graph converted = convert_model(m.proto);
  const auto path = std::filesystem::temp_directory_path() / ("onnx_attrs_" + std::to_string(getpid()) + ".omni");
  graph::write_model_file(converted, path.string());
  const graph::Graph g = graph::read_model_file(path.string());
  std::filesystem::remove(path);

  ASSERT_EQ(g.nodes.size(), 1u);
  const graph::Node& node = g.nodes[0];
  EXPECT_EQ(node.attr_int("i", 0), -42);
  EXPECT_EQ(node.attr_float("f", 0), 0.25f);
  EXPECT_EQ(node.attr_string("s", ""), "SAME_UPPER");
  EXPECT_EQ(node.attr_ints("is"), (std::vector<int64_t>{1, -2, 3}));
  EXPECT_EQ(node.attr_floats("fs"), (std::vector<float>{0.5f, -1.5f}));
  EXPECT_EQ(std::get<std::vector<std::string>>(*node.find_attr("ss")), (std::vector<std::string>{"a", "bc"}));
  const auto& t = std::get<graph::TensorAttr>(*node.find_attr("t"));
  EXPECT_EQ(t.dtype, DType::kInt64);
  EXPECT_EQ(t.shape, (graph::Shape{2, 1}));
  ASSERT_EQ(t.data.size(), 16u);
  EXPECT_EQ(t.data.as<int64_t>()[0], 7);
  EXPECT_EQ(t.data.as<int64_t>()[1], 8);
  EXPECT_EQ(node.attr_int("g", 0), 5);
}

TEST(OnnxConvert, GraphAttributesAreUnsupported) {
  OnnxModel m;
  m.input("x", TensorProto::FLOAT, {2});
  auto& n = m.node("OnnxTestAllAttrs", {"x"}, {"y"}, "with_graph");
  n.set_domain(onnx_import::kOmniDomain);
  add_attr(n, "g", onnx::AttributeProto::GRAPH).mutable_g()->set_name("body");
  m.output("y");
  const std::string msg = message_of([&] { convert_model(m.proto); });
  EXPECT_NE(msg.find("'with_graph'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("GRAPH"), std::string::npos) << msg;
  EXPECT_THROW(convert_model(m.proto), UnsupportedError);
}

TEST(OnnxConvert, ConstantNodesBecomeConstants) {
  OnnxModel m(13);
  set_floats(attr_tensor(m.node("Constant", {}, {"c_tensor"}), "value"), {2}, {1.0f, 2.0f});
  attr_float(m.node("Constant", {}, {"c_float"}), "value_float", 3.5f);
  attr_floats(m.node("Constant", {}, {"c_floats"}), "value_floats", {4.0f, 5.0f, 6.0f});
  attr_int(m.node("Constant", {}, {"c_int"}), "value_int", -3);
  attr_ints(m.node("Constant", {}, {"c_ints"}), "value_ints", {9, 8});
  for (const char* name : {"c_tensor", "c_float", "c_floats", "c_int", "c_ints"}) m.output(name);

  const graph::Graph g = convert_model(m.proto);
  EXPECT_TRUE(g.nodes.empty());
  EXPECT_EQ(constant_values<float>(g, "c_tensor"), (std::vector<float>{1.0f, 2.0f}));
  EXPECT_EQ(constant_values<float>(g, "c_float"), (std::vector<float>{3.5f}));
  EXPECT_EQ(g.value(g.find_value("c_float")).shape, graph::Shape{});
  EXPECT_EQ(constant_values<float>(g, "c_floats"), (std::vector<float>{4.0f, 5.0f, 6.0f}));
  EXPECT_EQ(constant_values<int64_t>(g, "c_int"), (std::vector<int64_t>{-3}));
  EXPECT_EQ(constant_values<int64_t>(g, "c_ints"), (std::vector<int64_t>{9, 8}));
  EXPECT_EQ(g.value(g.find_value("c_ints")).shape, (graph::Shape{2}));

  OnnxModel strings(13);
  attr_string(strings.node("Constant", {}, {"s"}, "text"), "value_string", "hello");
  strings.output("s");
  EXPECT_THROW(convert_model(strings.proto), UnsupportedError);
}

TEST(OnnxConvert, DynamicInputDimIsAnErrorNamingTheInputUnlessAShapeIsGiven) {
  OnnxModel m;
  m.input("images", TensorProto::FLOAT, {-1, 3});
  m.node("Relu", {"images"}, {"y"});
  m.output("y");
  const std::string msg = message_of([&] { convert_model(m.proto); });
  EXPECT_NE(msg.find("'images'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("dynamic"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--input-shape"), std::string::npos) << msg;

  ConvertOptions options;
  options.input_shapes["images"] = {4, 3};
  const graph::Graph g = convert_model(m.proto, options);
  EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{4, 3}));

  options.input_shapes["images"] = {4, 5};  // the static dim disagrees
  EXPECT_THROW(convert_model(m.proto, options), Error);
  options.input_shapes["images"] = {4, 3, 1};  // another rank
  EXPECT_THROW(convert_model(m.proto, options), Error);
  options.input_shapes = {{"imagez", {4, 3}}};  // no such input
  const std::string typo = message_of([&] { convert_model(m.proto, options); });
  EXPECT_NE(typo.find("'imagez'"), std::string::npos) << typo;
}

TEST(OnnxConvert, UnsupportedOpsAreAllListedWithTheirNodesInOneError) {
  OnnxModel m;
  m.input("x", TensorProto::FLOAT, {2});
  m.node("FancyOp", {"x"}, {"a"}, "fancy_1");
  m.node("Relu", {"a"}, {"b"}, "fine");
  m.node("OtherOp", {"b"}, {"c"}, "other_1");
  m.node("FancyOp", {"c"}, {"d"}, "fancy_2");
  m.node("FancyOp", {"d"}, {"e"});  // unnamed: node index 4
  m.node("FusedMatMul", {"e"}, {"f"}, "ms_node").set_domain("com.microsoft");
  m.output("f");
  try {
    convert_model(m.proto);
    FAIL() << "expected an UnsupportedError";
  } catch (const UnsupportedError& e) {
    const std::string msg = e.what();
    for (const char* part : {"FancyOp (3 nodes: 'fancy_1', 'fancy_2', 'FancyOp_4')", "OtherOp (node 'other_1')",
                             "FusedMatMul (domain 'com.microsoft') (node 'ms_node')"}) {
      EXPECT_NE(msg.find(part), std::string::npos) << "missing \"" << part << "\" in: " << msg;
    }
    EXPECT_EQ(msg.find("Relu"), std::string::npos) << msg;
  }
}

TEST(OnnxConvert, LegacyOpVersionsAndNewerOpsetsAreUnsupported) {
  OnnxModel old(5);  // Relu-1 had consumed_inputs
  old.input("x", TensorProto::FLOAT, {2});
  old.node("Relu", {"x"}, {"y"}, "old_relu");
  old.output("y");
  const std::string msg = message_of([&] { convert_model(old.proto); });
  EXPECT_NE(msg.find("Relu-1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'old_relu'"), std::string::npos) << msg;
  EXPECT_THROW(convert_model(old.proto), UnsupportedError);

  OnnxModel newer(18);
  newer.input("x", TensorProto::FLOAT, {2});
  newer.node("Relu", {"x"}, {"y"});
  newer.output("y");
  EXPECT_THROW(convert_model(newer.proto), UnsupportedError);

  OnnxModel hardswish_too_early(11);  // HardSwish appeared in opset 14
  hardswish_too_early.input("x", TensorProto::FLOAT, {2});
  hardswish_too_early.node("HardSwish", {"x"}, {"y"}, "hs");
  hardswish_too_early.output("y");
  if (graph::OpRegistry::global().find("HardSwish")) {
    const std::string hs = message_of([&] { convert_model(hardswish_too_early.proto); });
    EXPECT_NE(hs.find("not an op of ONNX opset 11"), std::string::npos) << hs;
  }
}

TEST(OnnxConvert, UnsupportedDtypesNameTheTensor) {
  OnnxModel m;
  auto& t = m.initializer("weights64");
  t.set_data_type(TensorProto::DOUBLE);
  t.add_dims(1);
  t.add_double_data(1.0);
  m.output("weights64");
  const std::string msg = message_of([&] { convert_model(m.proto); });
  EXPECT_NE(msg.find("'weights64'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("DOUBLE"), std::string::npos) << msg;
  EXPECT_THROW(convert_model(m.proto), UnsupportedError);

  OnnxModel input;
  input.input("text", TensorProto::STRING, {1});
  input.node("Identity", {"text"}, {"y"});
  input.output("y");
  EXPECT_THROW(convert_model(input.proto), UnsupportedError);
}

TEST(OnnxConvert, OmittedOptionalInputsAndOutputs) {
  OnnxModel m(13);
  m.input("x", TensorProto::FLOAT, {3});
  set_floats(m.initializer("hi"), {}, {0.5f});
  m.node("Clip", {"x", "", "hi"}, {"clipped"}, "clip");   // no min
  m.node("Dropout", {"clipped"}, {"y", ""}, "dropout");  // no mask
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.nodes.size(), 2u);
  ASSERT_EQ(g.nodes[0].inputs.size(), 3u);
  EXPECT_EQ(g.nodes[0].inputs[1], graph::kNoValue);
  EXPECT_EQ(g.value(g.nodes[0].inputs[2]).name, "hi");
  EXPECT_EQ(g.nodes[1].outputs.size(), 1u);
}

TEST(OnnxConvert, BrokenGraphStructureIsAClearError) {
  auto relu_model = [] {
    OnnxModel m;
    m.input("x", TensorProto::FLOAT, {2});
    return m;
  };
  {
    OnnxModel m = relu_model();
    m.node("Relu", {"later"}, {"y"}, "early");  // not in topological order
    m.node("Relu", {"x"}, {"later"}, "late");
    m.output("y");
    const std::string msg = message_of([&] { convert_model(m.proto); });
    EXPECT_NE(msg.find("'later'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("topological"), std::string::npos) << msg;
  }
  {
    OnnxModel m = relu_model();
    m.node("Relu", {"x"}, {"y"});
    m.node("Relu", {"x"}, {"y"});
    m.output("y");
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("more than once"), std::string::npos);
  }
  {
    OnnxModel m = relu_model();
    m.node("Relu", {"x"}, {"y"});
    m.output("nothing");
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("'nothing'"), std::string::npos);
  }
  {
    OnnxModel m = relu_model();
    m.node("Relu", {"x"}, {"y"});
    m.output("y");
    auto* declared = m.graph().mutable_output(0)->mutable_type()->mutable_tensor_type();
    declared->set_elem_type(TensorProto::INT64);
    EXPECT_NE(message_of([&] { convert_model(m.proto); }).find("declared int64"), std::string::npos);
  }
  {
    onnx::ModelProto no_graph;
    EXPECT_THROW(convert_model(no_graph), Error);
  }
}

}  // namespace
}  // namespace omni::testing
