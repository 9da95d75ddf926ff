// WCSPH on the device around the neighbour pass, shared by the neighbourhood grid and the comparator:
// the time step's maxima (reduced per block, then atomicMax on the bits), the integration of a range
// of cells (integrateCell of kernels/wcsph_cell.hpp) and the probes' sums. Included by .cu files only.
#pragma once
#include <cuda_runtime.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "device_support.cuh"
#include "kernels/probe_math.hpp"
#include "kernels/symplectic_math.hpp"
#include "kernels/wcsph_math.hpp"

namespace ngrid::cuda {

// The maxima of the interactions since the last take, on the device: aceMax2, viscMax, velMax2 as the
// bits of floats. Every value is >= +0 (squares and a maximum that starts at 0; NaN never passes the
// comparisons of StepMaxima), and on such floats the unsigned order of the bits is the float order,
// so atomicMax gives exactly the CPU's maximum, in any order of the blocks.
class DeviceMaxima {
 public:
  void allocate();
  unsigned* get() const { return d_.get(); }
  void reset(cudaStream_t s);
  // Copies them to the host (a synchronisation), resets them, and returns them.
  StepMaxima take(cudaStream_t s);
  std::size_t bytes() const { return d_.bytes(); }

 private:
  struct FreeHost {
    void operator()(unsigned* p) const noexcept;
  };
  DeviceArray<unsigned> d_;
  std::unique_ptr<unsigned, FreeHost> host_;  // pinned, 3 entries
};

// Floats of shared memory that blockMaxima needs.
constexpr int kMaximaScratchFloats = 3 * 32;

// The block's maxima into out[3]: every thread of the block (a multiple of 32 threads) calls it with
// its own, after a __syncthreads() if `scratch` (kMaximaScratchFloats floats of shared memory) was in
// use; one atomicMax per non-zero value and block.
__device__ __forceinline__ void blockMaxima(StepMaxima m, float* scratch, unsigned* out) {
  const unsigned lane = threadIdx.x & 31u, warp = threadIdx.x >> 5, warps = (blockDim.x + 31u) >> 5;
  auto warpMax = [](StepMaxima& v) {
#pragma unroll
    for (int o = 16; o > 0; o >>= 1) {
      StepMaxima q;
      q.aceMax2 = __shfl_xor_sync(0xffffffffu, v.aceMax2, o);
      q.viscMax = __shfl_xor_sync(0xffffffffu, v.viscMax, o);
      q.velMax2 = __shfl_xor_sync(0xffffffffu, v.velMax2, o);
      v.merge(q);
    }
  };
  warpMax(m);
  if (lane == 0) {
    scratch[3 * warp] = m.aceMax2;
    scratch[3 * warp + 1] = m.viscMax;
    scratch[3 * warp + 2] = m.velMax2;
  }
  __syncthreads();
  if (warp != 0) return;
  StepMaxima w;
  if (lane < warps) {
    w.aceMax2 = scratch[3 * lane];
    w.viscMax = scratch[3 * lane + 1];
    w.velMax2 = scratch[3 * lane + 2];
  }
  warpMax(w);
  if (lane == 0) {
    if (w.aceMax2 > 0.0f) atomicMax(out, __float_as_uint(w.aceMax2));
    if (w.viscMax > 0.0f) atomicMax(out + 1, __float_as_uint(w.viscMax));
    if (w.velMax2 > 0.0f) atomicMax(out + 2, __float_as_uint(w.velMax2));
  }
}

// One step of cells [c0, c1) of s (its prev: the Verlet memory) with their interaction results res,
// in place (integrateCell); a cell whose new state is not finite is flagged in `bad` for call `call`.
// noPen: mDBC's penetration control, each cell's shift (kernels/cuda/mdbc_steps.cuh), or null.
void integrateCells(StateView s, const Vec4* res, std::size_t c0, std::size_t c1, const VerletStep& step,
                    const SphParams& p, BadFlags* bad, int call, cudaStream_t st, const Vec4* noPen = nullptr);

// One stage (predictor or corrector) of physics.integrator = "symplectic" for cells [c0, c1) of s (its
// prev: the step's memory, v^n and rho^n) with their interaction results res, in place
// (symplecticCell of kernels/symplectic_math.hpp, the CPU's arithmetic); flagged as integrateCells.
void integrateSymplecticCells(StateView s, const Vec4* res, std::size_t c0, std::size_t c1,
                              const SymplecticStage& stage, const SphParams& p, BadFlags* bad, int call,
                              cudaStream_t st, const Vec4* noPen = nullptr);

// The two sums of every probe over cells [c0, c1) (addToProbe): one block per chunk of a fixed
// number of cells and per probe, a fixed reduction tree in the block (double), the blocks' partial
// sums added on the host in chunk order: the same sums on every run and every device. They equal the
// CPU's (one probe's cells added in order) up to the order of the double additions.
class ProbeSums {
 public:
  std::vector<double> run(ConstStateView s, std::size_t c0, std::size_t c1, const std::vector<ProbePoint>& probes,
                          const SphParams& p, cudaStream_t st);
  std::size_t deviceBytes() const { return points_.bytes() + partial_.bytes(); }

 private:
  DeviceArray<ProbePoint> points_;
  DeviceArray<double> partial_;
  std::vector<double> host_;
};

}  // namespace ngrid::cuda
