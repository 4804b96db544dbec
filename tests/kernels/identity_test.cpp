// Identity and inference-mode Dropout (and training-mode Dropout with ratio 0, the same).
#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

TEST(Identity, CopiesEveryDtype) {
  auto f = OpTest("Identity").input(Tensor::f32({2, 3}, {1, -2, 3, -4, 5, -6})).run();
  EXPECT_EQ(f[0].shape, (Shape{2, 3}));
  EXPECT_EQ(f[0].values<float>(), (std::vector<float>{1, -2, 3, -4, 5, -6}));
  auto i = OpTest("Identity").input(Tensor::i64({3}, {int64_t{1} << 40, -1, 0})).run();
  EXPECT_EQ(i[0].values<int64_t>(), (std::vector<int64_t>{int64_t{1} << 40, -1, 0}));
  auto b = OpTest("Identity").input(Tensor::boolean({1, 3}, {false, true, true})).run();
  EXPECT_EQ(b[0].dtype, DType::kBool);
  EXPECT_EQ(b[0].values<uint8_t>(), (std::vector<uint8_t>{0, 1, 1}));
  auto c = OpTest("Identity").constant(Tensor::i32({}, {17})).run();
  EXPECT_EQ(c[0].values<int32_t>(), (std::vector<int32_t>{17}));
}

TEST(Dropout, InferenceIsIdentityWithTrueMask) {
  const std::vector<float> x = random_floats(7, 3);
  auto out = OpTest("Dropout").input(Tensor::f32({7}, x)).run(2);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].values<float>(), x);
  EXPECT_EQ(out[1].dtype, DType::kBool);
  EXPECT_EQ(out[1].shape, (Shape{7}));
  EXPECT_EQ(out[1].values<uint8_t>(), std::vector<uint8_t>(7, 1));
}

TEST(Dropout, RatioAndFalseTrainingModeAreAccepted) {
  auto out = OpTest("Dropout")
                 .input(Tensor::f32({2, 2}, {1, 2, 3, 4}))
                 .constant(Tensor::f32({}, {0.5f}))
                 .constant(Tensor::boolean({}, {false}))
                 .attr("seed", int64_t{0})
                 .run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 2, 3, 4}));
  auto no_ratio =
      OpTest("Dropout").input(Tensor::f32({1}, {5})).no_input().constant(Tensor::boolean({}, {false})).run();
  EXPECT_EQ(no_ratio[0].values<float>(), (std::vector<float>{5}));
}

TEST(Dropout, TrainingModeWithAConstantZeroRatioIsIdentity) {
  auto out = OpTest("Dropout")
                 .input(Tensor::f32({3}, {1, -2, 3}))
                 .constant(Tensor::f32({}, {0.0f}))
                 .constant(Tensor::boolean({}, {true}))
                 .run(2);
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, -2, 3}));
  EXPECT_EQ(out[1].values<uint8_t>(), (std::vector<uint8_t>{1, 1, 1}));
}

void expect_refused(OpTest test, const std::string& why) {
  try {
    test.build();
    ADD_FAILURE() << "accepted: " << why;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}

TEST(Dropout, Rejections) {
  const Tensor x = Tensor::f32({2}, {1, 2});
  const Tensor training = Tensor::boolean({}, {true});
  expect_refused(OpTest("Dropout").input(x).no_input().constant(training), "the default ratio 0.5");
  expect_refused(OpTest("Dropout").input(x).constant(Tensor::f32({}, {0.1f})).constant(training), "a non-zero ratio");
  expect_refused(OpTest("Dropout").input(x).input(Tensor::f32({}, {0.0f})).constant(training), "a ratio given at run time");
  EXPECT_THROW(OpTest("Dropout").input(x).no_input().input(Tensor::boolean({}, {false})).build(),
               Error);                                                                               // not constant
  EXPECT_THROW(OpTest("Dropout").input(x).constant(Tensor::f32({2}, {0.1f, 0.2f})).build(), Error);  // ratio not scalar
  EXPECT_THROW(OpTest("Dropout").input(Tensor::i64({2}, {1, 2})).build(), Error);                    // integer data
  EXPECT_THROW(OpTest("Dropout").input(x).build(3), Error);                                          // 3 outputs
}

}  // namespace
}  // namespace omni::testing
