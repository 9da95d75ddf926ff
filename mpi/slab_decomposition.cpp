#include "slab_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ngrid {
namespace {

// The layers each slab needs: one rank has no halo and no boundary to merge across.
int neededLayers(int ranks, int halo) { return ranks == 1 ? 1 : std::max(1, halo); }

void checkDepth(GridDims g, int ranks, int halo) {
  if (ranks < 1) throw std::invalid_argument("slab decomposition: ranks must be >= 1, got " + std::to_string(ranks));
  if (halo < 0) throw std::invalid_argument("slab decomposition: halo must be >= 0, got " + std::to_string(halo));
  const int need = neededLayers(ranks, halo);
  if (g.nz < need * ranks) {
    const int most = SlabDecomposition::maxRanks(g.nz, halo);
    throw std::runtime_error("slab decomposition: the grid " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                             " x " + std::to_string(g.nz) + " has " + std::to_string(g.nz) + " layers; " +
                             std::to_string(ranks) + " ranks would own fewer than the " + std::to_string(need) +
                             " layers each needs (stencil.rz = " + std::to_string(halo) +
                             " is the halo depth); run on at most " + std::to_string(most) + " rank" +
                             (most == 1 ? "" : "s") + ", or raise the layer floor (--min-layers " +
                             std::to_string(need * ranks) + ")");
  }
}

}  // namespace

SlabBalance parseSlabBalance(const std::string& name) {
  if (name == "layers") return SlabBalance::Layers;
  if (name == "particles") return SlabBalance::Particles;
  if (name == "work") return SlabBalance::Work;
  throw std::invalid_argument("--balance must be layers, particles or work, got \"" + name + "\"");
}

std::string slabBalanceName(SlabBalance b) {
  return b == SlabBalance::Layers ? "layers" : b == SlabBalance::Particles ? "particles" : "work";
}

std::vector<double> LayerCensus::particles() const {
  std::vector<double> w(fluid.size());
  for (std::size_t k = 0; k < w.size(); ++k) w[k] = fluid[k] + boundary[k];
  return w;
}

std::vector<double> LayerCensus::work(const CellCosts& c) const {
  std::vector<double> w(fluid.size());
  for (std::size_t k = 0; k < w.size(); ++k) w[k] = c.fluid * fluid[k] + c.boundary * boundary[k] + c.voidCell * voids[k];
  return w;
}

LayerCensus censusOfLayers(const HostState& s) {
  const std::size_t layer = std::size_t(s.dims.nx) * std::size_t(s.dims.ny);
  const int nz = s.dims.nz;
  if (layer * std::size_t(std::max(0, nz)) != s.size())
    throw std::logic_error("layer census: the state does not fill its grid");
  LayerCensus c;
  c.fluid.assign(std::size_t(nz), 0.0);
  c.boundary.assign(std::size_t(nz), 0.0);
  c.voids.assign(std::size_t(nz), 0.0);
  for (int k = 0; k < nz; ++k) {
    long long f = 0, b = 0, v = 0;
    for (std::size_t c0 = layer * std::size_t(k), e = c0 + layer; c0 < e; ++c0) {
      const std::uint32_t id = s.id[c0];
      if (isActiveKind(id, s.nReal, ParticleKind::Fluid)) ++f;
      else if (isActiveKind(id, s.nReal, ParticleKind::Boundary)) ++b;
      else if (std::isfinite(s.posp[c0].x)) ++v;
    }
    c.fluid[k] = double(f);
    c.boundary[k] = double(b);
    c.voids[k] = double(v);
  }
  return c;
}

std::vector<double> spreadWork(const LayerCensus& c, const CellCosts& costs, const std::vector<WorkPiece>& pieces) {
  const std::vector<double> model = c.work(costs);
  std::vector<double> out(model.size(), 0.0);
  for (const WorkPiece& w : pieces) {
    const int k0 = std::max(0, w.k0), k1 = std::min(int(model.size()), w.k1);
    if (k1 <= k0) continue;
    double m = 0;
    for (int k = k0; k < k1; ++k) m += model[k];
    for (int k = k0; k < k1; ++k) out[k] += m > 0 ? w.ms * model[k] / m : w.ms / double(k1 - k0);
  }
  return out;
}

double imbalanceOf(const std::vector<double>& perRank) {
  if (perRank.empty()) return 1.0;
  double sum = 0, most = 0;
  for (double v : perRank) {
    sum += v;
    most = std::max(most, v);
  }
  return sum > 0 ? most / (sum / double(perRank.size())) : 1.0;
}

int SlabDecomposition::maxRanks(int nz, int halo) { return std::max(0, nz / std::max(1, halo)); }

SlabDecomposition::SlabDecomposition(GridDims g, int ranks, int halo) : global_(g), halo_(halo) {
  checkDepth(g, ranks, halo);
  // As equal as possible; the remainder goes to the last ranks, so that the last one, which also
  // holds the fillers (under one layer), is never the smallest by more than that.
  const int base = g.nz / ranks, extra = g.nz % ranks;
  k0_.assign(ranks + 1, 0);
  for (int r = 0; r < ranks; ++r) k0_[r + 1] = k0_[r] + base + (r >= ranks - extra ? 1 : 0);
}

SlabDecomposition::SlabDecomposition(GridDims g, int halo, const std::vector<int>& starts) : global_(g), halo_(halo) {
  const int ranks = int(starts.size()) - 1;
  checkDepth(g, ranks, halo);
  const int need = neededLayers(ranks, halo);
  if (starts.front() != 0 || starts.back() != g.nz)
    throw std::invalid_argument("slab decomposition: the cuts must run from layer 0 to " + std::to_string(g.nz));
  for (int r = 0; r < ranks; ++r)
    if (starts[r + 1] - starts[r] < need)
      throw std::invalid_argument("slab decomposition: rank " + std::to_string(r) + " would own " +
                                  std::to_string(starts[r + 1] - starts[r]) + " layers, fewer than " +
                                  std::to_string(need));
  k0_ = starts;
}

SlabDecomposition SlabDecomposition::balanced(GridDims g, int ranks, int halo, const std::vector<double>& w) {
  SlabDecomposition equal(g, ranks, halo);  // checks the depth, and is the answer for no weights
  if (int(w.size()) != g.nz)
    throw std::invalid_argument("slab decomposition: " + std::to_string(w.size()) + " layer weights for " +
                                std::to_string(g.nz) + " layers");
  const int nz = g.nz, need = neededLayers(ranks, halo);
  std::vector<double> sum(std::size_t(nz) + 1, 0.0);  // running sum: sum[k] = work of layers [0, k)
  for (int k = 0; k < nz; ++k) {
    if (!(w[k] >= 0) || !std::isfinite(w[k]))
      throw std::invalid_argument("slab decomposition: layer " + std::to_string(k) + " has the weight " +
                                  std::to_string(w[k]));
    sum[k + 1] = sum[k] + w[k];
  }
  const double total = sum[nz];
  if (ranks == 1 || !(total > 0)) return equal;
  std::vector<int> s(std::size_t(ranks) + 1, 0);
  s[ranks] = nz;
  // Each cut at the layer boundary nearest its equal share of the running sum.
  for (int r = 1; r < ranks; ++r) {
    const double target = total * double(r) / double(ranks);
    int k = int(std::lower_bound(sum.begin(), sum.end(), target) - sum.begin());
    if (k > 0 && target - sum[k - 1] <= sum[k] - target) --k;
    s[r] = k;
  }
  // Every slab at least `need` layers: push the cuts up, then down from the top.
  for (int r = 1; r < ranks; ++r) s[r] = std::max(s[r], s[r - 1] + need);
  for (int r = ranks - 1; r >= 1; --r) s[r] = std::min(s[r], s[r + 1] - need);
  // Then move single cuts while that lowers the larger of the two slabs beside it: the slabs'
  // sums, sorted from the largest, fall lexicographically at every move, so this ends.
  auto slab = [&](int r) { return sum[s[r + 1]] - sum[s[r]]; };
  for (int pass = 0, moved = 1; moved && pass < 4 * nz; ++pass) {
    moved = 0;
    for (int r = 1; r < ranks; ++r) {
      const double before = std::max(slab(r - 1), slab(r));
      for (int step : {-1, 1}) {
        const int c = s[r] + step;
        if (c - s[r - 1] < need || s[r + 1] - c < need) continue;
        const int keep = s[r];
        s[r] = c;
        if (std::max(slab(r - 1), slab(r)) < before) {
          moved = 1;
          break;
        }
        s[r] = keep;
      }
    }
  }
  return SlabDecomposition(g, halo, s);
}

std::vector<double> SlabDecomposition::slabSums(const std::vector<double>& perLayer) const {
  if (int(perLayer.size()) != global_.nz)
    throw std::invalid_argument("slab decomposition: " + std::to_string(perLayer.size()) + " layer values for " +
                                std::to_string(global_.nz) + " layers");
  std::vector<double> out(std::size_t(ranks()), 0.0);
  for (int r = 0; r < ranks(); ++r)
    for (int k = begin(r); k < end(r); ++k) out[r] += perLayer[k];
  return out;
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
