// Graph -> .omni bytes -> file.
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>

#include "model_generated.h"
#include "omni/durable_file.h"
#include "omni/error.h"
#include "omni/graph/model_file.h"

namespace omni::graph {

namespace {

size_t align_up(size_t n, size_t a) { return (n + a - 1) / a * a; }

// Lays tensors into the data section at aligned offsets.
class DataSection {
 public:
  // The bytes as stored: a bfloat16-stored constant's halves (TensorData::bf16_bytes).
  fb::DataRef add(const TensorData& data) {
    const size_t size = stored(data).size();
    offset_ = align_up(offset_, kTensorAlignment);
    chunks_.push_back({offset_, data});
    const fb::DataRef ref(offset_, size);
    offset_ += size;
    return ref;
  }
  size_t size() const { return align_up(offset_, kTensorAlignment); }
  void copy_into(std::byte* dst) const {
    for (const auto& [offset, data] : chunks_) {
      const std::span<const std::byte> bytes = stored(data);
      if (!bytes.empty()) std::memcpy(dst + offset, bytes.data(), bytes.size());
    }
  }

 private:
  size_t offset_ = 0;
  static std::span<const std::byte> stored(const TensorData& data) {
    return data.stored_as_bf16() ? data.bf16_bytes() : std::span<const std::byte>(data.data(), data.size());
  }

  std::vector<std::pair<size_t, TensorData>> chunks_;  // TensorData shares its bytes: no copy
};

flatbuffers::Offset<fb::Attribute> write_attribute(flatbuffers::FlatBufferBuilder& b, const std::string& name,
                                                   const AttrValue& value, DataSection& data) {
  auto key = b.CreateString(name);
  flatbuffers::Offset<flatbuffers::String> s;
  flatbuffers::Offset<flatbuffers::Vector<int64_t>> ints;
  flatbuffers::Offset<flatbuffers::Vector<float>> floats;
  flatbuffers::Offset<flatbuffers::Vector<flatbuffers::Offset<flatbuffers::String>>> strings;
  flatbuffers::Offset<fb::Tensor> tensor;
  int64_t i = 0;
  float f = 0;
  switch (type_of(value)) {
    case AttrType::kInt: i = std::get<int64_t>(value); break;
    case AttrType::kFloat: f = std::get<float>(value); break;
    case AttrType::kString: s = b.CreateString(std::get<std::string>(value)); break;
    case AttrType::kInts: ints = b.CreateVector(std::get<std::vector<int64_t>>(value)); break;
    case AttrType::kFloats: floats = b.CreateVector(std::get<std::vector<float>>(value)); break;
    case AttrType::kStrings: strings = b.CreateVectorOfStrings(std::get<std::vector<std::string>>(value)); break;
    case AttrType::kTensor: {
      const TensorAttr& t = std::get<TensorAttr>(value);
      const fb::DataRef ref = data.add(t.data);
      tensor = fb::CreateTensor(b, static_cast<fb::DType>(t.dtype), b.CreateVector(t.shape), &ref);
      break;
    }
  }
  return fb::CreateAttribute(b, key, static_cast<fb::AttrType>(type_of(value)), i, f, s, ints, floats, strings, tensor);
}

flatbuffers::Offset<fb::MetaEntry> write_meta(flatbuffers::FlatBufferBuilder& b, const std::string& key,
                                              const MetaValue& value) {
  auto k = b.CreateString(key);
  flatbuffers::Offset<flatbuffers::String> s;
  flatbuffers::Offset<flatbuffers::Vector<int64_t>> ints;
  flatbuffers::Offset<flatbuffers::Vector<double>> floats;
  flatbuffers::Offset<flatbuffers::Vector<flatbuffers::Offset<flatbuffers::String>>> strings;
  int64_t i = 0;
  double f = 0;
  switch (value.index()) {
    case 0: i = std::get<int64_t>(value); break;
    case 1: f = std::get<double>(value); break;
    case 2: s = b.CreateString(std::get<std::string>(value)); break;
    case 3: ints = b.CreateVector(std::get<std::vector<int64_t>>(value)); break;
    case 4: floats = b.CreateVector(std::get<std::vector<double>>(value)); break;
    case 5: strings = b.CreateVectorOfStrings(std::get<std::vector<std::string>>(value)); break;
  }
  return fb::CreateMetaEntry(b, k, static_cast<fb::MetaType>(value.index()), i, f, s, ints, floats, strings);
}

}  // namespace

std::vector<std::byte> serialize_model(const Graph& graph) {
  flatbuffers::FlatBufferBuilder b(1 << 16);
  DataSection data;

  std::vector<flatbuffers::Offset<fb::Value>> values;
  uint32_t version = 1;
  for (const Value& v : graph.values) {
    auto name = b.CreateString(v.name);
    auto shape = b.CreateVector(v.shape);
    fb::DataRef ref;
    if (v.is_constant()) ref = data.add(*v.constant);
    const bool bf16 = v.is_constant() && v.constant->stored_as_bf16();
    check(!bf16 || v.dtype == DType::kFloat32,
          "value '" + v.name + "': only a float32 constant can be stored as bfloat16");
    values.push_back(fb::CreateValue(b, name, static_cast<fb::DType>(v.dtype), shape, v.is_constant() ? &ref : nullptr,
                                     bf16 ? fb::DType::BFloat16 : fb::DType::Invalid));
    if (bf16) version = 2;
  }
  std::vector<flatbuffers::Offset<fb::Node>> nodes;
  for (const Node& n : graph.nodes) {
    std::vector<flatbuffers::Offset<fb::Attribute>> attrs;
    for (const auto& [key, value] : n.attrs) attrs.push_back(write_attribute(b, key, value, data));
    nodes.push_back(fb::CreateNode(b, b.CreateString(n.op), b.CreateString(n.name), b.CreateVector(n.inputs),
                                   b.CreateVector(n.outputs), b.CreateVector(attrs),
                                   static_cast<fb::DType>(n.precision)));
  }
  auto fb_graph = fb::CreateGraph(b, b.CreateVector(values), b.CreateVector(nodes), b.CreateVector(graph.inputs),
                                  b.CreateVector(graph.outputs));
  std::vector<flatbuffers::Offset<fb::MetaEntry>> meta;
  for (const auto& [key, value] : graph.metadata) meta.push_back(write_meta(b, key, value));

  std::vector<std::byte> section(data.size());
  data.copy_into(section.data());
  const uint32_t crc = static_cast<uint32_t>(
      crc32_z(crc32_z(0, nullptr, 0), reinterpret_cast<const Bytef*>(section.data()), section.size()));

  auto model = fb::CreateModel(b, version, b.CreateVector(meta), fb_graph, section.size(), crc);
  fb::FinishSizePrefixedModelBuffer(b, model);

  const size_t data_start = align_up(b.GetSize(), kTensorAlignment);
  std::vector<std::byte> file(data_start + section.size());
  std::memcpy(file.data(), b.GetBufferPointer(), b.GetSize());
  if (!section.empty()) std::memcpy(file.data() + data_start, section.data(), section.size());
  return file;
}

void write_model_file(const Graph& graph, const std::string& path) {
  const std::vector<std::byte> bytes = serialize_model(graph);
  write_file_durably(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace omni::graph
