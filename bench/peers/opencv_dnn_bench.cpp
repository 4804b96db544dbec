// OpenCV DNN peer: cv::dnn::readNetFromONNX on the same ONNX file as every other peer, the
// same .npy inputs, cv::setNumThreads(N), the OpenCV backend on the CPU. Prints the latency
// and memory and a last line "RESULT {json}" for compare.sh. An ONNX importer rejection (an op
// OpenCV does not support) is printed as "UNSUPPORTED <message>" with exit status 3.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>

#include "omni/npy.h"

namespace {

constexpr const char* kUsage = R"(usage: opencv_dnn_bench MODEL.onnx [options]
  --input NAME=FILE.npy  graph input NAME (repeatable; float32 or uint8)
  --threads N            cv::setNumThreads(N) (default 1)
  --runs R               timed runs (default 10) after --warmup W runs (default 1)
  --warmup W
  --output-dir DIR       write the first output as DIR/NAME.npy (NAME from --output-name)
  --output-name NAME     (default "output")
)";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "opencv_dnn_bench: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

int parse_count(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end || v < 0 || v > 1'000'000) usage_error(flag + " takes a count, got '" + text + "'");
  return static_cast<int>(v);
}

long peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss * 1024L;  // Linux reports kilobytes
}

cv::Mat to_mat(const omni::NpyArray& a, const std::string& path) {
  int type = 0;
  if (a.dtype == omni::DType::kFloat32) {
    type = CV_32F;
  } else if (a.dtype == omni::DType::kUInt8) {
    type = CV_8U;
  } else {
    throw std::runtime_error(path + ": only float32 and uint8 inputs are supported");
  }
  std::vector<int> dims(a.shape.begin(), a.shape.end());
  if (dims.empty()) dims.push_back(1);
  cv::Mat m(static_cast<int>(dims.size()), dims.data(), type);
  std::copy(a.data.begin(), a.data.end(), m.data);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model, output_dir, output_name = "output";
  std::vector<std::pair<std::string, std::string>> inputs;
  int threads = 1, runs = 10, warmup = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--input") {
      const std::string v = next();
      const size_t eq = v.find('=');
      if (eq == std::string::npos || eq == 0) usage_error("--input takes NAME=FILE.npy, got '" + v + "'");
      inputs.emplace_back(v.substr(0, eq), v.substr(eq + 1));
    } else if (a == "--threads") {
      threads = std::max(1, parse_count(a, next()));
    } else if (a == "--runs") {
      runs = std::max(1, parse_count(a, next()));
    } else if (a == "--warmup") {
      warmup = parse_count(a, next());
    } else if (a == "--output-dir") {
      output_dir = next();
    } else if (a == "--output-name") {
      output_name = next();
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (model.empty()) {
      model = a;
    } else {
      usage_error("more than one model given");
    }
  }
  if (model.empty()) usage_error("no model given");

  try {
    cv::setNumThreads(threads);
    std::vector<std::pair<std::string, cv::Mat>> blobs;
    for (const auto& [name, path] : inputs) blobs.emplace_back(name, to_mat(omni::read_npy(path), path));
    const long rss_before = peak_rss_bytes();
    cv::dnn::Net net;
    try {
      net = cv::dnn::readNetFromONNX(model);
    } catch (const cv::Exception& e) {
      std::printf("UNSUPPORTED %s\n", e.what());
      return 3;
    }
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    for (const auto& [name, blob] : blobs) net.setInput(blob, name);
    const std::vector<std::string> out_names = net.getUnconnectedOutLayersNames();
    std::vector<cv::Mat> outs;
    try {
      for (int r = 0; r < warmup; ++r) net.forward(outs, out_names);
    } catch (const cv::Exception& e) {
      std::printf("UNSUPPORTED %s\n", e.what());  // shape inference or layer setup failed
      return 3;
    }
    using clock = std::chrono::steady_clock;
    std::vector<double> times;
    for (int r = 0; r < runs; ++r) {
      const auto t0 = clock::now();
      net.forward(outs, out_names);
      times.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
    }
    const long peak = peak_rss_bytes();
    if (!output_dir.empty() && !outs.empty()) {
      std::filesystem::create_directories(output_dir);
      const cv::Mat out = outs.front().isContinuous() ? outs.front() : outs.front().clone();
      if (out.type() != CV_32F) throw std::runtime_error("first output is not float32");
      std::vector<int64_t> shape(out.size.p, out.size.p + out.dims);
      omni::write_npy((std::filesystem::path(output_dir) / (output_name + ".npy")).string(), omni::DType::kFloat32, shape,
                      out.data);
    }
    std::sort(times.begin(), times.end());
    const double median = times[(times.size() - 1) / 2];
    std::printf("opencv %s: %s (%d thread%s)\n", CV_VERSION, model.c_str(), threads, threads == 1 ? "" : "s");
    std::printf("latency over %d runs: median %.3f ms, min %.3f ms\n", runs, median, times.front());
    std::printf("RESULT {\"peer\": \"opencv_dnn\", \"version\": \"%s\", \"threads\": %d, \"runs\": %d, \"median_ms\": %.6f, "
                "\"min_ms\": %.6f, \"peak_rss_bytes\": %ld, \"rss_increase_bytes\": %ld}\n",
                CV_VERSION, threads, runs, median, times.front(), peak, peak - rss_before);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "opencv_dnn_bench: error: %s\n", e.what());
    return 1;
  }
}
