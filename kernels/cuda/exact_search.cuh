// The exact neighbourhood grid on the GPU (kernels/exact_search.hpp): the per-step build of the
// entries and bins (brick boxes, a scan, a radix sort by bin, the bins' starts) and the gathers over
// them. Every particle sums its neighbours in the search's order, exactly as on the CPU
// (kernels/cpu_exact.cpp). Included by .cu files only.
#pragma once
#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "device_support.cuh"
#include "kernels/exact_search.hpp"

namespace ngrid::cuda {

class ExactGather {
 public:
  // gather: "tiled" (warp-cooperative: a warp's 32 cells, 8 of each of 4 neighbouring rows, share the
  // scan of the bins, each lane keeps its own queues of entries and of neighbours within reach, so that
  // the pair terms run with every lane busy; queues of 8 entries and 16 neighbours), "tiled4" (the same
  // with warps of 32 cells of one row, the default until 2026-12-23), "tiled1" (row warps with queues
  // of 16 and 32) or "direct" (a thread per cell, forEachExactNeighbour).
  // kernel (GpuTuning::exactKernel, for "tiled"): "queued", or "flat" (EXPERIMENTAL: the flattened
  // warp queues, interactFlat; not yet run on a card).
  void configure(const DeviceInfo& dev, const std::string& gather, const std::string& kernel);
  void setSpec(const ExactSearchSpec& s) { spec_ = s; }
  const ExactSearchSpec& spec() const { return spec_; }
  // The search over every cell of the state (halo layers included): one synchronisation (the entry
  // count, for the sort).
  void build(ConstStateView s, GridDims g, const SphParams& p, cudaStream_t st);
  // WCSPH: the interaction of the cells of layers [k0, k1) into res, the maxima into `maxima`.
  void interact(ConstStateView src, Vec4* res, GridDims g, int k0, int k1, const SphParams& p, unsigned* maxima,
                cudaStream_t st);
  // Mueller: density src -> dst, forces and integration src -> dst.
  void density(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p, cudaStream_t st);
  void forces(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p, BadFlags* bad,
              int call, cudaStream_t st);
  std::size_t deviceBytes() const;
  std::size_t entries() const { return entries_; }
  const SearchEntry* sortedEntries() const { return sorted_.get(); }  // of the last build
  const std::uint32_t* binStarts() const { return binStart_.get(); }
  std::string describe() const {
    if (!tiled_) return "exact grid, direct";
    return variant_ == Variant::Block ? (flat_ ? "exact grid, EXPERIMENTAL flat warp queues 16/32, 8x4 warps"
                                               : "exact grid, warp queues, 8x4 warps")
                                      : variant_ == Variant::RowLarge ? "exact grid, warp queues 16/32, row warps"
                                                                      : "exact grid, warp queues, row warps";
  }

 private:
  void reserve(std::size_t bricks, std::size_t entries);

  enum class Variant { Row, RowLarge, Block };
  DeviceInfo dev_;
  bool tiled_ = true;
  Variant variant_ = Variant::Block;
  bool flat_ = false;  // gpu.exact_kernel = "flat": interactFlat for the Block variant
  ExactSearchSpec spec_;
  std::size_t entries_ = 0;            // of the last build
  DeviceArray<std::uint32_t> counts_;  // per brick, its entries (and a 0 at [bricks])
  DeviceArray<std::uint32_t> offsets_; // per brick, its first entry; [bricks] = the count
  DeviceArray<SearchEntry> unsorted_, sorted_;
  DeviceArray<std::uint32_t> keys_, keysAlt_, vals_, valsAlt_;
  DeviceArray<std::uint32_t> binStart_;
  DeviceArray<unsigned char> scanTemp_, sortTemp_;
  std::size_t scanFor_ = 0, sortFor_ = 0;
  int sortBits_ = 0;
  std::uint32_t* sortedKeys_ = nullptr;  // the sorted bins of the last build (one of keys_, keysAlt_)
};

}  // namespace ngrid::cuda
