// What SIMD the CPU offers, and how much of it the optimized kernels may use.
//
// A session chooses its kernels at load for one ISA (PrepareContext::isa(), what the kernels'
// supports() ask): the best the CPU has that is neither above the session's
// SessionOptions::max_isa nor above the process-wide cap, so it keeps that code path. The cap
// exists so tests, benchmarks and users can force a path on one machine without touching
// the code: the environment variable OMNI_ISA=reference|avx2|avx512|neon sets it at start-up,
// set_isa_cap() changes it later. The active ISA is the best one the CPU has that is not
// above the cap, in the order reference < neon < avx2 < avx512 (an x86 cap on aarch64 means
// NEON; a cap of neon on x86 means the reference kernels).
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace omni::kernels {

enum class Isa {
  kReference = 0,  // no hand-written SIMD: the reference kernels
  kNeon = 1,       // aarch64 Advanced SIMD (always present on aarch64)
  kAvx2 = 2,       // x86-64 AVX2 + FMA3
  kAvx512 = 3,     // x86-64 AVX-512 F/BW/DQ/VL (+ FMA)
};

struct CpuFeatures {
  bool avx2_fma = false;  // AVX2 and FMA3, with the OS saving YMM state
  bool avx512 = false;    // AVX-512 F, BW, DQ, VL, with the OS saving ZMM and opmask state
  bool avx512_bf16 = false;  // and AVX512-BF16 (vdpbf16ps): the bf16 GEMM's native micro-kernel
  bool avx512_vnni = false;  // and AVX512-VNNI (vpdpbusd): the int8 GEMM's micro-kernel
  bool neon = false;
};

// Detected once (cpuid + xgetbv on x86-64; NEON is part of aarch64).
const CpuFeatures& cpu_features();
bool isa_available(Isa isa);
// The ISAs this CPU runs, reference first, best last.
std::vector<Isa> available_isas();

// The best available ISA not above the cap (nor above `limit`).
Isa active_isa();
Isa active_isa(Isa limit);
// Caps the ISA for kernels chosen from now on (sessions already loaded keep theirs).
void set_isa_cap(Isa cap);
Isa isa_cap();

std::string_view isa_name(Isa isa);
std::optional<Isa> parse_isa(std::string_view name);

}  // namespace omni::kernels
