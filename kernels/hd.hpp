// Host/device qualifier for the per-particle math, written once and compiled by both the CPU
// backend (plain C++) and the CUDA backend (nvcc).
#pragma once

#if defined(__CUDACC__)
#define NGRID_HD __host__ __device__ __forceinline__
#else
#define NGRID_HD inline
#endif

// Unrolls the loop that follows by n on the device (nvcc), nothing on the host.
#if defined(__CUDA_ARCH__)
#define NGRID_PRAGMA(x) _Pragma(#x)
#define NGRID_DEVICE_UNROLL(n) NGRID_PRAGMA(unroll n)
#else
#define NGRID_DEVICE_UNROLL(n)
#endif
