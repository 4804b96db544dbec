#include "loop/metrics.h"

#include <algorithm>
#include <cmath>

#include "omni/durable_file.h"
#include "omni/error.h"

namespace omni::robot {

LatencySeries::LatencySeries(std::string name, std::size_t capacity)
    : name_(std::move(name)), samples_(std::max<std::size_t>(capacity, 1)) {}

void LatencySeries::record(Nanos sample) {
  samples_[next_] = sample;
  next_ = next_ + 1 == samples_.size() ? 0 : next_ + 1;
  ++count_;
  max_ = std::max(max_, sample);
  sum_ += static_cast<double>(sample);
}

std::vector<double> LatencySeries::samples_ms() const {
  const std::size_t kept = static_cast<std::size_t>(std::min<std::uint64_t>(count_, samples_.size()));
  std::vector<double> ms(kept);
  for (std::size_t i = 0; i < kept; ++i) ms[i] = static_cast<double>(samples_[i]) * 1e-6;
  return ms;
}

LatencySeries::Summary LatencySeries::summary() const {
  Summary s;
  s.count = count_;
  if (count_ == 0) return s;
  std::vector<double> sorted = samples_ms();
  std::sort(sorted.begin(), sorted.end());
  const auto rank = [&](double p) {
    const std::size_t r = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
    return sorted[std::clamp<std::size_t>(r, 1, sorted.size()) - 1];
  };
  s.p50_ms = rank(0.50);
  s.p99_ms = rank(0.99);
  s.max_ms = static_cast<double>(max_) * 1e-6;
  s.mean_ms = sum_ / static_cast<double>(count_) * 1e-6;
  return s;
}

PeriodicStats::PeriodicStats(std::string name_, Nanos period_, std::size_t capacity)
    : name(std::move(name_)), period(period_), jitter(name + " jitter", capacity) {}

LoopMetrics::LoopMetrics(std::size_t capacity)
    : capture("capture", capacity),
      mask("mask", capacity),
      inference("inference", capacity),
      smoothing("smoothing", capacity),
      send("send", capacity),
      camera_to_command("camera->command", capacity),
      capture_thread("capture", 0, capacity),
      policy_thread("policy", 0, capacity),
      command_thread("command", 0, capacity) {}

std::vector<const LatencySeries*> LoopMetrics::stages() const {
  return {&capture, &mask, &inference, &smoothing, &send, &camera_to_command};
}
std::vector<PeriodicStats*> LoopMetrics::threads() { return {&capture_thread, &policy_thread, &command_thread}; }
std::vector<const PeriodicStats*> LoopMetrics::threads() const {
  return {&capture_thread, &policy_thread, &command_thread};
}

void print_metrics_table(std::FILE* out, const LoopMetrics& metrics) {
  std::fprintf(out, "%-16s %8s %9s %9s %9s\n", "stage", "count", "p50 ms", "p99 ms", "max ms");
  for (const LatencySeries* series : metrics.stages()) {
    const LatencySeries::Summary s = series->summary();
    std::fprintf(out, "%-16s %8llu %9.3f %9.3f %9.3f\n", series->name().c_str(), static_cast<unsigned long long>(s.count),
                 s.p50_ms, s.p99_ms, s.max_ms);
  }
  std::fprintf(out, "%-16s %9s %7s %8s %8s %9s %9s %9s\n", "thread", "period ms", "ticks", "missed", "skipped",
               "jit p50", "jit p99", "jit max");
  for (const PeriodicStats* t : metrics.threads()) {
    const LatencySeries::Summary j = t->jitter.summary();
    std::fprintf(out, "%-16s %9.3f %7llu %8llu %8llu %9.3f %9.3f %9.3f\n", t->name.c_str(), to_seconds(t->period) * 1e3,
                 static_cast<unsigned long long>(t->ticks), static_cast<unsigned long long>(t->deadline_misses),
                 static_cast<unsigned long long>(t->skipped_periods), j.p50_ms, j.p99_ms, j.max_ms);
  }
}

namespace {

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string json_summary(const LatencySeries::Summary& s) {
  return "{\"count\": " + std::to_string(s.count) + ", \"p50_ms\": " + json_number(s.p50_ms) +
         ", \"p99_ms\": " + json_number(s.p99_ms) + ", \"max_ms\": " + json_number(s.max_ms) +
         ", \"mean_ms\": " + json_number(s.mean_ms) + "}";
}

// Names here are ours (stage, thread and counter names), never user text with quotes.
std::string quoted(const std::string& s) { return "\"" + s + "\""; }

}  // namespace

void write_metrics_json(const std::string& path, const LoopMetrics& metrics, const MetricCounters& counters,
                        const MetricSections& sections) {
  std::string json = "{\n  \"stages\": {\n";
  const auto stages = metrics.stages();
  for (std::size_t i = 0; i < stages.size(); ++i) {
    json += "    " + quoted(stages[i]->name()) + ": " + json_summary(stages[i]->summary()) +
            (i + 1 < stages.size() ? ",\n" : "\n");
  }
  json += "  },\n  \"threads\": {\n";
  const auto threads = metrics.threads();
  for (std::size_t i = 0; i < threads.size(); ++i) {
    const PeriodicStats& t = *threads[i];
    json += "    " + quoted(t.name) + ": {\"period_ms\": " + json_number(to_seconds(t.period) * 1e3) +
            ", \"ticks\": " + std::to_string(t.ticks) + ", \"deadline_misses\": " + std::to_string(t.deadline_misses) +
            ", \"skipped_periods\": " + std::to_string(t.skipped_periods) +
            ", \"jitter\": " + json_summary(t.jitter.summary()) + "}" + (i + 1 < threads.size() ? ",\n" : "\n");
  }
  json += "  },\n  \"counters\": {\n";
  for (std::size_t i = 0; i < counters.size(); ++i) {
    json += "    " + quoted(counters[i].first) + ": " + json_number(counters[i].second) +
            (i + 1 < counters.size() ? ",\n" : "\n");
  }
  json += "  }";
  for (const auto& [name, value] : sections) json += ",\n  " + quoted(name) + ": " + value;
  json += "\n}\n";
  write_file_durably(path, json);
}

}  // namespace omni::robot
