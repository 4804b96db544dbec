// The Session's task and DABN API over a two-layer DABN model: set_task by the metadata's
// names, the errors, models without DABN, snapshots across models and sessions, the model
// file, the C API, and no heap allocation in run() in adapt mode.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "omni/graph/graph.h"
#include "omni/graph/model_file.h"
#include "omni/omni.h"
#include "omni/omni_c.h"
#include "allocation_counter.h"
#include "op_test.h"
#include "temp_path.h"

namespace omni {
namespace {

using graph::Graph;
using graph::ValueId;
using testing::random_floats;

constexpr int64_t kTasks = 2, kEmbedding = 4, kHidden = 3;

// One DABN node reading `x` and the graph input `task`, C channels, seeded tables.
ValueId add_dabn(Graph& g, ValueId x, ValueId task, int64_t c, uint32_t seed, const std::string& name) {
  auto constant = [&](const std::string& what, graph::Shape shape, float lo, float hi) {
    const auto v = random_floats(static_cast<size_t>(graph::numel(shape)), seed++, lo, hi);
    return g.add_constant<float>(name + "." + what, shape, v);
  };
  std::vector<ValueId> in = {x,
                             task,
                             constant("mean", {kTasks, c}, -1, 1),
                             constant("var", {kTasks, c}, 0.5f, 2),
                             constant("gamma", {kTasks, c}, 0.5f, 1.5f),
                             constant("beta", {kTasks, c}, -1, 1),
                             constant("w1", {kHidden, kEmbedding}, -1, 1),
                             constant("b1", {kHidden}, -1, 1),
                             constant("w2", {2 * c, kHidden}, -1, 1),
                             constant("b2", {2 * c}, -1, 1)};
  const ValueId y = g.add_value(name + ".y", DType::kFloat32, {});
  g.add_node("DABN", in, {y}, {{"num_tasks", kTasks}}, name);
  return y;
}

// images [2, 3, 4, 5] -> DABN -> Relu -> DABN -> actions; task int64 [1]; task_names metadata.
Graph two_layer_model(bool with_names = true, int64_t c = 3) {
  Graph g;
  const ValueId x = g.add_input("images", DType::kFloat32, {2, c, 4, 5});
  const ValueId task = g.add_input("task", DType::kInt64, {1});
  const ValueId a = add_dabn(g, x, task, c, 10, "bn1");
  const ValueId r = g.add_value("relu", DType::kFloat32, {});
  g.add_node("Relu", {a}, {r});
  g.outputs = {add_dabn(g, r, task, c, 30, "bn2")};
  if (with_names) g.metadata["task_names"] = std::vector<std::string>{"pick", "pour"};
  return g;
}

Session session(Graph g = two_layer_model()) {
  Session s = Session::from_graph(std::move(g));
  const auto x = random_floats(s.input("images").numel(), 3, -2, 2);
  std::copy(x.begin(), x.end(), s.input("images").values<float>().begin());
  return s;
}

std::vector<float> run(Session& s) {
  s.run();
  const auto y = s.output(0).values<const float>();
  return {y.begin(), y.end()};
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DabnSession, SetTaskWritesTheTaskInput) {
  Session s = session();
  s.set_task("pour");
  EXPECT_EQ(s.input("task").values<int64_t>()[0], 1);
  const std::vector<float> pour = run(s);
  s.set_task("pick");
  EXPECT_EQ(s.input("task").values<int64_t>()[0], 0);
  const std::vector<float> pick = run(s);
  EXPECT_NE(pick, pour);
  s.input("task").values<int64_t>()[0] = 1;  // the raw input works the same
  EXPECT_EQ(run(s), pour);
}

TEST(DabnSession, UnknownTaskNamesTheKnownOnes) {
  Session s = session();
  const std::string m = message_of([&] { s.set_task("place"); });
  EXPECT_NE(m.find("no task named 'place' (its tasks: 'pick', 'pour')"), std::string::npos) << m;
  Session unnamed = session(two_layer_model(false));
  EXPECT_NE(message_of([&] { unnamed.set_task("pick"); }).find("no task_names"), std::string::npos);
  // More names than tasks: the third one has no row.
  Graph g = two_layer_model();
  g.metadata["task_names"] = std::vector<std::string>{"a", "b", "c"};
  Session three = session(std::move(g));
  EXPECT_NO_THROW(three.set_task("b"));
  EXPECT_NE(message_of([&] { three.set_task("c"); }).find("has 2 tasks"), std::string::npos);
  EXPECT_EQ(three.input("task").values<int64_t>()[0], 1);
}

TEST(DabnSession, OutOfRangeTaskInputGivesNaNActions) {
  Session s = session();
  s.set_dabn_mode(DabnMode::kAdapt);
  s.input("task").values<int64_t>()[0] = 7;
  for (float y : run(s)) ASSERT_TRUE(std::isnan(y));
  s.set_task("pick");
  for (float y : run(s)) ASSERT_FALSE(std::isnan(y));
}

TEST(DabnSession, SetTaskDropsTheEmbedding) {
  Session s = session();
  s.set_task("pick");
  const std::vector<float> pick = run(s);
  const std::vector<float> e = {0.5f, -1, 2, 0.25f};
  s.set_task_embedding(e);
  const std::vector<float> routed = run(s);
  EXPECT_NE(routed, pick);
  s.set_task("pick");
  EXPECT_EQ(run(s), pick);
  s.set_task_embedding(e);
  EXPECT_EQ(run(s), routed);  // deterministic: routed once, the same each time
  EXPECT_NE(message_of([&] { s.set_task_embedding(std::vector<float>(64, 0.0f)); }).find("takes 4"), std::string::npos);
  EXPECT_EQ(run(s), routed);
}

TEST(DabnSession, ModelWithoutDabn) {
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {4});
  const ValueId y = g.add_value("y", DType::kFloat32, {});
  g.add_node("Relu", {x}, {y});
  g.outputs = {y};
  Session s = Session::from_graph(std::move(g));
  EXPECT_NE(message_of([&] { s.set_task("pick"); }).find("no DABN layers"), std::string::npos);
  EXPECT_THROW(s.set_task_embedding(std::vector<float>(64, 0.0f)), Error);
  EXPECT_THROW(s.set_dabn_mode(DabnMode::kAdapt), Error);
  s.reset_dabn();
  EXPECT_TRUE(s.snapshot_dabn().empty());
  s.restore_dabn(s.snapshot_dabn());
  EXPECT_THROW(s.restore_dabn(session().snapshot_dabn()), Error);
}

TEST(DabnSession, SnapshotOfAnotherModelIsRefused) {
  Session three = session(two_layer_model(true, 3));
  Session four = session(two_layer_model(true, 4));
  const std::string m = message_of([&] { four.restore_dabn(three.snapshot_dabn()); });
  EXPECT_NE(m.find("another model"), std::string::npos) << m;
  EXPECT_THROW(four.restore_dabn(DabnSnapshot{}), Error);
}

TEST(DabnSession, AdaptedStateSurvivesAMove) {
  Session s = session();
  s.set_task("pour");
  s.set_dabn_mode(DabnMode::kAdapt);
  run(s);
  run(s);
  Session moved = std::move(s);
  EXPECT_EQ(moved.dabn_mode(), DabnMode::kAdapt);
  const DabnSnapshot adapted = moved.snapshot_dabn();
  moved.reset_dabn();
  moved.restore_dabn(adapted);
  const DabnSnapshot again = moved.snapshot_dabn();
  EXPECT_TRUE(std::equal(adapted.values().begin(), adapted.values().end(), again.values().begin(), again.values().end()));
}

TEST(DabnSession, FromAModelFile) {
  Graph g = two_layer_model();
  graph::infer_shapes(g);
  const std::string path = omni::testing::temp_path("dabn_session.omni");
  graph::write_model_file(g, path);
  Session file = Session::load(path);
  Session memory = session();
  std::copy(memory.input("images").values<const float>().begin(), memory.input("images").values<const float>().end(),
            file.input("images").values<float>().begin());
  for (Session* s : {&file, &memory}) {
    s->set_task("pour");
    s->set_dabn_mode(DabnMode::kAdapt);
    s->run();
    s->set_dabn_mode(DabnMode::kFreeze);
  }
  EXPECT_EQ(run(file), run(memory));
  std::filesystem::remove(path);
}

TEST(DabnSession, CApi) {
  Graph g = two_layer_model();
  graph::infer_shapes(g);
  const std::string path = omni::testing::temp_path("dabn_c_api.omni");
  graph::write_model_file(g, path);
  omni_session* s = nullptr;
  ASSERT_EQ(omni_session_load(path.c_str(), 1, &s), OMNI_OK) << omni_last_error();
  EXPECT_EQ(omni_session_set_task(s, "pour"), OMNI_OK);
  omni_tensor task;
  ASSERT_EQ(omni_session_input_by_name(s, "task", &task), OMNI_OK);
  EXPECT_EQ(static_cast<const int64_t*>(task.data)[0], 1);
  EXPECT_EQ(omni_session_set_task(s, "place"), OMNI_ERROR);
  EXPECT_NE(std::string(omni_last_error()).find("'pick', 'pour'"), std::string::npos);
  EXPECT_EQ(omni_session_set_task(s, nullptr), OMNI_INVALID_ARGUMENT);

  const float e[kEmbedding] = {1, 2, 3, 4};
  EXPECT_EQ(omni_session_set_task_embedding(s, e, kEmbedding), OMNI_OK);
  EXPECT_EQ(omni_session_set_task_embedding(s, e, 3), OMNI_ERROR);
  EXPECT_EQ(omni_session_set_task_embedding(s, nullptr, 4), OMNI_INVALID_ARGUMENT);

  EXPECT_EQ(omni_session_set_dabn_mode(s, OMNI_DABN_ADAPT), OMNI_OK);
  EXPECT_EQ(omni_session_set_dabn_mode(s, static_cast<omni_dabn_mode>(5)), OMNI_ERROR);
  omni_dabn_snapshot* trained = nullptr;
  ASSERT_EQ(omni_session_snapshot_dabn(s, &trained), OMNI_OK);
  ASSERT_EQ(omni_session_run(s), OMNI_OK);
  EXPECT_EQ(omni_session_restore_dabn(s, trained), OMNI_OK);
  EXPECT_EQ(omni_session_restore_dabn(s, nullptr), OMNI_INVALID_ARGUMENT);
  EXPECT_EQ(omni_session_reset_dabn(s), OMNI_OK);
  omni_dabn_snapshot_free(trained);
  omni_session_free(s);
  std::filesystem::remove(path);
}

long allocations_during_adapt_runs(int threads) {
  SessionOptions o;
  o.threads = threads;
  Session s = Session::from_graph(two_layer_model(), o);
  s.set_task("pour");
  s.set_task_embedding(std::vector<float>{1, -1, 0.5f, 2});
  s.set_dabn_mode(DabnMode::kAdapt);
  s.run();
  return testing::count_allocations([&] {
    s.run();
    s.run();
  });
}

TEST(DabnSession, AdaptRunsAllocateNothing) {
  void* volatile p = nullptr;
  EXPECT_GE(testing::count_allocations([&] { p = std::malloc(16); }), 1);  // the hook counts
  std::free(p);
  EXPECT_EQ(allocations_during_adapt_runs(1), 0);
  EXPECT_EQ(allocations_during_adapt_runs(2), 0);
}

}  // namespace
}  // namespace omni
