#include "omni/omni_c.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "omni/graph/graph.h"
#include "omni/graph/model_file.h"
#include "temp_path.h"

extern "C" int omni_c_api_compiles_as_c(void);

namespace {

std::string write_relu_model() {
  omni::graph::Graph g;
  const auto x = g.add_input("x", omni::DType::kFloat32, {3});
  const auto y = g.add_value("y", omni::DType::kFloat32, {});
  g.add_node("Relu", {x}, {y});
  g.outputs = {y};
  omni::graph::infer_shapes(g);
  const std::string path = omni::testing::temp_path("c_api.omni");
  omni::graph::write_model_file(g, path);
  return path;
}

TEST(CApi, LoadsRunsAndReadsOutputs) {
  const std::string path = write_relu_model();
  omni_session* s = nullptr;
  ASSERT_EQ(omni_session_load(path.c_str(), 1, &s), OMNI_OK) << omni_last_error();
  EXPECT_EQ(omni_session_num_inputs(s), 1u);
  omni_tensor in;
  ASSERT_EQ(omni_session_input(s, 0, &in), OMNI_OK);
  EXPECT_STREQ(in.name, "x");
  EXPECT_EQ(in.dtype, OMNI_FLOAT32);
  ASSERT_EQ(in.rank, 1u);
  EXPECT_EQ(in.shape[0], 3);
  float* x = static_cast<float*>(in.data);
  x[0] = -1.0f;
  x[1] = 2.0f;
  x[2] = -3.0f;
  ASSERT_EQ(omni_session_run(s), OMNI_OK);
  omni_tensor out;
  ASSERT_EQ(omni_session_output_by_name(s, "y", &out), OMNI_OK);
  const float* y = static_cast<const float*>(out.data);
  EXPECT_EQ(y[0], 0.0f);
  EXPECT_EQ(y[1], 2.0f);
  EXPECT_EQ(y[2], 0.0f);
  EXPECT_GT(omni_session_arena_bytes(s), 0u);
  omni_session_free(s);
  std::filesystem::remove(path);
}

TEST(CApi, ReportsErrorsWithoutThrowing) {
  omni_session* s = nullptr;
  EXPECT_EQ(omni_session_load("/nonexistent.omni", 1, &s), OMNI_ERROR);
  EXPECT_EQ(s, nullptr);
  EXPECT_NE(std::string(omni_last_error()).find("cannot open"), std::string::npos);
  EXPECT_EQ(omni_session_load(nullptr, 1, &s), OMNI_INVALID_ARGUMENT);
  EXPECT_EQ(omni_session_run(nullptr), OMNI_INVALID_ARGUMENT);
  const std::string path = write_relu_model();
  ASSERT_EQ(omni_session_load(path.c_str(), 1, &s), OMNI_OK);
  omni_tensor t;
  EXPECT_EQ(omni_session_input_by_name(s, "nope", &t), OMNI_ERROR);
  EXPECT_NE(std::string(omni_last_error()).find("no input named 'nope'"), std::string::npos);
  EXPECT_EQ(omni_session_output(s, 5, &t), OMNI_ERROR);
  omni_session_free(s);
  std::filesystem::remove(path);
}

TEST(CApi, HeaderCompilesAsC) { EXPECT_EQ(omni_c_api_compiles_as_c(), 1); }

}  // namespace
