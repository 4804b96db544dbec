// Model-file round trip, and the loader's rejection of truncated, corrupted and hand-crafted
// hostile files.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "model_generated.h"
#include "omni/error.h"
#include "omni/graph/model_file.h"
#include "omni/graph/op_schema.h"
#include "temp_path.h"

namespace omni::graph {
namespace {

// A test-only op that carries one attribute of every kind.
OMNI_REGISTER_OP(test_all_attributes,
                 {.op = "TestAllAttributes",
                  .attrs = {{"i", AttrType::kInt}, {"f", AttrType::kFloat}, {"s", AttrType::kString},
                            {"ints", AttrType::kInts}, {"floats", AttrType::kFloats},
                            {"strings", AttrType::kStrings}, {"t", AttrType::kTensor}},
                  .infer = infer_same_as_input0});

Graph sample_graph() {
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {1, 3});
  const std::vector<float> w = {1.5f, -2.0f, 3.25f};
  const std::vector<int64_t> idx = {7, -8};
  g.add_constant<float>("w", {3}, w);
  g.add_constant<int64_t>("idx", {2}, idx);
  const ValueId a = g.add_value("a", DType::kFloat32, {});
  const ValueId b = g.add_value("b", DType::kFloat32, {});
  const std::vector<int32_t> tvals = {4, 5, 6, 7};
  Attributes attrs = {{"i", int64_t{-42}},
                      {"f", 0.25f},
                      {"s", std::string("same")},
                      {"ints", std::vector<int64_t>{1, 2, 3}},
                      {"floats", std::vector<float>{0.5f, -1.0f}},
                      {"strings", std::vector<std::string>{"a", "bc"}},
                      {"t", TensorAttr{DType::kInt32, {2, 2}, TensorData::copy_of<int32_t>(tvals)}}};
  g.add_node("TestAllAttributes", {x}, {a}, attrs, "attrs");
  g.add_node("Relu", {a}, {b}, {}, "relu");
  g.outputs = {b};
  g.metadata = {{"producer", std::string("test")},
                {"chunk_size", int64_t{50}},
                {"eps", 1e-5},
                {"ints", std::vector<int64_t>{1, 2}},
                {"mean", std::vector<double>{0.1, 0.2}},
                {"cameras", std::vector<std::string>{"head", "chest", "wrist"}}};
  infer_shapes(g);
  return g;
}

// Parses bytes from a 64-byte aligned copy, as an mmap would present them.
Graph parse_bytes(const std::vector<std::byte>& bytes) {
  TensorData copy = TensorData::copy_bytes(bytes.data(), bytes.size());
  auto owner = std::make_shared<TensorData>(copy);
  return parse_model(owner, std::span(copy.data(), copy.size()));
}

std::string error_of(const std::vector<std::byte>& bytes) {
  try {
    parse_bytes(bytes);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ModelFile, RoundTripsValuesAttributesAndMetadata) {
  Graph g = sample_graph();
  g.nodes[0].precision = DType::kBFloat16;
  const Graph r = parse_bytes(serialize_model(g));
  ASSERT_EQ(r.values.size(), g.values.size());
  for (size_t i = 0; i < g.values.size(); ++i) {
    EXPECT_EQ(r.values[i].name, g.values[i].name);
    EXPECT_EQ(r.values[i].dtype, g.values[i].dtype);
    EXPECT_EQ(r.values[i].shape, g.values[i].shape);
    ASSERT_EQ(r.values[i].is_constant(), g.values[i].is_constant());
    if (g.values[i].is_constant()) {
      ASSERT_EQ(r.values[i].constant->size(), g.values[i].constant->size());
      EXPECT_EQ(0, std::memcmp(r.values[i].constant->data(), g.values[i].constant->data(), g.values[i].constant->size()));
      EXPECT_EQ(reinterpret_cast<uintptr_t>(r.values[i].constant->data()) % kTensorAlignment, 0u);
    }
  }
  ASSERT_EQ(r.nodes.size(), 2u);
  EXPECT_EQ(r.nodes[0].op, "TestAllAttributes");
  EXPECT_EQ(r.nodes[0].name, "attrs");
  EXPECT_EQ(r.nodes[0].inputs, g.nodes[0].inputs);
  EXPECT_EQ(r.nodes[0].outputs, g.nodes[0].outputs);
  EXPECT_EQ(r.nodes[0].precision, DType::kBFloat16);
  EXPECT_EQ(r.nodes[1].precision, DType::kFloat32);  // the default, not written
  EXPECT_EQ(r.nodes[0].attr_int("i", 0), -42);
  EXPECT_EQ(r.nodes[0].attr_float("f", 0), 0.25f);
  EXPECT_EQ(r.nodes[0].attr_string("s", ""), "same");
  EXPECT_EQ(r.nodes[0].attr_ints("ints"), (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(r.nodes[0].attr_floats("floats"), (std::vector<float>{0.5f, -1.0f}));
  EXPECT_EQ(std::get<std::vector<std::string>>(*r.nodes[0].find_attr("strings")), (std::vector<std::string>{"a", "bc"}));
  const auto& t = std::get<TensorAttr>(*r.nodes[0].find_attr("t"));
  EXPECT_EQ(t.dtype, DType::kInt32);
  EXPECT_EQ(t.shape, (Shape{2, 2}));
  EXPECT_EQ(t.data.as<int32_t>()[3], 7);
  EXPECT_EQ(r.inputs, g.inputs);
  EXPECT_EQ(r.outputs, g.outputs);
  EXPECT_EQ(r.metadata, g.metadata);
}

TEST(ModelFile, WritesAtomicallyAndReadsBackThroughMmap) {
  const std::string path = omni::testing::temp_path("roundtrip.omni");
  write_model_file(sample_graph(), path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const Graph r = read_model_file(path);
  EXPECT_EQ(r.value(r.find_value("w")).constant->as<float>()[2], 3.25f);
  std::filesystem::remove(path);
}

TEST(ModelFile, WriteToAnImpossiblePathLeavesNothing) {
  EXPECT_THROW(write_model_file(sample_graph(), "/nonexistent-dir/x.omni"), Error);
  EXPECT_FALSE(std::filesystem::exists("/nonexistent-dir/x.omni"));
}

TEST(ModelLoader, RejectsMissingEmptyAndNonRegularFiles) {
  EXPECT_THROW(read_model_file("/nonexistent.omni"), Error);
  EXPECT_THROW(read_model_file("/tmp"), Error);
  const std::string empty = omni::testing::temp_path("empty.omni");
  std::fclose(std::fopen(empty.c_str(), "wb"));
  EXPECT_THROW(read_model_file(empty), Error);
  std::filesystem::remove(empty);
}

TEST(ModelLoader, RejectsEveryTruncation) {
  const std::vector<std::byte> bytes = serialize_model(sample_graph());
  for (size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::byte> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_NE(error_of(cut), "") << "a file cut to " << n << " of " << bytes.size() << " bytes was accepted";
  }
}

TEST(ModelLoader, RejectsTrailingBytes) {
  std::vector<std::byte> bytes = serialize_model(sample_graph());
  bytes.resize(bytes.size() + 64);
  EXPECT_NE(error_of(bytes).find("truncated or padded"), std::string::npos);
}

TEST(ModelLoader, SurvivesRandomBitFlips) {
  const std::vector<std::byte> bytes = serialize_model(sample_graph());
  std::mt19937 rng(1234);
  int rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::byte> bad = bytes;
    const int flips = 1 + trial % 4;
    for (int f = 0; f < flips; ++f) {
      const size_t at = rng() % bad.size();
      bad[at] ^= static_cast<std::byte>(1u << (rng() % 8));
    }
    if (!error_of(bad).empty()) ++rejected;  // accepted is fine too (e.g. a renamed value): no crash
  }
  EXPECT_GT(rejected, 1500);
}

TEST(ModelLoader, RejectsAWrongIdentifier) {
  std::vector<std::byte> bytes = serialize_model(sample_graph());
  bytes[8] = std::byte{'X'};
  EXPECT_NE(error_of(bytes).find("identifier"), std::string::npos);
}

TEST(ModelLoader, RejectsCorruptedWeights) {
  std::vector<std::byte> bytes = serialize_model(sample_graph());
  bytes[bytes.size() - 64] ^= std::byte{0x10};  // the first byte of the data section's last tensor slot
  EXPECT_NE(error_of(bytes).find("checksum"), std::string::npos);
}

TEST(ModelLoader, RejectsGraphsThatDoNotValidate) {
  Graph g = sample_graph();
  g.nodes[1].inputs = {1000};
  EXPECT_NE(error_of(serialize_model(g)).find("out of range"), std::string::npos);
  g = sample_graph();
  g.nodes[1].op = "Evil";
  EXPECT_NE(error_of(serialize_model(g)).find("unsupported op type 'Evil'"), std::string::npos);
  g = sample_graph();
  g.value(g.nodes[1].outputs[0]).shape = {9, 9};  // stored shape disagrees with inference
  EXPECT_NE(error_of(serialize_model(g)).find("is stored as"), std::string::npos);
  g = sample_graph();
  g.value(g.inputs[0]).shape = {int64_t{1} << 40, int64_t{1} << 40};
  EXPECT_NE(error_of(serialize_model(g)).find("too many elements"), std::string::npos);
  g = sample_graph();
  g.value(g.inputs[0]).shape = Shape(17, 1);
  EXPECT_NE(error_of(serialize_model(g)).find("rank 17"), std::string::npos);
}

uint32_t format_version_of(const std::vector<std::byte>& bytes) {
  return fb::GetSizePrefixedModel(bytes.data())->format_version();
}

TEST(ModelFile, StoresBf16ConstantsAsTheirHalvesInFormatVersion2) {
  Graph g = sample_graph();
  EXPECT_EQ(format_version_of(serialize_model(g)), 1u) << "a file without bfloat16 constants stays version 1";
  // 1.5, -2, 3.25 as bfloat16: exactly representable.
  const std::vector<uint16_t> halves = {0x3fc0, 0xc000, 0x4050};
  g.value(g.find_value("w")).constant = TensorData::bf16_copy_of(halves);
  const std::vector<std::byte> bytes = serialize_model(g);
  EXPECT_EQ(format_version_of(bytes), 2u);

  const Graph back = parse_bytes(bytes);
  const TensorData& w = *back.value(back.find_value("w")).constant;
  ASSERT_TRUE(w.stored_as_bf16());
  EXPECT_EQ(w.size(), 3 * sizeof(float));
  ASSERT_EQ(w.bf16_bytes().size(), halves.size() * sizeof(uint16_t));
  EXPECT_EQ(std::memcmp(w.bf16_bytes().data(), halves.data(), w.bf16_bytes().size()), 0);
  EXPECT_FALSE(w.widened());
  EXPECT_EQ(std::vector<float>(w.as<float>(), w.as<float>() + 3), (std::vector<float>{1.5f, -2.0f, 3.25f}));
  EXPECT_TRUE(w.widened());
  EXPECT_FALSE(back.value(back.find_value("idx")).constant->stored_as_bf16());
  EXPECT_EQ(serialize_model(back), bytes) << "written again, the same file";
}

// Hand-crafts a file with one constant value whose fields the test chooses.
struct Craft {
  uint32_t version = kModelFormatVersion;
  uint8_t dtype = 1;
  fb::DType stored = fb::DType::Invalid;
  std::vector<int64_t> shape = {4};
  uint64_t offset = 0;
  uint64_t size = 16;
  uint64_t data_size = 64;
  bool good_crc = true;

  std::vector<std::byte> bytes() const {
    flatbuffers::FlatBufferBuilder b;
    const fb::DataRef ref(offset, size);
    auto value =
        fb::CreateValue(b, b.CreateString("c"), static_cast<fb::DType>(dtype), b.CreateVector(shape), &ref, stored);
    std::vector<flatbuffers::Offset<fb::Value>> values = {value};
    std::vector<int32_t> outputs = {0};
    auto graph = fb::CreateGraph(b, b.CreateVector(values), 0, 0, b.CreateVector(outputs));
    std::vector<std::byte> data(data_size, std::byte{0});
    const uint32_t crc = static_cast<uint32_t>(crc32_z(0, reinterpret_cast<const Bytef*>(data.data()), data.size()));
    fb::FinishSizePrefixedModelBuffer(b, fb::CreateModel(b, version, 0, graph, data_size, good_crc ? crc : crc + 1));
    const size_t start = (b.GetSize() + 63) / 64 * 64;
    std::vector<std::byte> file(start + data_size, std::byte{0});
    std::memcpy(file.data(), b.GetBufferPointer(), b.GetSize());
    return file;
  }
};

TEST(ModelLoader, RejectsANodePrecisionNoKernelHas) {
  Graph g = sample_graph();
  g.nodes[1].precision = DType::kUInt8;
  EXPECT_NE(error_of(serialize_model(g)).find("Relu 'relu': precision 5 is not one a node may have"), std::string::npos)
      << error_of(serialize_model(g));
}

TEST(ModelLoader, AcceptsAWellCraftedFile) {
  const Graph g = parse_bytes(Craft{}.bytes());
  EXPECT_EQ(g.values[0].shape, (Shape{4}));
  EXPECT_FALSE(g.values[0].constant->stored_as_bf16());
  Craft c;
  c.version = 1;
  EXPECT_EQ(parse_bytes(c.bytes()).values[0].shape, (Shape{4})) << "version 1 is read too";
  c = Craft{};
  c.stored = fb::DType::BFloat16;
  c.size = 8;
  const Graph bf16 = parse_bytes(c.bytes());
  EXPECT_TRUE(bf16.values[0].constant->stored_as_bf16());
  EXPECT_EQ(bf16.values[0].constant->size(), 16u);
}

TEST(ModelLoader, RejectsHandCraftedBadFields) {
  auto expect = [](const Craft& c, const std::string& fragment) {
    const std::string e = error_of(c.bytes());
    EXPECT_NE(e.find(fragment), std::string::npos) << "got: '" << e << "', wanted: '" << fragment << "'";
  };
  Craft c;
  c.version = kModelFormatVersion + 1;
  expect(c, "unsupported model format version 3 (this build reads versions 1 to 2)");
  c.version = 0;
  expect(c, "unsupported model format version 0");
  c = Craft{};
  c.stored = fb::DType::BFloat16;
  expect(c, "holds 16 bytes but bfloat16[4] needs 8");
  c.size = 8;
  c.dtype = 7;  // int64
  expect(c, "stored as dtype code 3, where only a float32 constant may be stored otherwise (as bfloat16)");
  c = Craft{};
  c.stored = fb::DType::Float16;
  expect(c, "stored as dtype code 2");
  c = Craft{};
  c.dtype = 99;
  expect(c, "unknown dtype code 99");
  c = Craft{};
  c.offset = 8;
  expect(c, "not 64-byte aligned");
  c = Craft{};
  c.offset = 64;
  expect(c, "outside the data section");
  c = Craft{};
  c.size = UINT64_MAX;
  expect(c, "outside the data section");
  c = Craft{};
  c.size = 12;
  expect(c, "holds 12 bytes but float32[4] needs 16");
  c = Craft{};
  c.shape = {-4};
  expect(c, "negative dimension");
  c = Craft{};
  c.good_crc = false;
  expect(c, "checksum");
}

}  // namespace
}  // namespace omni::graph
