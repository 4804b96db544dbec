// omni-parity: the policy parity check of policy_parity.h on a directory in the golden layout,
// for the full-size test (full_size_parity.py) and by hand.
//
//   omni-parity DIR VARIANT... [--work DIR] [--reference] [--threads N] [--tasks N]
//              [--attention-reported-only]
//
// Prints every comparison, the .omni size and the mean run() time; exits 1 if any fails.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "policy_parity.h"

int main(int argc, char** argv) {
  std::string dir;
  std::vector<std::string> variants;
  omni::parity::PolicyOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "omni-parity: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--work") {
      options.work_dir = next();
    } else if (a == "--reference") {
      options.session.kernels = omni::KernelChoice::kReference;
    } else if (a == "--threads") {
      options.session.threads = std::atoi(next().c_str());
    } else if (a == "--attention-reported-only") {
      options.attention_required = false;
    } else if (a == "--tasks") {
      options.max_tasks = std::atoi(next().c_str());
    } else if (dir.empty()) {
      dir = a;
    } else {
      variants.push_back(a);
    }
  }
  if (dir.empty() || variants.empty()) {
    std::fprintf(stderr,
                 "usage: omni-parity DIR VARIANT... [--work DIR] [--reference] [--threads N] [--tasks N]\n"
                 "                   [--attention-reported-only]\n");
    return 2;
  }
  bool ok = true;
  for (const std::string& variant : variants) {
    try {
      const omni::parity::PolicyReport r = omni::parity::check_policy(dir, variant, options);
      std::printf("%s %s: %zu DABN layers, model file %zu bytes, convert %.1f s, load %.2f s, run() %.3f s (mean of %zu)\n",
                  dir.c_str(), variant.c_str(), r.dabn_layers, r.model_file_bytes, r.convert_seconds, r.load_seconds,
                  r.run_seconds, r.runs);
      for (const auto& c : r.comparisons) std::printf("  %s %s\n", variant.c_str(), describe(c).c_str());
      ok = ok && r.all_passed();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "omni-parity: %s %s: %s\n", dir.c_str(), variant.c_str(), e.what());
      ok = false;
    }
    std::fflush(stdout);
  }
  return ok ? 0 : 1;
}
