#include "omni/kernels/cpu_features.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>

#if defined(__x86_64__)
#include <cpuid.h>
#endif

namespace omni::kernels {
namespace {

#if defined(__x86_64__)
// XCR0: which register state the OS saves on a context switch.
uint64_t read_xcr0() {
  uint32_t eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (uint64_t{edx} << 32) | eax;
}

CpuFeatures detect() {
  CpuFeatures f;
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return f;
  const bool fma = ecx & bit_FMA;
  const bool osxsave = ecx & bit_OSXSAVE;
  const bool avx = ecx & bit_AVX;
  if (!osxsave || !avx) return f;
  const uint64_t xcr0 = read_xcr0();
  const bool os_ymm = (xcr0 & 0x6) == 0x6;            // SSE + AVX state
  const bool os_zmm = (xcr0 & 0xe6) == 0xe6;          // + opmask, ZMM_Hi256, Hi16_ZMM
  if (!__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return f;
  const unsigned leaf7_subleaves = eax;
  const bool avx2 = ebx & bit_AVX2;
  f.avx2_fma = avx2 && fma && os_ymm;
  const bool avx512 = (ebx & bit_AVX512F) && (ebx & bit_AVX512BW) && (ebx & bit_AVX512DQ) && (ebx & bit_AVX512VL);
  f.avx512 = f.avx2_fma && avx512 && os_zmm;
  f.avx512_vnni = f.avx512 && (ecx & (1u << 11));
  if (f.avx512 && leaf7_subleaves >= 1 && __get_cpuid_count(7, 1, &eax, &ebx, &ecx, &edx)) f.avx512_bf16 = eax & (1u << 5);
  return f;
}
#else
CpuFeatures detect() {
  CpuFeatures f;
#if defined(__aarch64__)
  f.neon = true;
#endif
  return f;
}
#endif

Isa initial_cap() {
  if (const char* env = std::getenv("OMNI_ISA")) {
    if (const std::optional<Isa> isa = parse_isa(env)) return *isa;
    // A typo must not silently measure the wrong code path.
    std::fprintf(stderr, "omni: ignoring OMNI_ISA=%s (expected reference, neon, avx2 or avx512)\n", env);
  }
  return Isa::kAvx512;  // no cap: the best the CPU has
}

std::atomic<Isa>& cap() {
  static std::atomic<Isa> value{initial_cap()};
  return value;
}

}  // namespace

const CpuFeatures& cpu_features() {
  static const CpuFeatures features = detect();
  return features;
}

bool isa_available(Isa isa) {
  const CpuFeatures& f = cpu_features();
  switch (isa) {
    case Isa::kReference: return true;
    case Isa::kNeon: return f.neon;
    case Isa::kAvx2: return f.avx2_fma;
    case Isa::kAvx512: return f.avx512;
  }
  return false;
}

std::vector<Isa> available_isas() {
  std::vector<Isa> out;
  for (Isa isa : {Isa::kReference, Isa::kNeon, Isa::kAvx2, Isa::kAvx512}) {
    if (isa_available(isa)) out.push_back(isa);
  }
  return out;
}

Isa active_isa() { return active_isa(Isa::kAvx512); }

Isa active_isa(Isa session_limit) {
  const Isa limit = std::min(isa_cap(), session_limit);
  Isa best = Isa::kReference;
  for (Isa isa : available_isas()) {
    if (static_cast<int>(isa) <= static_cast<int>(limit)) best = isa;
  }
  return best;
}

void set_isa_cap(Isa c) { cap().store(c); }
Isa isa_cap() { return cap().load(); }

std::string_view isa_name(Isa isa) {
  switch (isa) {
    case Isa::kReference: return "reference";
    case Isa::kNeon: return "neon";
    case Isa::kAvx2: return "avx2";
    case Isa::kAvx512: return "avx512";
  }
  return "unknown";
}

std::optional<Isa> parse_isa(std::string_view name) {
  for (Isa isa : {Isa::kReference, Isa::kNeon, Isa::kAvx2, Isa::kAvx512}) {
    if (name == isa_name(isa)) return isa;
  }
  return std::nullopt;
}

}  // namespace omni::kernels
