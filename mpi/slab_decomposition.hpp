// The slab decomposition: the global NX x NY x NZ grid cut along k into one slab per rank.
// Rank r owns global layers [begin(r), end(r)); its local grid adds up to `halo` layers below and
// above (fewer at the global ends), so that every owned cell's stencil lies inside the local grid.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "kernels/particle_state.hpp"

namespace ngrid {

class SlabDecomposition {
 public:
  SlabDecomposition() = default;
  // Throws when a rank of several would own fewer than max(1, halo) layers (the halo depth and the
  // Z merge window), naming the largest usable rank count.
  SlabDecomposition(GridDims global, int ranks, int halo);

  GridDims global() const { return global_; }
  int ranks() const { return int(k0_.size()) - 1; }
  int halo() const { return halo_; }          // rz: the halo depth and the Z merge window
  std::size_t layerCells() const { return std::size_t(global_.nx) * std::size_t(global_.ny); }

  int begin(int r) const { return k0_[r]; }
  int end(int r) const { return k0_[r + 1]; }
  int owned(int r) const { return end(r) - begin(r); }
  int haloBelow(int r) const;
  int haloAbove(int r) const;
  int ownerOfLayer(int k) const;

  // The local grid of rank r: (NX, NY, haloBelow + owned + haloAbove); its owned layers start at
  // local layer haloBelow(r).
  GridDims localDims(int r) const;
  GridDims ownedDims(int r) const { return {global_.nx, global_.ny, owned(r)}; }
  std::size_t firstOwnedCell(int r) const { return layerCells() * std::size_t(begin(r)); }  // global index

  // The largest rank count whose slabs all hold max(1, halo) layers.
  static int maxRanks(int nz, int halo);
  std::string describe() const;  // "20 layers over 2 ranks: 10, 10 (halo 4)"

 private:
  GridDims global_;
  int halo_ = 0;
  std::vector<int> k0_{0, 0};
};

}  // namespace ngrid
