// Small ONNX models built in C++ with the ONNX protobuf classes, for the converter tests.
//
//   OnnxModel m(13);                                   // default-domain opset 13
//   m.input("x", onnx::TensorProto::FLOAT, {2, 3});
//   auto& n = m.node("Squeeze", {"x"}, {"y"});
//   attr_ints(n, "axes", {0});
//   m.output("y");
//   omni::graph::Graph g = omni::onnx_import::convert_model(m.proto);
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <onnx/onnx_pb.h>

namespace omni::testing {

struct OnnxModel {
  onnx::ModelProto proto;

  explicit OnnxModel(int64_t opset = 17, const std::string& graph_name = "test_graph") {
    proto.set_ir_version(8);
    proto.set_producer_name("onnx-builder");
    proto.set_producer_version("1.0");
    auto* import = proto.add_opset_import();
    import->set_domain("");
    import->set_version(opset);
    proto.mutable_graph()->set_name(graph_name);
  }

  onnx::GraphProto& graph() { return *proto.mutable_graph(); }

  // dims: -1 is a dynamic dim (dim_param "N").
  OnnxModel& input(const std::string& name, int32_t elem_type, const std::vector<int64_t>& dims) {
    auto* tensor = graph().add_input();
    tensor->set_name(name);
    auto* type = tensor->mutable_type()->mutable_tensor_type();
    type->set_elem_type(elem_type);
    auto* shape = type->mutable_shape();
    for (int64_t d : dims) {
      auto* dim = shape->add_dim();
      if (d < 0) {
        dim->set_dim_param("N");
      } else {
        dim->set_dim_value(d);
      }
    }
    return *this;
  }

  OnnxModel& output(const std::string& name) {
    graph().add_output()->set_name(name);
    return *this;
  }

  onnx::NodeProto& node(const std::string& op, const std::vector<std::string>& inputs,
                        const std::vector<std::string>& outputs, const std::string& name = "") {
    auto* n = graph().add_node();
    n->set_op_type(op);
    n->set_name(name);
    for (const auto& i : inputs) n->add_input(i);
    for (const auto& o : outputs) n->add_output(o);
    return *n;
  }

  onnx::TensorProto& initializer(const std::string& name) {
    auto* t = graph().add_initializer();
    t->set_name(name);
    return *t;
  }

  std::string bytes() const { return proto.SerializeAsString(); }
};

inline void set_dims(onnx::TensorProto& t, const std::vector<int64_t>& dims) {
  t.clear_dims();
  for (int64_t d : dims) t.add_dims(d);
}

// A tensor with its elements in raw_data.
template <typename T>
void set_raw(onnx::TensorProto& t, int32_t elem_type, const std::vector<int64_t>& dims, const std::vector<T>& values) {
  t.set_data_type(elem_type);
  set_dims(t, dims);
  std::string raw(values.size() * sizeof(T), '\0');
  if (!values.empty()) std::memcpy(raw.data(), values.data(), raw.size());
  t.set_raw_data(raw);
}

inline void set_floats(onnx::TensorProto& t, const std::vector<int64_t>& dims, const std::vector<float>& values) {
  t.set_data_type(onnx::TensorProto::FLOAT);
  set_dims(t, dims);
  for (float v : values) t.add_float_data(v);
}

inline void set_int64s(onnx::TensorProto& t, const std::vector<int64_t>& dims, const std::vector<int64_t>& values) {
  t.set_data_type(onnx::TensorProto::INT64);
  set_dims(t, dims);
  for (int64_t v : values) t.add_int64_data(v);
}

// int32_data holds int32, int8, uint8, bool and the bits of float16/bfloat16.
inline void set_int32s(onnx::TensorProto& t, int32_t elem_type, const std::vector<int64_t>& dims,
                       const std::vector<int32_t>& values) {
  t.set_data_type(elem_type);
  set_dims(t, dims);
  for (int32_t v : values) t.add_int32_data(v);
}

inline onnx::AttributeProto& add_attr(onnx::NodeProto& n, const std::string& name, onnx::AttributeProto::AttributeType type) {
  auto* a = n.add_attribute();
  a->set_name(name);
  a->set_type(type);
  return *a;
}
inline void attr_int(onnx::NodeProto& n, const std::string& name, int64_t v) { add_attr(n, name, onnx::AttributeProto::INT).set_i(v); }
inline void attr_float(onnx::NodeProto& n, const std::string& name, float v) { add_attr(n, name, onnx::AttributeProto::FLOAT).set_f(v); }
inline void attr_string(onnx::NodeProto& n, const std::string& name, const std::string& v) {
  add_attr(n, name, onnx::AttributeProto::STRING).set_s(v);
}
inline void attr_ints(onnx::NodeProto& n, const std::string& name, const std::vector<int64_t>& v) {
  auto& a = add_attr(n, name, onnx::AttributeProto::INTS);
  for (int64_t x : v) a.add_ints(x);
}
inline void attr_floats(onnx::NodeProto& n, const std::string& name, const std::vector<float>& v) {
  auto& a = add_attr(n, name, onnx::AttributeProto::FLOATS);
  for (float x : v) a.add_floats(x);
}
inline void attr_strings(onnx::NodeProto& n, const std::string& name, const std::vector<std::string>& v) {
  auto& a = add_attr(n, name, onnx::AttributeProto::STRINGS);
  for (const auto& x : v) a.add_strings(x);
}
inline onnx::TensorProto& attr_tensor(onnx::NodeProto& n, const std::string& name) {
  return *add_attr(n, name, onnx::AttributeProto::TENSOR).mutable_t();
}

}  // namespace omni::testing
