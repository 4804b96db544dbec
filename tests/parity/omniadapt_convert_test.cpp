// The converter's side of the OmniAdapt export: omniadapt::DABN becomes our DABN op (and the
// domain's import is checked, with every other unsupported op still in one error), and
// metadata_props are copied, typed for an OmniAdapt export, strings otherwise.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include "omni/graph/model_file.h"
#include "omni/omni.h"
#include "omni/onnx_import/convert.h"
#include "onnx_builder.h"

namespace omni::testing {
namespace {

using onnx::TensorProto;
using onnx_import::convert_model;
using onnx_import::UnsupportedError;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// x [2, C=2, 1, 3] -> omniadapt::DABN (K = 2, route 3 -> 2 -> 4) -> y.
OnnxModel dabn_model(int64_t domain_version = 1, bool import_domain = true) {
  OnnxModel m(17);
  if (import_domain) {
    auto* import = m.proto.add_opset_import();
    import->set_domain("omniadapt");
    import->set_version(domain_version);
  }
  m.input("x", TensorProto::FLOAT, {2, 2, 1, 3});
  m.input("task", TensorProto::INT64, {1});
  set_floats(m.initializer("mean"), {2, 2}, {0, 1, 2, 3});
  set_floats(m.initializer("var"), {2, 2}, {1, 4, 0.25f, 1});
  set_floats(m.initializer("gamma"), {2, 2}, {1, 2, 3, 4});
  set_floats(m.initializer("beta"), {2, 2}, {0, 0, 1, -1});
  set_floats(m.initializer("w1"), {2, 3}, {1, 0, 0, 0, 1, 0});
  set_floats(m.initializer("b1"), {2}, {0, 0});
  set_floats(m.initializer("w2"), {4, 2}, {1, 0, 0, 1, 0, 0, 0, 0});
  set_floats(m.initializer("b2"), {4}, {0, 0, 0.5f, 0.5f});
  auto& n = m.node("DABN", {"x", "task", "mean", "var", "gamma", "beta", "w1", "b1", "w2", "b2"}, {"y"}, "bn1");
  n.set_domain("omniadapt");
  attr_float(n, "epsilon", 0.0f);
  attr_float(n, "momentum", 0.1f);
  attr_int(n, "num_tasks", 2);
  m.output("y");
  return m;
}

TEST(OmniAdaptConvert, DabnBecomesOurOp) {
  graph::Graph g = convert_model(dabn_model().proto);
  ASSERT_EQ(g.nodes.size(), 1u);
  EXPECT_EQ(g.nodes[0].op, "DABN");
  EXPECT_EQ(g.nodes[0].attr_int("num_tasks", 0), 2);
  EXPECT_EQ(g.nodes[0].attr_float("momentum", 0), 0.1f);

  Session s = Session::from_graph(std::move(g));
  const std::vector<float> x = {1, 2, 3, 5, 9, 1, 0, 1, 2, 3, 1, -1};
  std::copy(x.begin(), x.end(), s.input("x").values<float>().begin());
  s.input("task").values<int64_t>()[0] = 1;
  s.run();
  // Task 1, channel 0: (x - 2) / 0.5 * 3 + 1; channel 1: (x - 3) / 1 * 4 - 1.
  const auto y = s.output("y").values<const float>();
  const std::vector<float> expected = {-5, 1, 7, 7, 23, -9, -11, -5, 1, -1, -9, -17};
  EXPECT_EQ(std::vector<float>(y.begin(), y.end()), expected);
  // Routed embedding e = (2, 3, 0): hidden = (2, 3), gamma = (2, 3), beta = (0.5, 0.5).
  s.set_task_embedding(std::vector<float>{2, 3, 0});
  s.run();
  EXPECT_FLOAT_EQ(s.output("y").values<const float>()[0], (1 - 2) / 0.5f * 2 + 0.5f);
}

TEST(OmniAdaptConvert, DomainImportIsChecked) {
  const std::string no_import = message_of([] { convert_model(dabn_model(1, false).proto); });
  EXPECT_NE(no_import.find("DABN (domain 'omniadapt', which the model does not import) (node 'bn1')"), std::string::npos)
      << no_import;
  const std::string v2 = message_of([] { convert_model(dabn_model(2).proto); });
  EXPECT_NE(v2.find("DABN (domain 'omniadapt' version 2; the converter takes version 1)"), std::string::npos) << v2;
  EXPECT_THROW(convert_model(dabn_model(2).proto), UnsupportedError);
}

TEST(OmniAdaptConvert, OneErrorStillListsEveryUnsupportedOp) {
  OnnxModel m = dabn_model();
  m.node("Fancy", {"y"}, {"z"}, "fancy1").set_domain("omniadapt");
  m.node("FusedMatMul", {"z"}, {"w"}, "ms").set_domain("com.microsoft");
  m.node("NoSuchOp", {"w"}, {"v"}, "plain");
  m.output("v");
  const std::string msg = message_of([&] { convert_model(m.proto); });
  EXPECT_NE(msg.find("unsupported ops: Fancy (domain 'omniadapt') (node 'fancy1'); FusedMatMul (domain "
                     "'com.microsoft') (node 'ms'); NoSuchOp (node 'plain')"),
            std::string::npos)
      << msg;
}

void add_meta(OnnxModel& m, const std::string& key, const std::string& value) {
  auto* p = m.proto.add_metadata_props();
  p->set_key(key);
  p->set_value(value);
}

TEST(OmniAdaptConvert, MetadataStaysStringsWithoutTheOmniAdaptVersion) {
  OnnxModel m = dabn_model();
  add_meta(m, "task_names", "[\"a\"]");
  add_meta(m, "note", "hello");
  const graph::Graph g = convert_model(m.proto);
  EXPECT_EQ(std::get<std::string>(g.metadata.at("task_names")), "[\"a\"]");
  EXPECT_EQ(std::get<std::string>(g.metadata.at("note")), "hello");
  EXPECT_EQ(std::get<std::string>(g.metadata.at("producer")), "omni-convert");
}

TEST(OmniAdaptConvert, OmniAdaptMetadataIsTyped) {
  OnnxModel m = dabn_model();
  add_meta(m, "omniadapt_metadata_version", "1");
  add_meta(m, "producer", "omniadapt-torch-reference");
  add_meta(m, "task_names", "[\"pick\", \"pour \\\"hot\\\"\", \"caf\\u00e9 \\ud83d\\ude00\"]");
  add_meta(m, "image_size", "[240, 320]");
  add_meta(m, "image_mean", "[0.485, 0.456, 0.406]");
  add_meta(m, "state_std", "[1, NaN, -Infinity, 2.5e-3]");
  add_meta(m, "task_embeddings", "[[1, 2, 3], [4, 5.5, -6]]");
  add_meta(m, "num_tasks", "2");
  add_meta(m, "dabn_momentum", "0.1");
  add_meta(m, "config", "{\"d_model\": 512}");
  add_meta(m, "variant", "act");
  const graph::Graph converted = convert_model(m.proto);

  // Through the model file, as the app reads it.
  const auto path = std::filesystem::temp_directory_path() / ("omniadapt_meta_" + std::to_string(getpid()) + ".omni");
  graph::write_model_file(converted, path.string());
  const graph::Graph g = graph::read_model_file(path.string());
  std::filesystem::remove(path);
  const graph::Metadata& md = g.metadata;
  EXPECT_EQ(std::get<std::vector<std::string>>(md.at("task_names")),
            (std::vector<std::string>{"pick", "pour \"hot\"", "caf\xc3\xa9 \xf0\x9f\x98\x80"}));
  EXPECT_EQ(std::get<std::vector<int64_t>>(md.at("image_size")), (std::vector<int64_t>{240, 320}));
  EXPECT_EQ(std::get<std::vector<double>>(md.at("image_mean")), (std::vector<double>{0.485, 0.456, 0.406}));
  const auto& std_dev = std::get<std::vector<double>>(md.at("state_std"));
  ASSERT_EQ(std_dev.size(), 4u);
  EXPECT_TRUE(std::isnan(std_dev[1]));
  EXPECT_EQ(std_dev[2], -INFINITY);
  EXPECT_EQ(std_dev[3], 2.5e-3);
  EXPECT_EQ(std::get<std::vector<double>>(md.at("task_embeddings")), (std::vector<double>{1, 2, 3, 4, 5.5, -6}));
  EXPECT_EQ(std::get<int64_t>(md.at("num_tasks")), 2);
  EXPECT_EQ(std::get<double>(md.at("dabn_momentum")), 0.1);
  EXPECT_EQ(std::get<std::string>(md.at("config")), "{\"d_model\": 512}");
  EXPECT_EQ(std::get<std::string>(md.at("variant")), "act");
  EXPECT_EQ(std::get<std::string>(md.at("omniadapt_metadata_version")), "1");
  // The converter's own key keeps its meaning; the export's moves aside.
  EXPECT_EQ(std::get<std::string>(md.at("producer")), "omni-convert");
  EXPECT_EQ(std::get<std::string>(md.at("onnx_metadata.producer")), "omniadapt-torch-reference");
}

TEST(OmniAdaptConvert, BadMetadataIsAnError) {
  auto convert_with = [](std::vector<std::pair<std::string, std::string>> props) {
    OnnxModel m = dabn_model();
    add_meta(m, "omniadapt_metadata_version", "1");
    for (const auto& [k, v] : props) add_meta(m, k, v);
    return message_of([&] { convert_model(m.proto); });
  };
  EXPECT_NE(convert_with({{"a", "1"}, {"a", "2"}}).find("metadata_props has the key 'a' twice"), std::string::npos);
  EXPECT_NE(convert_with({{"", "1"}}).find("without a key"), std::string::npos);
  const std::string bad_json = convert_with({{"task_names", "[\"a\", "}});
  EXPECT_NE(bad_json.find("metadata_props 'task_names' of an OmniAdapt export: invalid JSON"), std::string::npos)
      << bad_json;
  EXPECT_NE(convert_with({{"task_names", "[1, 2]"}}).find("expected a list of strings"), std::string::npos);
  EXPECT_NE(convert_with({{"image_size", "[240.5, 320]"}}).find("expected an integer"), std::string::npos);
  EXPECT_NE(convert_with({{"num_tasks", "two"}}).find("'num_tasks'"), std::string::npos);
  EXPECT_NE(convert_with({{"task_embeddings", "[[1, 2], [3]]"}}).find("equally long"), std::string::npos);
  EXPECT_NE(convert_with({{"image_mean", "[1] x"}}).find("after the value"), std::string::npos);
  EXPECT_NE(convert_with({{"task_names", "[\"\\ud800\"]"}}).find("surrogate"), std::string::npos);
  EXPECT_NE(convert_with({{"image_size", std::string(100, '[') + std::string(100, ']')}}).find("nest deeper"),
            std::string::npos);
}

}  // namespace
}  // namespace omni::testing
