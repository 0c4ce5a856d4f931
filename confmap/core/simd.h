// Compiler hints for the few row loops whose speed is the frame rate's: kernels compiled for AVX2
// and for the x86-64 baseline, picked by the loader for the CPU at hand; loops whose buffers the
// caller guarantees not to overlap; helpers that must inline into such a kernel.
#pragma once

// Sanitizer builds keep one version of each kernel: the loader's resolver runs before the sanitizer
// runtime is up.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define CONFMAP_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define CONFMAP_SANITIZED 1
#endif
#endif

#if defined(__x86_64__) && defined(__GNUC__) && !defined(CONFMAP_SANITIZED)
#define CONFMAP_ROW_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define CONFMAP_ROW_KERNEL
#endif

// Only GCC builds the release binaries; clang builds the sanitizer ones.
#if defined(__GNUC__) && !defined(__clang__)
#define CONFMAP_IVDEP _Pragma("GCC ivdep")
#else
#define CONFMAP_IVDEP
#endif

#if defined(__GNUC__)
#define CONFMAP_INLINE inline __attribute__((always_inline))
#else
#define CONFMAP_INLINE inline
#endif

// Kernels for AVX-512 (BW, VL and the vector popcount), 512 bits a vector. The loader's choice
// (target_clones) does not cover these extensions, so callers branch on CpuHasAvx512Kernels().
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(CONFMAP_SANITIZED)
#define CONFMAP_HAS_AVX512_KERNELS 1
#define CONFMAP_AVX512_KERNEL \
  __attribute__((target("avx512f,avx512bw,avx512vl,avx512vpopcntdq,avx2,popcnt,prefer-vector-width=512")))
#endif

namespace confmap {

inline bool CpuHasAvx512Kernels() {
#ifdef CONFMAP_HAS_AVX512_KERNELS
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512vpopcntdq");
  return yes;
#else
  return false;
#endif
}

}  // namespace confmap
