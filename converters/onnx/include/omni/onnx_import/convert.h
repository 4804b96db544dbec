// ONNX -> graph::Graph. Reads an ONNX ModelProto (default-domain opsets 1..17) and builds our
// IR in its opset-17 form, shape-inferred and validated:
//
//   omni::onnx_import::ConvertOptions options;
//   options.input_shapes["images"] = {1, 3, 224, 224};   // only for inputs with dynamic dims
//   omni::graph::Graph g = omni::onnx_import::convert_file("policy.onnx", options);
//   omni::graph::write_model_file(g, "policy.omni");
//
// What the conversion does:
// - Initializers become constants; graph inputs that are also initializers are constants too
//   (their initializer is taken as the value). Graph inputs need static shapes: a dynamic dim
//   is an error naming the input unless ConvertOptions::input_shapes gives its shape.
//   Graph outputs and every value keep their ONNX names.
// - Tensor dtypes: float32, float16, bfloat16, int8, uint8, int32, int64, bool. float16 and
//   bfloat16 tensors keep their dtype (no silent conversion to float32; the ops decide what
//   they take). Other dtypes (double, string, uint16/32/64, int16, complex) are refused.
// - Each node follows the semantics of the op version its model's opset import resolves to
//   (ONNX's own schema registry answers that); older versions are rewritten into the opset-17
//   form our IR uses: Squeeze/Unsqueeze/ReduceSum `axes`, Split `split`, Slice `starts/ends/
//   axes`, Clip `min/max` and Dropout `ratio` attributes become constant inputs; Softmax /
//   LogSoftmax / Hardmax before 13 (which flatten to 2-D at `axis`) become Flatten, the op
//   over the last axis and a Reshape back when `axis` is not the last one. Legacy versions
//   with other semantics (e.g. Add-6's `broadcast`) are refused as unsupported.
// - Constant nodes become constants. Nodes of domain "ai.omni" are our own IR ops, taken as
//   they are; omniadapt::DABN (domain version 1) becomes our DABN op.
// - metadata_props are copied into the graph metadata: strings, or typed values for the known
//   keys of an OmniAdapt export (converters/onnx/README.md, "Metadata").
// - Everything unsupported is reported together: one UnsupportedError lists every op type
//   (with its version or domain when that is the reason) and the names of its nodes.
// - External-data tensors are read only from regular files inside the model's own folder
//   (no absolute paths, no `..`, no symlinks leading out), with offset/length checked against
//   the file; converting from bytes without a model folder refuses them.
// - The input is untrusted: a truncated or corrupted file, missing fields, data sizes that do
//   not match the dims, bad indices all give an omni::Error naming the problem.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>

#include <onnx/onnx_pb.h>

#include "omni/error.h"
#include "omni/graph/graph.h"

namespace omni::onnx_import {

// The newest default-domain opset the converter knows; newer models are refused.
inline constexpr int64_t kMaxOpset = 17;
// The domain of our own IR ops (fused ops and the like) inside an ONNX file.
inline constexpr const char* kOmniDomain = "ai.omni";

// Thrown for what the converter or our op set does not support (as opposed to a broken
// file): unknown ops, op versions, dtypes, attribute kinds, opsets.
class UnsupportedError : public Error {
 public:
  using Error::Error;
};

struct ConvertOptions {
  // Static shapes for graph inputs by name; they replace the declared shape (whose static
  // dims must agree). Naming an input the model does not have is an error.
  std::map<std::string, graph::Shape, std::less<>> input_shapes;
  // The folder external-data files are read from; empty: external data is refused.
  // convert_file sets it to the model file's folder.
  std::string model_dir;
};

// Parses a serialized ModelProto; omni::Error if the bytes are not one.
onnx::ModelProto parse_model(std::span<const std::byte> bytes);
// Reads and parses an ONNX file.
onnx::ModelProto read_model(const std::string& path);

// Converts a parsed model: builds the graph, folds the constant shape computations exporters
// emit (our shapes are static; this runs even when no optimization is asked for), infers and
// validates shapes, sets the metadata
// (producer "omni-convert", model_name, onnx_producer_name, onnx_producer_version,
// onnx_opset, onnx_ir_version, then the model's metadata_props).
graph::Graph convert_model(const onnx::ModelProto& model, const ConvertOptions& options = {});
// The first check of convert_model: throws UnsupportedError listing every unsupported op
// type with its nodes (no schema in our op set, a legacy version, another domain), or for
// an opset above kMaxOpset.
void check_ops_supported(const onnx::ModelProto& model);

// read_model + convert_model, with options.model_dir defaulting to the file's folder.
graph::Graph convert_file(const std::string& path, ConvertOptions options = {});

// One tensor of a TensorProto (an initializer, a test-data file, a tensor attribute).
struct Tensor {
  DType dtype = DType::kFloat32;
  graph::Shape shape;
  graph::TensorData data;  // byte_size(shape, dtype) bytes, bools normalized to 0/1
};
// Decodes raw_data, the typed data fields or external data (from inside `model_dir`, refused
// when it is empty). `what` names the tensor in error messages.
Tensor decode_tensor(const onnx::TensorProto& proto, const std::string& what, const std::string& model_dir = {});

// Our dtype for an ONNX TensorProto::DataType code; UnsupportedError naming `what` otherwise.
DType dtype_from_onnx(int32_t onnx_type, const std::string& what);
// The ONNX name of a TensorProto::DataType code ("FLOAT", "DOUBLE", ...; "code N" if unknown).
std::string onnx_dtype_name(int32_t onnx_type);

}  // namespace omni::onnx_import
