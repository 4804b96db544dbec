// What the loop measures: per-stage latency (capture, mask, inference, smoothing, send) and
// camera-to-command latency as p50/p99/max, and per periodic thread its ticks, deadline
// misses and period jitter (how late each wake-up was against its absolute deadline).
// Samples go into buffers preallocated before the loop starts (a full buffer keeps the most
// recent samples for the percentiles; count and max cover every sample). Each series has
// one writer thread; summaries are taken after the loop has stopped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "core/clock.h"

namespace omni::robot {

class LatencySeries {
 public:
  LatencySeries(std::string name, std::size_t capacity);

  const std::string& name() const { return name_; }
  void record(Nanos sample);  // no allocation

  struct Summary {
    std::uint64_t count = 0;
    double p50_ms = 0, p99_ms = 0, max_ms = 0, mean_ms = 0;
  };
  // Nearest-rank percentiles over the kept samples.
  Summary summary() const;
  std::vector<double> samples_ms() const;  // the kept samples, in milliseconds

 private:
  std::string name_;
  std::vector<Nanos> samples_;
  std::size_t next_ = 0;
  std::uint64_t count_ = 0;
  Nanos max_ = 0;
  double sum_ = 0;
};

// One periodic thread's (or simulated stage's) timing.
struct PeriodicStats {
  PeriodicStats(std::string name, Nanos period, std::size_t capacity);
  std::string name;
  Nanos period;
  std::uint64_t ticks = 0;
  std::uint64_t deadline_misses = 0;  // the body ended after the next deadline
  std::uint64_t skipped_periods = 0;  // deadlines dropped to catch up after a miss
  LatencySeries jitter;               // wake-up time minus deadline
};

struct LoopMetrics {
  explicit LoopMetrics(std::size_t capacity);

  LatencySeries capture, mask, inference, smoothing, send, camera_to_command;
  PeriodicStats capture_thread, policy_thread, command_thread;

  std::vector<const LatencySeries*> stages() const;
  std::vector<PeriodicStats*> threads();
  std::vector<const PeriodicStats*> threads() const;
};

// Extra named totals for the report (watchdog and safety counts, ...).
using MetricCounters = std::vector<std::pair<std::string, double>>;

// The exit table: one row per stage (count, p50, p99, max in ms), then one per thread
// (period, ticks, deadline misses, jitter p50/p99/max).
void print_metrics_table(std::FILE* out, const LoopMetrics& metrics);
// Further top-level entries of metrics.json: name -> the JSON text of its value (the task
// interpretation).
using MetricSections = std::vector<std::pair<std::string, std::string>>;

// metrics.json: {"stages": {...}, "threads": {...}, "counters": {...}, sections...} (written
// atomically).
void write_metrics_json(const std::string& path, const LoopMetrics& metrics, const MetricCounters& counters,
                        const MetricSections& sections = {});

}  // namespace omni::robot
