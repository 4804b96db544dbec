// omni-conformance: runs ONNX backend node test cases (a folder with model.onnx and
// test_data_set_*/input_*.pb, output_*.pb TensorProtos) through the converter and a Session,
// comparing every output with |actual - expected| <= atol + rtol * |expected| (rtol 1e-3,
// atol 1e-5; integer and bool outputs exactly; NaN matches NaN).
//
// How a case is run:
// - Our shapes are static and shape-like inputs (Reshape's shape, Slice's starts, ...) must
//   be constants, so integer (int64/int32) graph inputs are baked into the model as
//   initializers holding the test data's values before conversion. So are scalar (rank-0)
//   inputs of any dtype: in these cases they are parameters that our ops take as constants
//   (Clip's min/max, Dropout's ratio/training_mode). Every other input is fed at run time,
//   its shape taken from the test data.
// - The cases run in a worker child process, so a crash or hang (a per-case timeout) fails
//   that case and the run goes on in a new worker.
// - Result per case: PASS; FAIL with the max abs error (or the error, crash or timeout);
//   UNSUPPORTED with the reason: the converter refused an op, op version, dtype or attribute
//   kind (onnx_import::UnsupportedError), or an op deliberately refused the node: a dtype
//   other than float32 (the shape inference message "... has dtype X, expected one of ...";
//   our compute dtype is float32) or a message saying "not supported" (e.g. training mode).
//   Those are outside our op set rather than bugs; every other error is a FAIL.
//
// The last line is "N passed, M failed, K skipped" (K: unsupported). With --expect FILE
// (one case name a line), the run fails if any listed case does not pass.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/omni.h"
#include "omni/onnx_import/convert.h"

namespace {

namespace fs = std::filesystem;
using omni::onnx_import::Tensor;

constexpr double kRtol = 1e-3;
constexpr double kAtol = 1e-5;

enum class Status { kPass, kFail, kUnsupported };

struct CaseResult {
  Status status = Status::kFail;
  std::string detail;
  bool ops_supported = true;  // every op (and op version) of the model is in our op set
};

struct Options {
  std::vector<std::string> dirs;
  std::optional<std::regex> filter;
  std::string expect_file;
  bool fork_cases = true;
  unsigned timeout_s = 60;
  omni::KernelChoice kernels = omni::KernelChoice::kFastest;
};

struct UsageError {
  std::string message;
};

constexpr const char* kHelp = R"(Usage: omni-conformance DIR... [options]

Runs ONNX backend test cases: each DIR is a case folder (model.onnx, test_data_set_*/) or a
folder of case folders (e.g. /usr/share/libonnx-testdata/data/node). Prints one line per
case, PASS / FAIL <max error or error> / UNSUPPORTED <reason>, then the summary line
"N passed, M failed, K skipped". Integer graph inputs are baked in as constants from the
test data (our shapes are static). The cases run in a worker process: a case that crashes
or hangs fails, and the run goes on.

Options:
  --filter REGEX       run only the cases whose name matches REGEX (ECMAScript, search)
  --expect FILE        fail unless every case named in FILE (one a line, # comments)
                       passes; cases outside --filter are not checked
  --kernels K          fastest (default) or reference
  --timeout SECONDS    per-case time limit (default 60)
  --no-fork            run the cases in this process, not in a worker process (for
                       debugging; a crash ends the run)
  -h, --help           print this help and exit

Exit status: 0 if all went as required (with --expect: every listed case passed; without:
no case failed), 1 otherwise, 2 for a usage error, 77 (skip) if a DIR does not exist.
)";

// ---- reading a case ----

onnx::TensorProto read_tensor_proto(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  omni::check(in.good(), "cannot open " + path.string());
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  onnx::TensorProto proto;
  omni::check(bytes.size() < (1u << 31) && proto.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())),
              path.string() + " is not a TensorProto");
  return proto;
}

// input_0.pb, input_1.pb, ... in index order.
std::vector<onnx::TensorProto> read_numbered(const fs::path& dir, const std::string& prefix) {
  std::vector<onnx::TensorProto> protos;
  for (size_t k = 0;; ++k) {
    const fs::path path = dir / (prefix + std::to_string(k) + ".pb");
    if (!fs::exists(path)) return protos;
    protos.push_back(read_tensor_proto(path));
  }
}

std::vector<fs::path> data_sets(const fs::path& case_dir) {
  std::vector<fs::path> sets;
  for (const auto& entry : fs::directory_iterator(case_dir)) {
    if (entry.is_directory() && entry.path().filename().string().starts_with("test_data_set_")) sets.push_back(entry.path());
  }
  std::sort(sets.begin(), sets.end());
  return sets;
}

bool is_tensor_typed(const onnx::ValueInfoProto& info) { return info.has_type() && info.type().has_tensor_type(); }

// ---- comparing ----

float half_to_float(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16, exponent = (h >> 10) & 0x1fu, mantissa = h & 0x3ffu;
  float magnitude;
  if (exponent == 0) {
    magnitude = std::ldexp(static_cast<float>(mantissa), -24);
  } else if (exponent == 31) {
    magnitude = mantissa ? std::nanf("") : INFINITY;
  } else {
    magnitude = std::ldexp(static_cast<float>(mantissa | 0x400u), static_cast<int>(exponent) - 25);
  }
  return sign ? -magnitude : magnitude;
}

// Element i of a tensor as a double (for reporting and float comparison).
double element(omni::DType dtype, const std::byte* data, size_t i) {
  switch (dtype) {
    case omni::DType::kFloat32: return reinterpret_cast<const float*>(data)[i];
    case omni::DType::kFloat16: return half_to_float(reinterpret_cast<const uint16_t*>(data)[i]);
    case omni::DType::kBFloat16: {
      const uint32_t bits = static_cast<uint32_t>(reinterpret_cast<const uint16_t*>(data)[i]) << 16;
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return f;
    }
    case omni::DType::kInt8: return static_cast<double>(reinterpret_cast<const int8_t*>(data)[i]);
    case omni::DType::kUInt8: return reinterpret_cast<const uint8_t*>(data)[i];
    case omni::DType::kInt32: return reinterpret_cast<const int32_t*>(data)[i];
    case omni::DType::kInt64: return static_cast<double>(reinterpret_cast<const int64_t*>(data)[i]);
    case omni::DType::kBool: return reinterpret_cast<const uint8_t*>(data)[i] != 0;
  }
  return 0;
}

bool is_float(omni::DType t) {
  return t == omni::DType::kFloat32 || t == omni::DType::kFloat16 || t == omni::DType::kBFloat16;
}

std::string shape_string(std::span<const int64_t> shape) { return omni::graph::to_string(omni::graph::Shape(shape.begin(), shape.end())); }

std::string format_double(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Compares one output; returns a failure description (empty: it matches) and updates the max error.
std::string compare(const omni::TensorView& actual, const Tensor& expected, double& max_error) {
  const std::string name = "output '" + std::string(actual.name()) + "'";
  if (actual.dtype() != expected.dtype) {
    return name + " is " + std::string(omni::dtype_name(actual.dtype())) + ", expected " +
           std::string(omni::dtype_name(expected.dtype));
  }
  if (!std::equal(actual.shape().begin(), actual.shape().end(), expected.shape.begin(), expected.shape.end())) {
    return name + " has shape " + shape_string(actual.shape()) + ", expected " + omni::graph::to_string(expected.shape);
  }
  const auto* a = static_cast<const std::byte*>(actual.data());
  const std::byte* e = expected.data.data();
  std::string first_bad;
  for (size_t i = 0; i < actual.numel(); ++i) {
    const double x = element(actual.dtype(), a, i), y = element(expected.dtype, e, i);
    bool ok;
    double error;
    if (std::isnan(y) || std::isnan(x)) {
      ok = std::isnan(x) && std::isnan(y);
      error = ok ? 0 : INFINITY;
    } else if (std::isinf(y) || std::isinf(x)) {
      ok = x == y;
      error = ok ? 0 : INFINITY;
    } else {
      error = std::fabs(x - y);
      ok = is_float(expected.dtype) ? error <= kAtol + kRtol * std::fabs(y) : x == y;
    }
    max_error = std::max(max_error, error);
    if (!ok && first_bad.empty()) {
      first_bad = name + shape_string(actual.shape()) + " element " + std::to_string(i) + ": got " + format_double(x) +
                  ", expected " + format_double(y);
    }
  }
  return first_bad;
}

// ---- running a case ----

// An op's deliberate refusal: a dtype other than float32, or a feature it says it does not support.
bool is_deliberate_refusal(const std::string& message) {
  static const std::regex dtype_refusal("has dtype (\\w+), expected one of");
  static const std::regex feature_refusal("\\bnot (a )?supported\\b|\\bonly\\b.*\\bis supported\\b");
  std::smatch m;
  return (std::regex_search(message, m, dtype_refusal) && m[1] != "float32") || std::regex_search(message, feature_refusal);
}

CaseResult run_data_set(const onnx::ModelProto& model, const fs::path& case_dir, const fs::path& set_dir,
                        const Options& options) {
  const onnx::GraphProto& g = model.graph();
  std::set<std::string> initializers;
  for (const auto& t : g.initializer()) initializers.insert(t.name());
  std::vector<const onnx::ValueInfoProto*> graph_inputs;
  for (const auto& input : g.input()) {
    if (!initializers.count(input.name())) graph_inputs.push_back(&input);
  }
  for (const auto* info : graph_inputs) {
    if (!is_tensor_typed(*info)) return {Status::kUnsupported, "graph input '" + info->name() + "' is not a tensor"};
  }
  for (const auto& info : g.output()) {
    if (!is_tensor_typed(info)) return {Status::kUnsupported, "graph output '" + info.name() + "' is not a tensor"};
  }
  const std::vector<onnx::TensorProto> input_protos = read_numbered(set_dir, "input_");
  const std::vector<onnx::TensorProto> output_protos = read_numbered(set_dir, "output_");
  if (input_protos.size() != graph_inputs.size()) {
    return {Status::kUnsupported, "the test data has " + std::to_string(input_protos.size()) + " inputs, the graph " +
                                      std::to_string(graph_inputs.size())};
  }

  onnx::ModelProto baked = model;
  omni::onnx_import::ConvertOptions convert_options;
  convert_options.model_dir = case_dir.string();
  std::vector<std::pair<std::string, Tensor>> fed;
  for (size_t k = 0; k < graph_inputs.size(); ++k) {
    const std::string& name = graph_inputs[k]->name();
    Tensor t = omni::onnx_import::decode_tensor(input_protos[k], "test input '" + name + "'", case_dir.string());
    if (t.dtype == omni::DType::kInt64 || t.dtype == omni::DType::kInt32 || t.shape.empty()) {
      onnx::TensorProto* init = baked.mutable_graph()->add_initializer();
      *init = input_protos[k];
      init->set_name(name);
    } else {
      convert_options.input_shapes[name] = t.shape;
      fed.emplace_back(name, std::move(t));
    }
  }

  omni::SessionOptions session_options;
  session_options.kernels = options.kernels;
  omni::Session session = omni::Session::from_graph(omni::onnx_import::convert_model(baked, convert_options), session_options);
  for (const auto& [name, tensor] : fed) {
    const omni::TensorView view = session.input(name);
    omni::check(view.dtype() == tensor.dtype && view.bytes() == tensor.data.size(),
                "input '" + name + "': the session wants " + std::string(omni::dtype_name(view.dtype())) +
                    shape_string(view.shape()) + ", the test data is " + std::string(omni::dtype_name(tensor.dtype)) +
                    omni::graph::to_string(tensor.shape));
    if (view.bytes()) std::memcpy(view.data(), tensor.data.data(), view.bytes());
  }
  session.run();

  if (output_protos.size() != session.num_outputs()) {
    return {Status::kFail, "the model has " + std::to_string(session.num_outputs()) + " outputs, the test data " +
                               std::to_string(output_protos.size())};
  }
  double max_error = 0;
  std::string failure, also_bad;
  for (size_t k = 0; k < output_protos.size(); ++k) {
    const Tensor expected = omni::onnx_import::decode_tensor(output_protos[k], "expected output " + std::to_string(k));
    std::string bad = compare(session.output(k), expected, max_error);
    if (bad.empty()) continue;
    if (failure.empty()) {
      failure = std::move(bad);
    } else {
      also_bad += (also_bad.empty() ? "; also wrong: '" : ", '") + std::string(session.output(k).name()) + "'";
    }
  }
  if (failure.empty()) return {Status::kPass, ""};
  return {Status::kFail, format_double(max_error) + " (" + failure + also_bad + ")"};
}

CaseResult run_case(const fs::path& case_dir, const Options& options) {
  try {
    const onnx::ModelProto model = omni::onnx_import::read_model((case_dir / "model.onnx").string());
    try {
      omni::onnx_import::check_ops_supported(model);  // before the test data's dtypes are looked at
    } catch (const omni::onnx_import::UnsupportedError& e) {
      return {Status::kUnsupported, e.what(), false};
    }
    const std::vector<fs::path> sets = data_sets(case_dir);
    if (sets.empty()) return {Status::kUnsupported, "no test_data_set_* folder"};
    for (const fs::path& set : sets) {
      CaseResult r = run_data_set(model, case_dir, set, options);
      if (r.status != Status::kPass) {
        if (sets.size() > 1) r.detail += " [" + set.filename().string() + "]";
        return r;
      }
    }
    return {Status::kPass, ""};
  } catch (const omni::onnx_import::UnsupportedError& e) {
    return {Status::kUnsupported, e.what()};
  } catch (const omni::Error& e) {
    if (is_deliberate_refusal(e.what())) return {Status::kUnsupported, std::string("refused: ") + e.what()};
    return {Status::kFail, std::string("error: ") + e.what()};
  } catch (const std::exception& e) {
    return {Status::kFail, std::string("error (") + typeid(e).name() + "): " + e.what()};
  }
}

// One-time work the children would otherwise each repeat: ONNX's op schema registry is built
// on first use, protobuf's descriptors too. (No Session here: the kernels' thread pool must not
// start threads in the parent of fork().)
void warm_up_converter() {
  onnx::ModelProto model;
  model.set_ir_version(8);
  model.add_opset_import()->set_version(17);
  onnx::GraphProto* g = model.mutable_graph();
  onnx::ValueInfoProto* x = g->add_input();
  x->set_name("x");
  x->mutable_type()->mutable_tensor_type()->set_elem_type(onnx::TensorProto::FLOAT);
  x->mutable_type()->mutable_tensor_type()->mutable_shape()->add_dim()->set_dim_value(1);
  onnx::NodeProto* node = g->add_node();
  node->set_op_type("Relu");
  node->add_input("x");
  node->add_output("y");
  g->add_output()->set_name("y");
  try {
    const std::string bytes = model.SerializeAsString();
    omni::onnx_import::convert_model(omni::onnx_import::parse_model(std::as_bytes(std::span(bytes.data(), bytes.size()))));
  } catch (const std::exception&) {
    // only the side effects matter
  }
}

// Runs cases in a worker child process: it runs them one after the other and reports each
// result as one line "<index> <status digit><ops-supported digit><detail>". If it crashes or a case takes longer than
// the timeout, that case fails, the worker is replaced, and the run goes on with the next
// case. (One fork per worker, not per case: a fresh process would redo the dynamic linking
// and page copying every time.)
class Worker {
 public:
  Worker(const std::vector<fs::path>& cases, const Options& options) : cases_(cases), options_(options) {}

  // Runs cases[first...]; calls report(index, result) for each in order; returns the index
  // after the last case it reported (a crash or timeout is reported for the case it hit).
  template <typename Report>
  size_t run_from(size_t first, Report&& report) {
    int fds[2];
    if (pipe(fds) != 0) return fail_all(first, std::string("pipe: ") + std::strerror(errno), report);
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    if (pid < 0) {
      close(fds[0]);
      close(fds[1]);
      return fail_all(first, std::string("fork: ") + std::strerror(errno), report);
    }
    if (pid == 0) {
      close(fds[0]);
      serve(first, fds[1]);
    }
    close(fds[1]);
    size_t next = first;
    std::string pending;
    bool timed_out = false;
    while (next < cases_.size()) {
      pollfd pfd{fds[0], POLLIN, 0};
      const int ready = poll(&pfd, 1, static_cast<int>(options_.timeout_s * 1000));
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) {
        timed_out = true;
        kill(pid, SIGKILL);
        break;
      }
      char buf[4096];
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // the worker ended
      pending.append(buf, static_cast<size_t>(n));
      for (size_t eol; (eol = pending.find('\n')) != std::string::npos; pending.erase(0, eol + 1)) {
        const std::string line = pending.substr(0, eol);
        const size_t space = line.find(' ');
        if (space == std::string::npos || space + 2 >= line.size()) continue;
        const int status = line[space + 1] - '0';
        if (status < 0 || status > 2) continue;
        report(next, CaseResult{static_cast<Status>(status), line.substr(space + 3), line[space + 2] == '1'});
        ++next;
      }
    }
    close(fds[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (next < cases_.size()) {
      std::string why;
      if (timed_out) {
        why = "timed out after " + std::to_string(options_.timeout_s) + " s";
      } else if (WIFSIGNALED(status)) {
        why = "crashed: signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
      } else {
        why = "the worker process exited with status " + std::to_string(WEXITSTATUS(status)) + " during this case";
      }
      report(next, CaseResult{Status::kFail, why});
      ++next;
    }
    return next;
  }

 private:
  [[noreturn]] void serve(size_t first, int fd) {
    for (size_t i = first; i < cases_.size(); ++i) {
      CaseResult r = run_case(cases_[i], options_);
      std::replace(r.detail.begin(), r.detail.end(), '\n', ' ');
      const std::string line = std::to_string(i) + " " + std::to_string(static_cast<int>(r.status)) +
                               (r.ops_supported ? "1" : "0") + r.detail + "\n";
      for (size_t done = 0; done < line.size();) {
        const ssize_t n = write(fd, line.data() + done, line.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) _exit(1);
        done += static_cast<size_t>(n);
      }
    }
    _exit(0);  // no atexit handlers, no flushing of the parent's stdio buffers
  }

  template <typename Report>
  size_t fail_all(size_t first, const std::string& why, Report&& report) {
    for (size_t i = first; i < cases_.size(); ++i) report(i, CaseResult{Status::kFail, why});
    return cases_.size();
  }

  const std::vector<fs::path>& cases_;
  const Options& options_;
};

// ---- the command line ----

Options parse_args(int argc, char** argv, bool& help) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError{arg + " needs a value"};
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") {
      help = true;
      return options;
    } else if (arg == "--filter") {
      try {
        options.filter.emplace(value());
      } catch (const std::regex_error& e) {
        throw UsageError{"--filter: not a regular expression: " + std::string(e.what())};
      }
    } else if (arg == "--expect") {
      options.expect_file = value();
    } else if (arg == "--kernels") {
      const std::string k = value();
      if (k == "fastest") {
        options.kernels = omni::KernelChoice::kFastest;
      } else if (k == "reference") {
        options.kernels = omni::KernelChoice::kReference;
      } else {
        throw UsageError{"--kernels wants fastest or reference, got '" + k + "'"};
      }
    } else if (arg == "--timeout") {
      const std::string t = value();
      char* end = nullptr;
      const unsigned long s = std::strtoul(t.c_str(), &end, 10);
      if (t.empty() || *end || s == 0 || s > 3600) throw UsageError{"--timeout wants 1..3600 seconds, got '" + t + "'"};
      options.timeout_s = static_cast<unsigned>(s);
    } else if (arg == "--no-fork") {
      options.fork_cases = false;
    } else if (arg.size() > 1 && arg[0] == '-') {
      throw UsageError{"unknown option '" + arg + "'"};
    } else {
      options.dirs.push_back(arg);
    }
  }
  if (options.dirs.empty()) throw UsageError{"no DIR given"};
  return options;
}

std::vector<std::string> read_expect_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError{"cannot open --expect file '" + path + "'"};
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);) {
    line.erase(0, line.find_first_not_of(" \t\r"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (!line.empty() && line[0] != '#') names.push_back(line);
  }
  return names;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  std::vector<std::string> expected;
  try {
    bool help = false;
    options = parse_args(argc, argv, help);
    if (help) {
      std::fputs(kHelp, stdout);
      return 0;
    }
    if (!options.expect_file.empty()) expected = read_expect_file(options.expect_file);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "omni-conformance: %s\nTry 'omni-conformance --help'.\n", e.message.c_str());
    return 2;
  }

  std::vector<fs::path> cases;
  for (const std::string& dir : options.dirs) {
    if (!fs::is_directory(dir)) {
      std::printf("omni-conformance: %s does not exist: skipped\n", dir.c_str());
      return 77;
    }
    if (fs::exists(fs::path(dir) / "model.onnx")) {
      cases.emplace_back(dir);
      continue;
    }
    std::vector<fs::path> found;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory() && fs::exists(entry.path() / "model.onnx")) found.push_back(entry.path());
    }
    std::sort(found.begin(), found.end());
    cases.insert(cases.end(), found.begin(), found.end());
  }

  if (options.fork_cases) warm_up_converter();
  const auto start = std::chrono::steady_clock::now();
  std::vector<fs::path> selected;
  for (const fs::path& dir : cases) {
    if (!options.filter || std::regex_search(dir.filename().string(), *options.filter)) selected.push_back(dir);
  }
  std::map<std::string, Status> results;
  size_t passed = 0, failed = 0, skipped = 0, in_scope = 0, in_scope_passed = 0;
  auto report = [&](size_t index, CaseResult r) {
    const std::string name = selected[index].filename().string();
    std::replace(r.detail.begin(), r.detail.end(), '\n', ' ');
    const char* label = r.status == Status::kPass ? "PASS" : r.status == Status::kFail ? "FAIL" : "UNSUPPORTED";
    std::printf("%s %s%s%s\n", label, name.c_str(), r.detail.empty() ? "" : " ", r.detail.c_str());
    std::fflush(stdout);
    (r.status == Status::kPass ? passed : r.status == Status::kFail ? failed : skipped) += 1;
    results[name] = r.status;
    in_scope += r.ops_supported;
    in_scope_passed += r.ops_supported && r.status == Status::kPass;
  };
  if (options.fork_cases) {
    Worker worker(selected, options);
    for (size_t next = 0; next < selected.size();) next = worker.run_from(next, report);
  } else {
    for (size_t i = 0; i < selected.size(); ++i) report(i, run_case(selected[i], options));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  bool ok = failed == 0;
  if (!options.expect_file.empty()) {
    ok = true;
    size_t regressions = 0;
    for (const std::string& name : expected) {
      if (options.filter && !std::regex_search(name, *options.filter)) continue;
      const auto it = results.find(name);
      if (it != results.end() && it->second == Status::kPass) continue;
      ok = false;
      ++regressions;
      std::printf("REGRESSION %s is expected to pass but %s\n", name.c_str(),
                  it == results.end() ? "was not found" : it->second == Status::kFail ? "failed" : "is unsupported");
    }
    size_t unlisted = 0;
    const std::set<std::string> listed(expected.begin(), expected.end());
    for (const auto& [name, status] : results) unlisted += status == Status::kPass && !listed.count(name);
    std::printf("expect: %zu of %zu listed cases did not pass; %zu passing cases are not listed in %s\n", regressions,
                expected.size(), unlisted, options.expect_file.c_str());
  }
  std::printf("in scope: %zu cases use only ops of our op set; %zu of them pass\n", in_scope, in_scope_passed);
  std::printf("time: %.1f s for %zu cases\n", seconds, passed + failed + skipped);
  std::printf("%zu passed, %zu failed, %zu skipped\n", passed, failed, skipped);
  return ok ? 0 : 1;
}
