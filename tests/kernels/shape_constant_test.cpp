// Shape, Constant, ConstantOfShape.
#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

template <typename T>
graph::TensorAttr tensor_attr(Shape shape, const std::vector<T>& values) {
  return {dtype_of<T>(), std::move(shape),
          graph::TensorData::copy_bytes(reinterpret_cast<const std::byte*>(values.data()), values.size() * sizeof(T))};
}

std::vector<int64_t> shape_of(const Shape& in, std::optional<int64_t> start, std::optional<int64_t> end) {
  OpTest t("Shape");
  t.input(Tensor::f32(in, std::vector<float>(static_cast<size_t>(graph::numel(in)))));
  if (start) t.attr("start", *start);
  if (end) t.attr("end", *end);
  auto out = t.run();
  EXPECT_EQ(out[0].dtype, DType::kInt64);
  EXPECT_EQ(out[0].shape, (Shape{static_cast<int64_t>(out[0].bytes.size() / 8)}));
  return out[0].values<int64_t>();
}

TEST(Shape, WholeShapeAndOpset15Ranges) {
  const Shape in{3, 4, 5};
  EXPECT_EQ(shape_of(in, {}, {}), (std::vector<int64_t>{3, 4, 5}));
  EXPECT_EQ(shape_of(in, 1, {}), (std::vector<int64_t>{4, 5}));
  EXPECT_EQ(shape_of(in, {}, 1), (std::vector<int64_t>{3}));
  EXPECT_EQ(shape_of(in, {}, -1), (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(shape_of(in, -1, {}), (std::vector<int64_t>{5}));
  EXPECT_EQ(shape_of(in, 1, -1), (std::vector<int64_t>{4}));
  EXPECT_EQ(shape_of(in, -10, {}), (std::vector<int64_t>{3, 4, 5}));  // clip_start
  EXPECT_EQ(shape_of(in, {}, 10), (std::vector<int64_t>{3, 4, 5}));   // clip_end
  EXPECT_EQ(shape_of(in, 2, 1), (std::vector<int64_t>{}));            // start after end: empty
  EXPECT_EQ(shape_of({}, {}, {}), (std::vector<int64_t>{}));          // a scalar's shape
}

TEST(Shape, AnyInputDtype) {
  auto out = OpTest("Shape").input(Tensor::boolean({2, 1}, {true, false})).run();
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{2, 1}));
}

TEST(Constant, TensorValueInt64AndBool) {
  auto out = OpTest("Constant").attr("value", tensor_attr<int64_t>({2, 2}, {1, -2, 3, -4})).run();
  EXPECT_EQ(out[0].dtype, DType::kInt64);
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{1, -2, 3, -4}));
  auto b = OpTest("Constant").attr("value", tensor_attr<uint8_t>({3}, {1, 0, 1})).run();
  EXPECT_EQ(b[0].dtype, DType::kUInt8);
  graph::TensorAttr flags = tensor_attr<uint8_t>({3}, {1, 0, 1});
  flags.dtype = DType::kBool;
  auto f = OpTest("Constant").attr("value", flags).run();
  EXPECT_EQ(f[0].dtype, DType::kBool);
  EXPECT_EQ(f[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0, 1}));
}

TEST(Constant, ScalarAndListAttributes) {
  auto vf = OpTest("Constant").attr("value_float", 2.5f).run();
  EXPECT_EQ(vf[0].dtype, DType::kFloat32);
  EXPECT_EQ(vf[0].shape, Shape{});
  EXPECT_EQ(vf[0].values<float>(), (std::vector<float>{2.5f}));
  auto vfs = OpTest("Constant").attr("value_floats", std::vector<float>{1.5f, -2.0f, 3.0f}).run();
  EXPECT_EQ(vfs[0].shape, (Shape{3}));
  EXPECT_EQ(vfs[0].values<float>(), (std::vector<float>{1.5f, -2.0f, 3.0f}));
  auto vi = OpTest("Constant").attr("value_int", int64_t{-9}).run();
  EXPECT_EQ(vi[0].dtype, DType::kInt64);
  EXPECT_EQ(vi[0].shape, Shape{});
  EXPECT_EQ(vi[0].values<int64_t>(), (std::vector<int64_t>{-9}));
  auto vis = OpTest("Constant").attr("value_ints", std::vector<int64_t>{4, 5}).run();
  EXPECT_EQ(vis[0].shape, (Shape{2}));
  EXPECT_EQ(vis[0].values<int64_t>(), (std::vector<int64_t>{4, 5}));
}

TEST(Constant, Rejections) {
  EXPECT_THROW(OpTest("Constant").build(), Error);                                                          // no value
  EXPECT_THROW(OpTest("Constant").attr("value_int", int64_t{1}).attr("value_float", 1.0f).build(), Error);  // two
  graph::TensorAttr short_data = tensor_attr<float>({2, 2}, {1, 2, 3});  // 12 bytes for 16
  EXPECT_THROW(OpTest("Constant").attr("value", short_data).build(), Error);
  graph::TensorAttr negative = tensor_attr<float>({-1}, {});
  EXPECT_THROW(OpTest("Constant").attr("value", negative).build(), Error);
  EXPECT_THROW(OpTest("Constant").attr("value_string", std::string("x")).build(), Error);  // strings unsupported
  EXPECT_THROW(OpTest("Constant").attr("value", 1.0f).build(), Error);                     // wrong attribute type
  EXPECT_THROW(OpTest("Constant").input(Tensor::f32({1}, {1})).attr("value_float", 1.0f).build(), Error);  // arity
}

TEST(ConstantOfShape, DefaultIsFloatZero) {
  auto out = OpTest("ConstantOfShape").constant(Tensor::i64({2}, {2, 3})).run();
  EXPECT_EQ(out[0].dtype, DType::kFloat32);
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<float>(), std::vector<float>(6, 0.0f));
}

TEST(ConstantOfShape, ValueDtypes) {
  auto ones = OpTest("ConstantOfShape")
                  .constant(Tensor::i64({3}, {4, 1, 2}))
                  .attr("value", tensor_attr<float>({1}, {1.0f}))
                  .run();
  EXPECT_EQ(ones[0].values<float>(), std::vector<float>(8, 1.0f));
  auto sevens =
      OpTest("ConstantOfShape").constant(Tensor::i64({1}, {5})).attr("value", tensor_attr<int64_t>({1}, {-7})).run();
  EXPECT_EQ(sevens[0].dtype, DType::kInt64);
  EXPECT_EQ(sevens[0].values<int64_t>(), std::vector<int64_t>(5, -7));
  auto i32 =
      OpTest("ConstantOfShape").constant(Tensor::i64({2}, {1, 3})).attr("value", tensor_attr<int32_t>({}, {42})).run();
  EXPECT_EQ(i32[0].values<int32_t>(), std::vector<int32_t>(3, 42));
  graph::TensorAttr yes = tensor_attr<uint8_t>({1}, {1});
  yes.dtype = DType::kBool;
  auto b = OpTest("ConstantOfShape").constant(Tensor::i64({1}, {3})).attr("value", yes).run();
  EXPECT_EQ(b[0].dtype, DType::kBool);
  EXPECT_EQ(b[0].values<uint8_t>(), std::vector<uint8_t>(3, 1));
}

TEST(ConstantOfShape, EmptyShapeIsScalarAndZeroDimIsEmpty) {
  auto scalar =
      OpTest("ConstantOfShape").constant(Tensor::i64({0}, {})).attr("value", tensor_attr<float>({1}, {3.0f})).run();
  EXPECT_EQ(scalar[0].shape, Shape{});
  EXPECT_EQ(scalar[0].values<float>(), (std::vector<float>{3.0f}));
  auto empty =
      OpTest("ConstantOfShape").constant(Tensor::i64({2}, {0, 4})).attr("value", tensor_attr<int32_t>({1}, {1})).run();
  EXPECT_EQ(empty[0].shape, (Shape{0, 4}));
  EXPECT_TRUE(empty[0].bytes.empty());
}

TEST(ConstantOfShape, Rejections) {
  EXPECT_THROW(OpTest("ConstantOfShape").constant(Tensor::i64({2}, {2, -1})).build(), Error);  // negative dim
  EXPECT_THROW(OpTest("ConstantOfShape").input(Tensor::i64({2}, {2, 2})).build(), Error);      // runtime shape
  EXPECT_THROW(OpTest("ConstantOfShape").constant(Tensor::i32({1}, {2})).build(), Error);      // ONNX: int64 only
  EXPECT_THROW(OpTest("ConstantOfShape").constant(Tensor::i64({1, 1}, {2})).build(), Error);   // 2-D shape
  EXPECT_THROW(OpTest("ConstantOfShape")
                   .constant(Tensor::i64({1}, {2}))
                   .attr("value", tensor_attr<float>({2}, {1.0f, 2.0f}))
                   .build(),
               Error);  // value has two elements
  EXPECT_THROW(OpTest("ConstantOfShape").constant(Tensor::i64({1}, {int64_t{1} << 41})).build(),
               Error);  // too many elements
}

}  // namespace
}  // namespace omni::testing
