// The slab decomposition: the global NX x NY x NZ grid cut along k into one slab per rank.
// Rank r owns global layers [begin(r), end(r)); its local grid adds up to `halo` layers below and
// above (fewer at the global ends), so that every owned cell's stencil lies inside the local grid.
//
// Where the cuts go is free: every owned cell is gathered over the same stencil in the same order
// whatever rank owns it, so any cut with slabs of at least max(1, halo) layers gives the one-rank
// state bit for bit. `balanced` places them by a weight per layer (ngrid run --balance):
//   layers     as equal a number of layers as possible (the remainder on the last ranks)
//   particles  as equal a number of real particles (fluid and boundary) as possible
//   work       as equal a work as possible: the cost model of each layer's cells (CellCosts) at
//              set-up, the measured time of each layer once steps have run (src/simulation.cpp)
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "kernels/host_state.hpp"
#include "kernels/particle_state.hpp"

namespace ngrid {

enum class SlabBalance { Layers, Particles, Work };
SlabBalance parseSlabBalance(const std::string& name);  // layers | particles | work; throws naming the value
std::string slabBalanceName(SlabBalance b);

// What a cell costs a step, relative to a fluid particle, before anything is measured. Measured on
// the CPU (bench/mpi/README.md, build/bench/ngrid_layer_costs): a boundary particle gathers over the
// whole stencil too but adds its fluid neighbours only; a void cell (the air of a tank's lattice) or
// a filler adds nothing and is only sorted.
struct CellCosts {
  double fluid = 1.0;
  double boundary = 0.25;
  double voidCell = 0.01;
};

// The cells of each kind in each layer of a grid-ordered state (dims.nz layers of nx * ny cells):
// fluid and boundary particles in the run (their codes' kinds, kernels/particle_code.hpp), void
// (inactive, at a finite position); fillers (+inf positions) are counted in none.
struct LayerCensus {
  std::vector<double> fluid, boundary, voids;
  int layers() const { return int(fluid.size()); }
  std::vector<double> particles() const;                 // fluid + boundary
  std::vector<double> work(const CellCosts& c) const;    // the cost model
};
LayerCensus censusOfLayers(const HostState& s);

// The time a rank spent computing global layers [k0, k1), summed over the steps since it was last
// taken (src/ngrid_solver.hpp takeWork): what the slabs weighted by work balance.
struct WorkPiece {
  int k0 = 0, k1 = 0;
  double ms = 0;
};

// The measured time of each layer: each piece's time spread over its layers as the cost model weighs
// them (evenly where the model gives the piece's layers no weight). Pieces may overlap (a rank's
// gathers and its integration): their times add.
std::vector<double> spreadWork(const LayerCensus& c, const CellCosts& costs, const std::vector<WorkPiece>& pieces);

// max / mean of per-rank values (1: even; 1 when they are all 0).
double imbalanceOf(const std::vector<double>& perRank);

class SlabDecomposition {
 public:
  SlabDecomposition() = default;
  // As equal a number of layers as possible. Throws when a rank of several would own fewer than
  // max(1, halo) layers (the halo depth and the Z merge window), naming the largest usable rank count.
  SlabDecomposition(GridDims global, int ranks, int halo);
  // Given cuts: starts[r] is rank r's first layer, starts.back() = NZ (checked: every slab of
  // several at least max(1, halo) layers).
  SlabDecomposition(GridDims global, int halo, const std::vector<int>& starts);
  // The cuts whose slabs' summed layerWork (one value >= 0 per global layer) is as even as
  // possible: cuts at the equal shares of the running sum, then moved a layer at a time while that
  // lowers the larger of the two slabs beside a cut. All weights 0: equal layers. Deterministic.
  static SlabDecomposition balanced(GridDims global, int ranks, int halo, const std::vector<double>& layerWork);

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
  const std::vector<int>& starts() const { return k0_; }
  // The per-rank sums of a per-layer quantity.
  std::vector<double> slabSums(const std::vector<double>& perLayer) const;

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
