// mDBC walls (boundary.model = "mdbc", kernels/mdbc_math.hpp) on the card: every boundary particle's
// density and pressure from the fluid around its ghost node, and the penetration control's velocity
// shifts (boundary.mdbc_no_penetration), over the exact grid's entries or the comparator's cells. The
// per-particle arithmetic is the CPU's (mdbcCell, noPenetrationShift), its candidates in the same
// order, so that the reproducible build equals the CPU bit for bit. Included by .cu files only.
#pragma once
#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "device_support.cuh"
#include "kernels/exact_search.hpp"
#include "kernels/uniform_gather.hpp"

namespace ngrid::cuda {

// The candidates of a point: the exact grid's sorted entries and bin starts (kernels/exact_search.hpp
// forEachExactNeighbour), or the comparator's cells (forEachUniformNeighbour; its starts, cells + 1).
struct ExactCandidates {
  ExactSearchSpec spec;
  const SearchEntry* entries;
  const std::uint32_t* binStart;
};
struct UniformCandidates {
  UniformGridSpec grid;
  const std::uint32_t* cellStarts;
};

// Boundary densities of cells [0, n) of s from their ghost nodes (ghosts by id - nFluid).
void mdbcDensities(StateView s, std::size_t n, const Vec4* ghosts, const SphParams& p, const ExactCandidates& c,
                   cudaStream_t st);
void mdbcDensities(StateView s, std::size_t n, const Vec4* ghosts, const SphParams& p, const UniformCandidates& c,
                   cudaStream_t st);
// The penetration control's shift of each particle of cells [c0, c1) of s into out[c] (zero but for
// fluid particles with a wall's first layer close by).
void noPenetrationShifts(ConstStateView s, std::size_t c0, std::size_t c1, const Vec4* ghosts, const SphParams& p,
                         const ExactCandidates& c, Vec4* out, cudaStream_t st);
void noPenetrationShifts(ConstStateView s, std::size_t c0, std::size_t c1, const Vec4* ghosts, const SphParams& p,
                         const UniformCandidates& c, Vec4* out, cudaStream_t st);

// A backend's mDBC state on the card: the ghost offsets by boundary id (none: DBC walls), whether an
// interaction first sets the boundary densities from them (setMdbcCorrection), and the penetration
// control's shifts, one a cell.
class DeviceGhosts {
 public:
  void set(const std::vector<Vec4>& ghosts, cudaStream_t st);
  bool on() const { return count_ > 0; }
  const Vec4* get() const { return ghosts_.get(); }
  bool correction = true;
  // The shifts' array for n cells (grown, never shrunk).
  Vec4* shifts(std::size_t n);
  std::size_t deviceBytes() const { return ghosts_.bytes() + shifts_.bytes(); }

 private:
  DeviceArray<Vec4> ghosts_, shifts_;
  std::size_t count_ = 0;
};

}  // namespace ngrid::cuda
