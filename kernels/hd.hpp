// Host/device qualifier for the per-particle math, written once and compiled by both the CPU
// backend (plain C++) and the CUDA backend (nvcc).
#pragma once

#if defined(__CUDACC__)
#define NGRID_HD __host__ __device__ __forceinline__
#else
#define NGRID_HD inline
#endif
