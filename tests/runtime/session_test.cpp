#include <gtest/gtest.h>

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "omni/graph/graph.h"
#include "omni/graph/model_file.h"
#include "omni/omni.h"
#include "op_test.h"
#include "temp_path.h"

namespace omni {
namespace {

using graph::Graph;
using graph::ValueId;

// x -> Relu -> Relu -> ... (n times) -> y, on [4, 256] floats.
Graph relu_chain(int n) {
  Graph g;
  ValueId v = g.add_input("x", DType::kFloat32, {4, 256});
  for (int i = 0; i < n; ++i) {
    const ValueId out = g.add_value(i + 1 == n ? "y" : "t" + std::to_string(i), DType::kFloat32, {});
    g.add_node("Relu", {v}, {out});
    v = out;
  }
  g.outputs = {v};
  return g;
}

TEST(Session, RunsAChainAndReusesBuffers) {
  Session s = Session::from_graph(relu_chain(6));
  ASSERT_EQ(s.num_inputs(), 1u);
  auto x = s.input("x").values<float>();
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(i % 7) - 3.0f;
  s.run();
  auto y = s.output("y").values<const float>();
  for (size_t i = 0; i < y.size(); ++i) ASSERT_EQ(y[i], std::max(0.0f, static_cast<float>(i % 7) - 3.0f));
  // 7 buffers of 4 KiB if nothing were shared; the input stays, and the chain needs two more.
  EXPECT_EQ(s.unshared_bytes(), 7u * 4096u);
  EXPECT_EQ(s.arena_bytes(), 3u * 4096u);
}

TEST(Session, RunDoesNotClobberItsInputs) {
  Session s = Session::from_graph(relu_chain(5));
  auto x = s.input("x").values<float>();
  const auto in = testing::random_floats(x.size(), 11);
  std::copy(in.begin(), in.end(), x.begin());
  s.run();
  const auto y1 = std::vector<float>(s.output(0).values<const float>().begin(), s.output(0).values<const float>().end());
  EXPECT_TRUE(std::equal(in.begin(), in.end(), x.begin()));
  s.run();
  EXPECT_TRUE(std::equal(y1.begin(), y1.end(), s.output(0).values<const float>().begin()));
}

TEST(Session, NamesTheKnownInputsOnAWrongName) {
  Session s = Session::from_graph(relu_chain(1));
  try {
    s.input("images");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no input named 'images' (it has: x)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(s.output(3), Error);
  EXPECT_THROW(s.input("x").values<int64_t>(), Error);
}

TEST(Session, RejectsBadOptions) {
  SessionOptions o;
  o.threads = 0;
  EXPECT_THROW(Session::from_graph(relu_chain(1), o), Error);
}

TEST(Session, OutputThatIsAConstantOrAnInputIsReadable) {
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {2});
  const std::vector<float> c = {5.0f, 6.0f};
  const ValueId k = g.add_constant<float>("k", {2}, c);
  g.outputs = {x, k};
  Session s = Session::from_graph(std::move(g));
  s.input(0).values<float>()[1] = 9.0f;
  s.run();
  EXPECT_EQ(s.output("x").values<const float>()[1], 9.0f);
  EXPECT_EQ(s.output("k").values<const float>()[0], 5.0f);
}

// x [4, 256] -> Relu -> Reshape [1024] -> Flatten -> Relu -> Reshape [4, 256] = y, with the
// shapes as constants.
Graph relu_reshape_chain() {
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {4, 256});
  const ValueId flat_shape = g.add_constant<int64_t>("flat_shape", {1}, std::vector<int64_t>{1024});
  const ValueId back_shape = g.add_constant<int64_t>("back_shape", {2}, std::vector<int64_t>{4, 256});
  const ValueId a = g.add_value("a", DType::kFloat32, {});
  const ValueId b = g.add_value("b", DType::kFloat32, {});
  const ValueId c = g.add_value("c", DType::kFloat32, {});
  const ValueId d = g.add_value("d", DType::kFloat32, {});
  const ValueId y = g.add_value("y", DType::kFloat32, {});
  g.add_node("Relu", {x}, {a});
  g.add_node("Reshape", {a, flat_shape}, {b});
  g.add_node("Flatten", {b}, {c});
  g.add_node("Neg", {c}, {d});
  g.add_node("Reshape", {d, back_shape}, {y});
  g.outputs = {y};
  return g;
}

TEST(Session, ReshapesAreViewsExceptForGraphOutputs) {
  Session s = Session::from_graph(relu_reshape_chain());
  const auto in = testing::random_floats(4 * 256, 9);
  std::copy(in.begin(), in.end(), s.input(0).values<float>().begin());
  s.run();
  const auto y = s.output("y").values<const float>();
  for (size_t i = 0; i < y.size(); ++i) ASSERT_EQ(y[i], -std::max(0.0f, in[i])) << i;
  // x, a (which b and c view), d and y: four 4 KiB buffers, not six.
  EXPECT_EQ(s.unshared_bytes(), 4u * 4096u);
  const std::vector<StepInfo> steps = s.steps();
  ASSERT_EQ(steps.size(), 5u);
  EXPECT_NE(steps[1].kernel.find("a view of its input"), std::string::npos) << steps[1].kernel;
  EXPECT_NE(steps[2].kernel.find("a view of its input"), std::string::npos) << steps[2].kernel;
  EXPECT_EQ(steps[4].kernel, "ref");  // y is a graph output: copied into its own buffer
  // The same as the reference kernels give.
  SessionOptions reference;
  reference.kernels = KernelChoice::kReference;
  Session r = Session::from_graph(relu_reshape_chain(), reference);
  std::copy(in.begin(), in.end(), r.input(0).values<float>().begin());
  r.run();
  EXPECT_TRUE(std::equal(y.begin(), y.end(), r.output("y").values<const float>().begin()));
}

TEST(Session, RefusesAModelWhoseArenaExceedsTheLimit) {
  // A few bytes of model can declare a tensor of any size: the arena is capped at load.
  Graph huge;
  const ValueId x = huge.add_input("x", DType::kFloat32, {1 << 20, 1 << 20});  // 4 TiB
  const ValueId y = huge.add_value("y", DType::kFloat32, {});
  huge.add_node("Relu", {x}, {y});
  huge.outputs = {y};
  try {
    Session::from_graph(std::move(huge));
    ADD_FAILURE() << "a 4 TiB arena was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the model needs an arena of 4194304.0 MiB"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("max_arena_bytes"), std::string::npos) << e.what();
  }
  // An explicit limit: 8 KiB of activations fit under 64 KiB, not under 4 KiB.
  SessionOptions roomy, tight;
  roomy.max_arena_bytes = 64 << 10;
  tight.max_arena_bytes = 4 << 10;
  EXPECT_NO_THROW(Session::from_graph(relu_chain(2), roomy));
  EXPECT_THROW(Session::from_graph(relu_chain(2), tight), Error);
}

TEST(Session, LoadsAModelFileAndReportsItsMetadataAndSteps) {
  Graph g = relu_chain(2);
  g.metadata["producer"] = std::string("session_test");
  const std::string path = omni::testing::temp_path("chain.omni");
  graph::infer_shapes(g);
  graph::write_model_file(g, path);
  SessionOptions reference;
  reference.kernels = KernelChoice::kReference;
  Session s = Session::load(path, reference);
  EXPECT_EQ(std::get<std::string>(s.metadata().at("producer")), "session_test");
  ASSERT_EQ(s.steps().size(), 2u);
  EXPECT_EQ(s.steps()[0].kernel, "ref");
  EXPECT_NE(s.steps()[0].node.find("Relu"), std::string::npos);
  std::filesystem::remove(path);
}

// The bytes of this process's mappings of `path` that are in its memory (/proc/self/smaps
// "Rss:"), or nullopt where smaps does not list the file (an emulator's /proc).
std::optional<size_t> resident_bytes_of(const std::string& path) {
  std::ifstream smaps("/proc/self/smaps");
  std::optional<size_t> total;
  bool in_file = false;
  for (std::string line; std::getline(smaps, line);) {
    // A mapping's header, "start-end perms offset dev:inode ... path", has its first ':' after a
    // space; its fields, "Rss:   12 kB", before.
    const bool header =
        !line.empty() && std::isxdigit(static_cast<unsigned char>(line[0])) && line.find(':') > line.find(' ');
    if (header) {
      in_file = line.size() >= path.size() && line.compare(line.size() - path.size(), path.size(), path) == 0;
    } else if (in_file && line.rfind("Rss:", 0) == 0) {
      total = total.value_or(0) + std::stoull(line.substr(4)) * 1024;
    }
  }
  return total;
}

TEST(Session, HoldsAPackedWeightOnceDroppingItsPagesOfTheModelFile) {
  // y = x W: 4 MiB of weights, which the optimized Gemm packs at load.
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {1, 256});
  const std::vector<float> w = testing::random_floats(256 * 4096, 7);
  const ValueId weights = g.add_constant<float>("w", {256, 4096}, w);
  const ValueId y = g.add_value("y", DType::kFloat32, {});
  g.add_node("Gemm", {x, weights}, {y});
  g.outputs = {y};
  graph::infer_shapes(g);
  const std::string path = std::filesystem::weakly_canonical(omni::testing::temp_path("packed_weight.omni")).string();
  graph::write_model_file(g, path);
  const size_t weight_bytes = w.size() * sizeof(float);

  auto outputs = [&](Session& s) {
    const std::vector<float> in = testing::random_floats(256, 8);
    std::memcpy(s.input(0).data(), in.data(), in.size() * sizeof(float));
    s.run();
    const TensorView out = s.output(0);
    return std::vector<uint8_t>(static_cast<const uint8_t*>(out.data()),
                                static_cast<const uint8_t*>(out.data()) + out.bytes());
  };
  SessionOptions fastest;
  fastest.kernels = KernelChoice::kFastest;
  Session in_memory = Session::from_graph(g, fastest);
  const std::vector<uint8_t> expected = outputs(in_memory);
  {
    Session loaded = Session::load(path, fastest);
    ASSERT_NE(loaded.steps()[0].kernel, "ref");
    EXPECT_EQ(outputs(loaded), expected);
    const std::optional<size_t> resident = resident_bytes_of(path);
    if (!resident) GTEST_SKIP() << "/proc/self/smaps does not list " << path;
    EXPECT_LT(*resident, weight_bytes / 8) << "the packed weight's pages of the file stayed in memory";
  }
  // The reference Gemm reads W from the file on every run: its pages stay.
  SessionOptions reference;
  reference.kernels = KernelChoice::kReference;
  Session loaded = Session::load(path, reference);
  EXPECT_EQ(loaded.steps()[0].kernel, "ref");
  outputs(loaded);
  EXPECT_GE(resident_bytes_of(path).value_or(0), weight_bytes - 8192);
  std::filesystem::remove(path);
}

TEST(Session, IsBitwiseIdenticalAcrossRunsAndThreadCounts) {
  auto run_with = [](int threads) {
    SessionOptions o;
    o.threads = threads;
    Session s = Session::from_graph(relu_chain(3), o);
    const auto in = testing::random_floats(4 * 256, 3);
    std::copy(in.begin(), in.end(), s.input(0).values<float>().begin());
    s.run();
    s.run();
    auto y = s.output(0).values<const float>();
    return std::vector<float>(y.begin(), y.end());
  };
  const auto one = run_with(1);
  EXPECT_EQ(0, std::memcmp(one.data(), run_with(2).data(), one.size() * sizeof(float)));
}

TEST(Session, MaxIsaCapsTheKernelsOfThisSessionOnly) {
  const kernels::Isa best = kernels::available_isas().back();
  for (kernels::Isa isa : kernels::available_isas()) {
    SessionOptions o;
    o.max_isa = isa;
    const Session s = Session::from_graph(relu_chain(2), o);
    const std::string kernel = s.steps().at(0).kernel;
    if (isa == kernels::Isa::kReference) {
      EXPECT_EQ(kernel, "ref");
    } else {
      EXPECT_NE(kernel.find(kernels::isa_name(isa)), std::string::npos) << kernel << " under max_isa " << kernels::isa_name(isa);
    }
  }
  // Nothing process-wide changed: a default session takes the CPU's best (unless OMNI_ISA caps it).
  const Session plain = Session::from_graph(relu_chain(2));
  if (kernels::isa_cap() >= best && best != kernels::Isa::kReference) {
    EXPECT_NE(plain.steps().at(0).kernel.find(kernels::isa_name(best)), std::string::npos) << plain.steps()[0].kernel;
  }
}

// x -> Gemm -> Relu -> Gemm -> Reshape -> y.
Graph two_gemms() {
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {8, 64});
  const auto w1 = testing::random_floats(64 * 32, 1), w2 = testing::random_floats(32 * 16, 2);
  const ValueId hidden = g.add_value("hidden", DType::kFloat32, {});
  const ValueId relu = g.add_value("relu", DType::kFloat32, {});
  const ValueId head = g.add_value("head", DType::kFloat32, {});
  const ValueId y = g.add_value("y", DType::kFloat32, {});
  g.add_node("Gemm", {x, g.add_constant<float>("w1", {64, 32}, w1)}, {hidden}, {}, "body");
  g.add_node("Relu", {hidden}, {relu});
  g.add_node("Gemm", {relu, g.add_constant<float>("w2", {32, 16}, w2)}, {head}, {}, "head");
  const std::vector<int64_t> shape = {16, 8};
  g.add_node("Reshape", {head, g.add_constant<int64_t>("shape", {2}, shape)}, {y});
  g.outputs = {y};
  return g;
}

bool uses_bf16(const Session& s, size_t step) { return s.steps().at(step).kernel.find("bf16") != std::string::npos; }

// At bf16 the first Gemm multiplies in bf16, the second (the output head: nothing but a
// Reshape after it) stays float32.
TEST(Session, Bf16PrecisionKeepsTheOutputHeadInFloat32) {
  const Graph g = two_gemms();
  SessionOptions bf16, bf16_heads;
  bf16.precision = bf16_heads.precision = kernels::Precision::kBf16;
  bf16_heads.float32_heads = false;
  const bool x86 = kernels::active_isa() >= kernels::Isa::kAvx2;  // where bf16 kernels exist
  const Session plain = Session::from_graph(g), at_bf16 = Session::from_graph(g, bf16),
                everything = Session::from_graph(g, bf16_heads);
  EXPECT_FALSE(uses_bf16(plain, 0) || uses_bf16(plain, 2));
  EXPECT_EQ(uses_bf16(at_bf16, 0), x86) << at_bf16.steps()[0].kernel;
  EXPECT_FALSE(uses_bf16(at_bf16, 2)) << at_bf16.steps()[2].kernel;
  EXPECT_EQ(uses_bf16(everything, 2), x86) << everything.steps()[2].kernel;
}

// Without SessionOptions::precision each node runs at its own (the model file's); with it,
// the option decides for every node.
TEST(Session, NodesKeepTheirOwnPrecisionUnlessTheOptionsSetOne) {
  Graph g = two_gemms();
  g.nodes[2].precision = DType::kBFloat16;  // the head, as a converter may choose
  const bool x86 = kernels::active_isa() >= kernels::Isa::kAvx2;
  const Session own = Session::from_graph(g);
  EXPECT_FALSE(uses_bf16(own, 0)) << own.steps()[0].kernel;
  EXPECT_EQ(uses_bf16(own, 2), x86) << own.steps()[2].kernel;
  EXPECT_EQ(own.steps()[2].node_index, 2u);
  SessionOptions fp32;
  fp32.precision = kernels::Precision::kFloat32;
  EXPECT_FALSE(uses_bf16(Session::from_graph(g, fp32), 2));
  SessionOptions bf16;
  bf16.precision = kernels::Precision::kBf16;
  const Session all = Session::from_graph(g, bf16);
  EXPECT_EQ(uses_bf16(all, 0), x86);
  EXPECT_FALSE(uses_bf16(all, 2));  // a head, at an explicit precision
}

TEST(Session, RunTimedTimesEveryStepAndComputesWhatRunDoes) {
  Session s = Session::from_graph(relu_chain(4));
  const auto in = testing::random_floats(4 * 256, 5);
  std::copy(in.begin(), in.end(), s.input(0).values<float>().begin());
  s.run();
  const auto y = s.output(0).values<const float>();
  const std::vector<float> expected(y.begin(), y.end());
  std::fill(s.output(0).values<float>().begin(), s.output(0).values<float>().end(), -1.0f);

  std::vector<double> seconds(s.steps().size(), -1.0);
  s.run_timed(seconds);
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), s.output(0).values<const float>().begin()));
  for (double t : seconds) EXPECT_GE(t, 0.0);

  std::vector<double> too_few(s.steps().size() - 1);
  try {
    s.run_timed(too_few);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("step_seconds holds 3 values, the session has 4 steps"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace omni
