// .omni bytes -> Graph, trusting nothing in the bytes.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "model_generated.h"
#include "omni/error.h"
#include "omni/graph/model_file.h"

namespace omni::graph {

namespace {

// A vector's elements, copied out byte for byte. The verifier checks that a vector lies in the
// buffer and that its length is 4-byte aligned, not that 8-byte elements are 8-byte aligned: a
// hostile file can place an int64 or double vector at 4 mod 8, and reading that through typed
// pointers (the vector's iterator) is undefined behaviour. (Little-endian hosts, as flatbuffers'.)
template <typename T>
std::vector<T> copy_out(const flatbuffers::Vector<T>& v) {
  std::vector<T> out(v.size());
  if (!out.empty()) std::memcpy(out.data(), v.Data(), out.size() * sizeof(T));
  return out;
}

constexpr size_t kMaxRank = 16;

class Reader {
 public:
  Reader(std::shared_ptr<const void> owner, std::span<const std::byte> bytes, const fb::Model& model, size_t data_start,
         Backing backing)
      : owner_(std::move(owner)), bytes_(bytes), model_(model), data_start_(data_start), backing_(backing) {}

  Graph read() {
    Graph g;
    const fb::Graph& fg = *model_.graph();
    if (fg.values()) {
      for (flatbuffers::uoffset_t i = 0; i < fg.values()->size(); ++i) g.values.push_back(read_value(*fg.values()->Get(i), i));
    }
    const auto num_values = static_cast<int64_t>(g.values.size());
    auto ids = [&](const flatbuffers::Vector<int32_t>* v, const std::string& where, bool allow_missing) {
      std::vector<ValueId> out;
      if (!v) return out;
      for (int32_t id : *v) {
        check((allow_missing && id == kNoValue) || (id >= 0 && id < num_values),
              where + ": value index " + std::to_string(id) + " is out of range");
        out.push_back(id);
      }
      return out;
    };
    if (fg.nodes()) {
      for (flatbuffers::uoffset_t i = 0; i < fg.nodes()->size(); ++i) {
        const fb::Node& fn = *fg.nodes()->Get(i);
        Node n;
        n.op = fn.op()->str();
        n.name = fn.name() ? fn.name()->str() : "node_" + std::to_string(i);
        n.inputs = ids(fn.inputs(), n.label(), true);
        n.outputs = ids(fn.outputs(), n.label(), false);
        if (fn.attributes()) {
          for (const fb::Attribute* a : *fn.attributes()) {
            check(!n.attrs.count(a->name()->str()), n.label() + ": attribute '" + a->name()->str() + "' appears twice");
            n.attrs.emplace(a->name()->str(), read_attribute(*a, n.label()));
          }
        }
        n.precision = static_cast<DType>(fn.precision());
        check(n.precision == DType::kFloat32 || n.precision == DType::kBFloat16 || n.precision == DType::kInt8,
              n.label() + ": precision " + std::to_string(static_cast<int>(fn.precision())) +
                  " is not one a node may have (float32, bfloat16 or int8)");
        g.nodes.push_back(std::move(n));
      }
    }
    g.inputs = ids(fg.inputs(), "graph inputs", false);
    g.outputs = ids(fg.outputs(), "graph outputs", false);
    if (model_.metadata()) {
      for (const fb::MetaEntry* m : *model_.metadata()) g.metadata[m->key()->str()] = read_meta(*m);
    }
    return g;
  }

 private:
  Shape read_shape(const flatbuffers::Vector<int64_t>* dims, const std::string& where) {
    Shape shape;
    if (!dims) return shape;
    check(dims->size() <= kMaxRank, where + ": rank " + std::to_string(dims->size()) + " is above " + std::to_string(kMaxRank));
    shape = copy_out(*dims);
    try {
      numel(shape);
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
    return shape;
  }

  DType read_dtype(fb::DType t, const std::string& where) {
    auto d = dtype_from_code(static_cast<uint32_t>(t));
    check(d.has_value(), where + ": unknown dtype code " + std::to_string(static_cast<int>(t)));
    return *d;
  }

  TensorData read_data(const fb::DataRef& ref, DType dtype, const Shape& shape, const std::string& where) {
    const uint64_t data_size = model_.data_size();
    check(ref.offset() % kTensorAlignment == 0, where + ": data offset " + std::to_string(ref.offset()) + " is not 64-byte aligned");
    check(ref.offset() <= data_size && ref.size() <= data_size - ref.offset(),
          where + ": data [" + std::to_string(ref.offset()) + ", +" + std::to_string(ref.size()) +
              ") lies outside the data section of " + std::to_string(data_size) + " bytes");
    check(ref.size() == byte_size(shape, dtype), where + ": holds " + std::to_string(ref.size()) + " bytes but " +
                                                     std::string(dtype_name(dtype)) + to_string(shape) + " needs " +
                                                     std::to_string(byte_size(shape, dtype)));
    return TensorData(owner_, bytes_.data() + data_start_ + ref.offset(), ref.size(), backing_);
  }

  Value read_value(const fb::Value& fv, size_t index) {
    Value v;
    v.name = fv.name()->str();
    const std::string where = "value " + std::to_string(index) + " '" + v.name + "'";
    v.dtype = read_dtype(fv.dtype(), where);
    v.shape = read_shape(fv.shape(), where);
    if (fv.stored() == fb::DType::Invalid) {
      if (fv.constant()) v.constant = read_data(*fv.constant(), v.dtype, v.shape, where);
      return v;
    }
    check(fv.stored() == fb::DType::BFloat16 && v.dtype == DType::kFloat32 && fv.constant(),
          where + ": stored as dtype code " + std::to_string(static_cast<int>(fv.stored())) +
              ", where only a float32 constant may be stored otherwise (as bfloat16)");
    const TensorData halves = read_data(*fv.constant(), DType::kBFloat16, v.shape, where);
    v.constant = TensorData::bf16_alias(owner_, halves.data(), halves.size() / sizeof(uint16_t), backing_);
    return v;
  }

  AttrValue read_attribute(const fb::Attribute& a, const std::string& node) {
    const std::string where = node + ": attribute '" + a.name()->str() + "'";
    auto need = [&](const void* field) { check(field != nullptr, where + ": its value is missing"); };
    switch (a.type()) {
      case fb::AttrType::Int: return a.i();
      case fb::AttrType::Float: return a.f();
      case fb::AttrType::String: need(a.s()); return a.s()->str();
      case fb::AttrType::Ints: need(a.ints()); return copy_out(*a.ints());
      case fb::AttrType::Floats: need(a.floats()); return copy_out(*a.floats());
      case fb::AttrType::Strings: {
        need(a.strings());
        std::vector<std::string> out;
        for (const auto* s : *a.strings()) out.push_back(s->str());
        return out;
      }
      case fb::AttrType::Tensor: {
        need(a.tensor());
        need(a.tensor()->data());
        TensorAttr t;
        t.dtype = read_dtype(a.tensor()->dtype(), where);
        t.shape = read_shape(a.tensor()->shape(), where);
        t.data = read_data(*a.tensor()->data(), t.dtype, t.shape, where);
        return t;
      }
    }
    throw Error(where + ": unknown attribute type code " + std::to_string(static_cast<int>(a.type())));
  }

  MetaValue read_meta(const fb::MetaEntry& m) {
    const std::string where = "metadata '" + m.key()->str() + "'";
    auto need = [&](const void* field) { check(field != nullptr, where + ": its value is missing"); };
    switch (m.type()) {
      case fb::MetaType::Int: return m.i();
      case fb::MetaType::Float: return m.f();
      case fb::MetaType::String: need(m.s()); return m.s()->str();
      case fb::MetaType::Ints: need(m.ints()); return copy_out(*m.ints());
      case fb::MetaType::Floats: need(m.floats()); return copy_out(*m.floats());
      case fb::MetaType::Strings: {
        need(m.strings());
        std::vector<std::string> out;
        for (const auto* s : *m.strings()) out.push_back(s->str());
        return out;
      }
    }
    throw Error(where + ": unknown metadata type code " + std::to_string(static_cast<int>(m.type())));
  }

  std::shared_ptr<const void> owner_;
  std::span<const std::byte> bytes_;
  const fb::Model& model_;
  size_t data_start_;
  Backing backing_;
};

// The data section's CRC-32. In a file mapping, 4 MiB at a time, each dropped from memory once
// summed: loading does not hold the whole file (the kernels' prepare reads each weight back).
uint32_t data_crc32(const std::byte* data, size_t size, Backing backing) {
  constexpr size_t kChunk = size_t{4} << 20;
  uLong crc = crc32_z(0, nullptr, 0);
  for (size_t at = 0; at < size; at += kChunk) {
    const size_t n = std::min(kChunk, size - at);
    crc = crc32_z(crc, reinterpret_cast<const Bytef*>(data + at), n);
    if (backing == Backing::kFileMapping) TensorData::release_file_pages(data + at, n);
  }
  return static_cast<uint32_t>(crc);
}

Graph parse(std::shared_ptr<const void> owner, std::span<const std::byte> bytes, Backing backing) {
  check(bytes.size() >= 8, "not an OminiAdapt model file: only " + std::to_string(bytes.size()) + " bytes");
  uint32_t fb_size = 0;
  std::memcpy(&fb_size, bytes.data(), sizeof fb_size);
  check(fb_size <= bytes.size() - sizeof fb_size,
        "truncated model file: its header announces " + std::to_string(fb_size) + " bytes of graph, the file has " +
            std::to_string(bytes.size()));
  const auto* base = reinterpret_cast<const uint8_t*>(bytes.data());
  check(flatbuffers::BufferHasIdentifier(base, fb::ModelIdentifier(), /*size_prefixed=*/true),
        "not an OminiAdapt model file (identifier 'OMNI' missing)");
  flatbuffers::Verifier verifier(base, sizeof fb_size + fb_size, /*max_depth=*/64, /*max_tables=*/10'000'000);
  check(fb::VerifySizePrefixedModelBuffer(verifier), "corrupt model file: the graph section fails verification");
  const fb::Model& model = *fb::GetSizePrefixedModel(base);
  check(model.format_version() >= 1 && model.format_version() <= kModelFormatVersion,
        "unsupported model format version " + std::to_string(model.format_version()) +
            " (this build reads versions 1 to " + std::to_string(kModelFormatVersion) + ")");

  const size_t data_start = (sizeof fb_size + fb_size + kTensorAlignment - 1) / kTensorAlignment * kTensorAlignment;
  check(data_start <= bytes.size() && model.data_size() == bytes.size() - data_start,
        "truncated or padded model file: the data section should hold " + std::to_string(model.data_size()) +
            " bytes, the file has " + std::to_string(bytes.size() > data_start ? bytes.size() - data_start : 0));
  check(reinterpret_cast<uintptr_t>(bytes.data() + data_start) % kTensorAlignment == 0,
        "model bytes are not 64-byte aligned in memory");
  const uint32_t crc = data_crc32(bytes.data() + data_start, model.data_size(), backing);
  check(crc == model.data_crc32(), "corrupt model file: the data section's checksum does not match");

  Graph g = Reader(std::move(owner), bytes, model, data_start, backing).read();
  infer_shapes(g, ExistingShapes::kMustMatch);
  return g;
}

}  // namespace

Graph parse_model(std::shared_ptr<const void> owner, std::span<const std::byte> bytes) {
  return parse(std::move(owner), bytes, Backing::kMemory);
}

Graph read_model_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  check(fd >= 0, "cannot open model file '" + path + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw Error("'" + path + "' is not a regular file");
  }
  const size_t size = static_cast<size_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    throw Error("model file '" + path + "' is empty");
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  check(map != MAP_FAILED, "cannot map model file '" + path + "': " + std::strerror(errno));
  std::shared_ptr<const void> owner(map, [size](const void* p) { ::munmap(const_cast<void*>(p), size); });
  try {
    return parse(owner, std::span(static_cast<const std::byte*>(map), size), Backing::kFileMapping);
  } catch (const Error& e) {
    throw Error("'" + path + "': " + e.what());
  }
}

}  // namespace omni::graph
