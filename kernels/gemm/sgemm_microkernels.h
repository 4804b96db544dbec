// The micro-kernels this build has, one per file in kernels/x86/ and kernels/arm/ (each
// compiled with its ISA's flags). Only the portable driver (sgemm.cpp) and tests name them.
#pragma once

#include <span>

#include "sgemm.h"

namespace omni::kernels::gemm {

#if defined(__x86_64__)
extern const SgemmMicroKernelInfo sgemm_6x16_avx2;
extern const SgemmMicroKernelInfo sgemm_8x32_avx512;
extern const SgemmMicroKernelInfo sgemm_12x32_avx512;
extern const SgemmMicroKernelInfo bf16_gemm_12x32_avx512bf16;
extern const SgemmMicroKernelInfo bf16_gemm_12x32_avx512;
extern const SgemmMicroKernelInfo bf16_gemm_4x16_avx2;
extern const SgemmMicroKernelInfo qu8s8_gemm_12x32_avx512vnni;
extern const SgemmMicroKernelInfo qs8u8_gemm_12x32_avx512vnni;
#endif
#if defined(__aarch64__)
extern const SgemmMicroKernelInfo sgemm_8x8_neon;
#endif

// Every micro-kernel of this build, whether or not the CPU runs it (check runs_here).
std::span<const SgemmMicroKernelInfo* const> all_sgemm_microkernels();

}  // namespace omni::kernels::gemm
