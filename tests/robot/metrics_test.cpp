// Latency series (nearest-rank percentiles, the kept window, max over everything), the
// exit table and metrics.json.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "loop/metrics.h"
#include "tiny_policy.h"

namespace omni::robot {
namespace {

constexpr Nanos kMs = 1'000'000;

TEST(LatencySeries, NearestRankPercentiles) {
  LatencySeries s("x", 1000);
  for (int i = 1; i <= 200; ++i) s.record(i * kMs);  // 1..200 ms, any order works
  const LatencySeries::Summary sum = s.summary();
  EXPECT_EQ(sum.count, 200u);
  EXPECT_DOUBLE_EQ(sum.p50_ms, 100.0);  // rank ceil(0.5 * 200) = 100
  EXPECT_DOUBLE_EQ(sum.p99_ms, 198.0);  // rank ceil(0.99 * 200) = 198
  EXPECT_DOUBLE_EQ(sum.max_ms, 200.0);
  EXPECT_DOUBLE_EQ(sum.mean_ms, 100.5);
}

TEST(LatencySeries, AFullBufferKeepsTheRecentSamplesAndTheTrueMax) {
  LatencySeries s("x", 4);
  for (Nanos v : {100, 1, 2, 3, 4, 5}) s.record(v * kMs);
  const LatencySeries::Summary sum = s.summary();
  EXPECT_EQ(sum.count, 6u);
  EXPECT_DOUBLE_EQ(sum.p50_ms, 3.0);    // of {2, 3, 4, 5}
  EXPECT_DOUBLE_EQ(sum.max_ms, 100.0);  // over every sample
  EXPECT_EQ(s.samples_ms().size(), 4u);
  EXPECT_EQ(LatencySeries("empty", 4).summary().count, 0u);
}

TEST(LoopMetrics, TableAndJson) {
  LoopMetrics m(16);
  m.inference.record(3 * kMs);
  m.command_thread.period = 10 * kMs;
  m.command_thread.ticks = 7;
  m.command_thread.deadline_misses = 2;
  m.command_thread.jitter.record(kMs / 2);

  char buffer[4096] = {};
  std::FILE* f = fmemopen(buffer, sizeof buffer - 1, "w");
  print_metrics_table(f, m);
  std::fclose(f);
  const std::string table = buffer;
  EXPECT_NE(table.find("inference               1     3.000     3.000     3.000"), std::string::npos) << table;
  EXPECT_NE(table.find("command             10.000       7        2"), std::string::npos) << table;

  const auto path = testing::scratch_dir("metrics") / "metrics.json";
  write_metrics_json(path.string(), m, {{"stale_camera_ticks", 3}});
  std::ifstream in(path);
  const std::string json(std::istreambuf_iterator<char>(in), {});
  EXPECT_NE(json.find("\"inference\": {\"count\": 1, \"p50_ms\": 3, \"p99_ms\": 3, \"max_ms\": 3"), std::string::npos) << json;
  EXPECT_NE(json.find("\"command\": {\"period_ms\": 10, \"ticks\": 7, \"deadline_misses\": 2"), std::string::npos) << json;
  EXPECT_NE(json.find("\"stale_camera_ticks\": 3"), std::string::npos) << json;
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
}

}  // namespace
}  // namespace omni::robot
