#include "slab_decomposition.hpp"

#include <algorithm>
#include <stdexcept>

namespace ngrid {

int SlabDecomposition::maxRanks(int nz, int halo) { return std::max(0, nz / std::max(1, halo)); }

SlabDecomposition::SlabDecomposition(GridDims g, int ranks, int halo) : global_(g), halo_(halo) {
  if (ranks < 1) throw std::invalid_argument("slab decomposition: ranks must be >= 1, got " + std::to_string(ranks));
  if (halo < 0) throw std::invalid_argument("slab decomposition: halo must be >= 0, got " + std::to_string(halo));
  // One rank has no halo and no boundary to merge across: any depth will do.
  const int need = ranks == 1 ? 1 : std::max(1, halo);
  if (g.nz < need * ranks) {
    const int most = maxRanks(g.nz, halo);
    throw std::runtime_error("slab decomposition: the grid " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                             " x " + std::to_string(g.nz) + " has " + std::to_string(g.nz) + " layers; " +
                             std::to_string(ranks) + " ranks would own fewer than the " + std::to_string(need) +
                             " layers each needs (stencil.rz = " + std::to_string(halo) +
                             " is the halo depth); run on at most " + std::to_string(most) + " rank" +
                             (most == 1 ? "" : "s") + ", or raise the layer floor (--min-layers " +
                             std::to_string(need * ranks) + ")");
  }
  // As equal as possible; the remainder goes to the last ranks, so that the last one, which also
  // holds the fillers (under one layer), is never the smallest by more than that.
  const int base = g.nz / ranks, extra = g.nz % ranks;
  k0_.assign(ranks + 1, 0);
  for (int r = 0; r < ranks; ++r) k0_[r + 1] = k0_[r] + base + (r >= ranks - extra ? 1 : 0);
}

int SlabDecomposition::haloBelow(int r) const { return std::min(halo_, begin(r)); }
int SlabDecomposition::haloAbove(int r) const { return std::min(halo_, global_.nz - end(r)); }

int SlabDecomposition::ownerOfLayer(int k) const {
  if (k < 0 || k >= global_.nz) throw std::out_of_range("slab decomposition: no layer " + std::to_string(k));
  return int(std::upper_bound(k0_.begin(), k0_.end(), k) - k0_.begin()) - 1;
}

GridDims SlabDecomposition::localDims(int r) const {
  return {global_.nx, global_.ny, haloBelow(r) + owned(r) + haloAbove(r)};
}

std::string SlabDecomposition::describe() const {
  std::string s = std::to_string(global_.nz) + " layers over " + std::to_string(ranks()) + " rank" +
                  (ranks() == 1 ? "" : "s") + ":";
  for (int r = 0; r < ranks(); ++r) s += (r ? ", " : " ") + std::to_string(owned(r));
  return s + " (halo " + std::to_string(halo_) + ")";
}

}  // namespace ngrid
