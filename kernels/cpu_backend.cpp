#include "cpu_backend.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "kernels/cpu_exact.hpp"
#include "kernels/cpu_pair_list.hpp"
#include "kernels/cpu_kernels.hpp"
#include "kernels/mdbc_math.hpp"
#include "kernels/sort_keys.hpp"

namespace ngrid {
namespace {

std::string cpuName() { return "cpu (OpenMP, " + std::to_string(cpu::threadCount()) + " threads)"; }

// mDBC: every boundary particle of the n cells of s from the fluid around its ghost node, the fluid
// candidates listed by neighbours(g, visit) (kernels/mdbc_math.hpp).
template <class Neighbours>
void mdbcDensities(StateView s, std::size_t n, const std::vector<Vec4>& ghosts, const SphParams& p,
                   Neighbours&& neighbours) {
#pragma omp parallel for schedule(static)
  for (long long c = 0; c < (long long)n; ++c) mdbcCell(s, std::size_t(c), ghosts.data(), p, neighbours);
}

// mDBC's penetration control: each fluid particle's shift of cells [c0, c1) of s into out (resized to
// s's cells), over the candidates neighbours(pa, visit) lists (kernels/mdbc_math.hpp noPenetrationShift).
template <class Neighbours>
void noPenetrationShifts(ConstStateView s, std::size_t cells, std::size_t c0, std::size_t c1,
                         const std::vector<Vec4>& ghosts, const SphParams& p, std::vector<Vec4>& out,
                         Neighbours&& neighbours) {
  out.resize(cells);
#pragma omp parallel for schedule(static)
  for (long long c = (long long)c0; c < (long long)c1; ++c)
    out[std::size_t(c)] = noPenetrationShift(s, std::size_t(c), ghosts.data(), p, neighbours);
}

// The diagnostic sums of cells [c0, c1) of s, in cell order (one thread: a few milliseconds a
// million cells, once an output).
StateSums sumState(const HostState& s, std::size_t c0, std::size_t c1, const WallPlanes& walls, const SphParams& p) {
  StateSums out;
  for (std::size_t c = c0; c < c1; ++c) addParticle(out, s.posp[c], s.veld[c], s.id[c], p, walls);
  return out;
}

class CpuNgrid final : public NgridBackend {
 public:
  std::string device() const override { return cpuName(); }
  using NgridBackend::setParams;
  void setParams(const SphParams& p, const GridSearch& search) override {
    p_ = p;
    search_ = search;
    stencil_ = search.stencil;
    exact_.spec = search.exact;
  }
  void prepareSearch() override {
    if (!exact()) return;
    if (listBuilt_ && !mdbcNeedsSearch()) return;  // the list stands for the search
    cpu::buildExactSearch(a_.cview(), a_.dims, p_, exact_);
    if (ghosts_.empty() || !mdbcCorrection_) return;
    // mDBC: every boundary particle held (halo layers included).
    const cpu::ExactSearch& x = exact_;
    mdbcDensities(a_.view(), a_.size(), ghosts_, p_, [&](const Vec4& g, auto&& visit) {
      forEachExactNeighbour(x.spec, x.entries.data(), x.binStart.data(), g, true, visit);
    });
  }
  void buildPairList(int k0, int k1) override {
    if (!exact() || !(search_.listSkin > 0)) throw std::logic_error("CPU backend: a pair list without grid.list_skin");
    cpu::buildPairList(a_.cview(), a_.dims, exact_, search_.list, k0, k1, p_, list_);
    list_.innerSkin = search_.listInnerSkin;
    listBuilt_ = true;
    if (list_.inner()) prunePairList();
  }
  void prunePairList() override {
    if (!listBuilt_ || !list_.inner()) throw std::logic_error("CPU backend: a prune without an inner pair list");
    cpu::prunePairList(a_.cview(), p_.h, p_, list_);
  }
  bool pairListBuilt() const override { return listBuilt_; }
  ListDisplacement2 pairListDisplacement2() override {
    if (!listBuilt_) throw std::logic_error("CPU backend: the displacement of a pair list not built");
    return cpu::listMaxDisplacements2(a_.cview(), list_, p_);
  }
  PairListStats pairListStats() const override { return {list_.candidates, list_.bytes(), 0, list_.innerCandidates}; }
  std::vector<Vec4> pairListReference() override {
    if (!listBuilt_) throw std::logic_error("CPU backend: the reference of a pair list not built");
    return list_.ref;
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> listedPairs() override {
    if (!listBuilt_) throw std::logic_error("CPU backend: the pairs of a pair list not built");
    return cpu::listPairs(a_.cview(), list_, p_);
  }
  void setBoundaryGhosts(const std::vector<Vec4>& ghosts) override {
    if (!exact()) unsupportedFeature(device() + " with the paper's stencil", "mDBC walls (boundary.model = \"mdbc\")");
    ghosts_ = ghosts;
  }
  void setMdbcCorrection(bool on) override { mdbcCorrection_ = on; }
  void load(const HostState& s) override {
    a_ = s;
    listBuilt_ = false;
    // B: Mueller's second buffer, or WCSPH's interaction results (in posp); never the Verlet memory.
    b_.shapeLike(s);
    b_.withPrev = false;
    b_.posp = s.posp;
    b_.veld = s.veld;
    b_.id = s.id;
    bad_ = -1;
    maxima_ = {};
  }
  void fetch(HostState& s) override { s = a_; }
  void sortLines(int axis, int k0, int k1) override {
    listBuilt_ = false;  // the cells the list names move
    cpu::sortLines(a_.view(), a_.dims, axis, k0, k1);
  }
  void density(int k0, int k1) override {
    if (exact()) return cpu::exactDensity(a_.cview(), b_.view(), a_.dims, exact_, k0, k1, p_);
    cpu::density(a_.cview(), b_.view(), a_.dims, stencil_.data(), int(stencil_.size()), k0, k1, p_);
  }
  void forces(int k0, int k1) override {
    const long long bad = exact() ? cpu::exactForces(b_.cview(), a_.view(), a_.dims, exact_, k0, k1, p_)
                                  : cpu::forces(b_.cview(), a_.view(), a_.dims, stencil_.data(), int(stencil_.size()), k0, k1, p_);
    if (bad >= 0 && bad_ < 0) bad_ = bad;
  }
  void interact(int k0, int k1) override {
    if (noPenetration()) {
      // mDBC keeps the exact search built at every interaction (prepareSearch), list or not.
      const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny;
      const cpu::ExactSearch& x = exact_;
      noPenetrationShifts(a_.cview(), a_.size(), layer * k0, layer * k1, ghosts_, p_, noPen_,
                          [&](const Vec4& pa, auto&& visit) {
                            forEachExactNeighbour(x.spec, x.entries.data(), x.binStart.data(), pa, false, visit);
                          });
    }
    if (listBuilt_) return maxima_.merge(cpu::listInteract(a_.cview(), b_.posp.data(), a_.dims, list_, k0, k1, p_));
    if (exact()) return maxima_.merge(cpu::exactInteract(a_.cview(), b_.posp.data(), a_.dims, exact_, k0, k1, p_));
    maxima_.merge(cpu::interact(a_.cview(), b_.posp.data(), a_.dims, stencil_.data(), int(stencil_.size()), k0, k1, p_));
  }
  StepMaxima takeMaxima() override {
    const StepMaxima m = maxima_;
    maxima_ = {};
    return m;
  }
  void integrate(int k0, int k1, const VerletStep& step) override {
    if (!a_.withPrev) throw std::logic_error("CPU backend: integrate() needs the Verlet memory (a WCSPH state)");
    const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny;
    const long long bad = cpu::integrate(a_.view(), b_.posp.data(), layer * k0, layer * k1, step, p_, noPenOrNull());
    if (bad >= 0 && bad_ < 0) bad_ = bad;
  }
  void integrateSymplectic(int k0, int k1, const SymplecticStage& stage) override {
    if (!a_.withPrev) throw std::logic_error("CPU backend: integrateSymplectic() needs the particles' memory (a WCSPH state)");
    const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny;
    const long long bad =
        cpu::integrateSymplectic(a_.view(), b_.posp.data(), layer * k0, layer * k1, stage, p_, noPenOrNull());
    if (bad >= 0 && bad_ < 0) bad_ = bad;
  }
  std::vector<double> probeSums(const std::vector<ProbePoint>& probes, int k0, int k1) override {
    const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny;
    return cpu::probeSums(a_.cview(), layer * k0, layer * k1, probes, p_);
  }
  StateSums stateSums(const WallPlanes& walls, int k0, int k1) override {
    const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny;
    return sumState(a_, layer * std::size_t(k0), layer * std::size_t(k1), walls, p_);
  }
  long long firstBadCell() override { return bad_; }
  void getLayers(Buffer b, int k0, int nk, HostState& out) override {
    const HostState& src = b == Buffer::A ? a_ : b_;
    const std::size_t layer = std::size_t(src.dims.nx) * src.dims.ny, off = layer * k0, n = layer * nk;
    out.resize(n);
    std::copy_n(src.posp.begin() + off, n, out.posp.begin());
    std::copy_n(src.veld.begin() + off, n, out.veld.begin());
    std::copy_n(src.id.begin() + off, n, out.id.begin());
    if (out.withPrev && src.withPrev) std::copy_n(src.prev.begin() + off, n, out.prev.begin());
  }
  std::vector<Vec4> samplePositions(std::size_t stride) override {
    std::vector<Vec4> out;
    for (std::size_t c = 0; c < a_.size(); c += stride) out.push_back(a_.posp[c]);
    return out;
  }
  void setLayers(Buffer b, int k0, int nk, const HostState& in) override {
    HostState& dst = b == Buffer::A ? a_ : b_;
    const std::size_t layer = std::size_t(dst.dims.nx) * dst.dims.ny, off = layer * k0, n = layer * nk;
    if (in.size() < n) throw std::logic_error("setLayers: short buffer");
    std::copy_n(in.posp.begin(), n, dst.posp.begin() + off);
    std::copy_n(in.veld.begin(), n, dst.veld.begin() + off);
    std::copy_n(in.id.begin(), n, dst.id.begin() + off);
    if (in.withPrev && dst.withPrev) std::copy_n(in.prev.begin(), n, dst.prev.begin() + off);
  }
  LayerView layers(Buffer b, Field f, int k0, int nk) override {
    HostState& src = b == Buffer::A ? a_ : b_;
    if (k0 < 0 || nk < 0 || k0 + nk > src.dims.nz)
      throw std::invalid_argument("layers: [" + std::to_string(k0) + ", " + std::to_string(k0 + nk) +
                                  ") outside the grid's " + std::to_string(src.dims.nz));
    const std::size_t layer = std::size_t(src.dims.nx) * src.dims.ny, off = layer * k0, n = layer * nk;
    switch (f) {
      case Field::Posp: return {src.posp.data() + off, n * sizeof(Vec4)};
      case Field::Veld: return {src.veld.data() + off, n * sizeof(Vec4)};
      case Field::Id: return {src.id.data() + off, n * sizeof(std::uint32_t)};
      case Field::Prev:
        if (b != Buffer::A || !src.withPrev) throw std::logic_error("layers: no Verlet memory in this buffer");
        return {src.prev.data() + off, n * sizeof(Vec4)};
    }
    throw std::logic_error("layers: unknown field");
  }
  bool layersInOrder(int k) override {
    if (k < 0 || k + 1 >= a_.dims.nz)
      throw std::invalid_argument("layersInOrder: layers " + std::to_string(k) + " and " + std::to_string(k + 1) +
                                  " are not both in the grid's " + std::to_string(a_.dims.nz));
    const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny, lo = layer * std::size_t(k), hi = lo + layer;
    for (std::size_t c = 0; c < layer; ++c)
      if (keyLess(a_.posp[hi + c].z, a_.id[hi + c], a_.posp[lo + c].z, a_.id[lo + c])) return false;
    return true;
  }
  std::vector<float> layerExtents(int k0, int k1) override {
    const std::size_t layer = std::size_t(a_.dims.nx) * a_.dims.ny;
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> out;
    for (int k = k0; k < k1; ++k) {
      float lo = inf, hi = -inf;
      for (std::size_t c = layer * std::size_t(k); c < layer * std::size_t(k + 1); ++c) {
        const float z = a_.posp[c].z;
        if (!(z < inf)) continue;  // a filler
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
      out.push_back(lo);
      out.push_back(hi);
    }
    return out;
  }
  void stageBegin(Stage s) override { timer_.begin(s); }
  void stageEnd(Stage s) override { timer_.end(s); }
  StageTimes takeTimes() override { return timer_.take(); }
  std::size_t deviceBytes() const override {
    return 2 * a_.size() * kBytesPerParticleBuffer + a_.prev.size() * sizeof(Vec4) +
           exact_.entries.capacity() * sizeof(SearchEntry) + exact_.binStart.capacity() * sizeof(std::uint32_t) +
           list_.bytes();
  }
  void synchronize() override {}

 private:
  bool exact() const { return search_.kind == NeighbourSearch::Grid; }
  bool noPenetration() const { return p_.mdbcNoPenetration && !ghosts_.empty() && exact(); }
  // Whether this interaction's mDBC work searches around points (the ghost nodes' densities, or the
  // penetration shifts): then the exact search is built even where a pair list stands for it.
  bool mdbcNeedsSearch() const { return !ghosts_.empty() && (mdbcCorrection_ || noPenetration()); }
  const Vec4* noPenOrNull() const { return noPenetration() && noPen_.size() == a_.size() ? noPen_.data() : nullptr; }

  SphParams p_{};
  GridSearch search_;
  std::vector<CellOffset> stencil_;
  cpu::ExactSearch exact_;
  cpu::PairList list_;
  bool listBuilt_ = false;
  std::vector<Vec4> ghosts_;  // mDBC: ghost node offsets by boundary id (empty: DBC)
  bool mdbcCorrection_ = true;  // mDBC: the boundary densities from the ghost nodes before an interaction
  std::vector<Vec4> noPen_;  // mDBC's penetration control: each cell's shift at the last interaction
  HostState a_, b_;
  long long bad_ = -1;
  StepMaxima maxima_;
  WallStageTimer timer_;
};

class CpuUniform final : public UniformBackend {
 public:
  std::string device() const override { return cpuName(); }
  void setParams(const SphParams& p, const UniformGridSpec& u) override {
    p_ = p;
    u_ = u;
    start_.assign(u.cells(), 0);
    end_.assign(u.cells(), 0);
  }
  void load(const HostState& s) override {
    a_ = realParticles(s);
    b_ = a_;
    scratch_.assign(a_.size(), 0);
    bad_ = -1;
    maxima_ = {};
    if (a_.withPrev) res_.assign(a_.size(), Vec4{});
  }
  void fetch(HostState& s) override { s = a_; }
  void build() override {
    cpu::uniformBuild(a_.cview(), b_.view(), a_.size(), u_, start_.data(), end_.data(), scratch_.data());
  }
  // build: A -> B (sorted); density: B -> A; forces: A -> B; then B becomes the current state.
  void density() override { cpu::uniformDensity(b_.cview(), a_.view(), a_.size(), u_, start_.data(), end_.data(), p_); }
  void forces() override {
    const long long bad = cpu::uniformForces(a_.cview(), b_.view(), a_.size(), u_, start_.data(), end_.data(), p_);
    if (bad >= 0 && bad_ < 0) bad_ = bad;
    std::swap(a_, b_);
  }
  // WCSPH: build: A -> B (sorted, the Verlet memory with it); interact: B -> results; integrate: B in
  // place; then B becomes the current state.
  void interact() override {
    // mDBC: the boundary densities, before the interaction.
    if (!ghosts_.empty() && mdbcCorrection_)
      mdbcDensities(b_.view(), b_.size(), ghosts_, p_, [&](const Vec4& g, auto&& visit) {
        forEachUniformNeighbour(u_, start_.data(), end_.data(), g, [&](std::uint32_t n) { visit(std::size_t(n)); });
      });
    if (noPenetration())
      noPenetrationShifts(b_.cview(), b_.size(), 0, b_.size(), ghosts_, p_, noPen_, [&](const Vec4& pa, auto&& visit) {
        forEachUniformNeighbour(u_, start_.data(), end_.data(), pa, [&](std::uint32_t n) { visit(std::size_t(n)); });
      });
    maxima_.merge(cpu::uniformInteract(b_.cview(), res_.data(), b_.size(), u_, start_.data(), end_.data(), p_));
  }
  StepMaxima takeMaxima() override {
    const StepMaxima m = maxima_;
    maxima_ = {};
    return m;
  }
  void integrate(const VerletStep& step) override {
    if (!b_.withPrev) throw std::logic_error("CPU comparator: integrate() needs the Verlet memory (a WCSPH state)");
    const long long bad = cpu::integrate(b_.view(), res_.data(), 0, b_.size(), step, p_, noPenOrNull());
    if (bad >= 0 && bad_ < 0) bad_ = bad;
    std::swap(a_, b_);
  }
  void integrateSymplectic(const SymplecticStage& stage) override {
    if (!b_.withPrev) throw std::logic_error("CPU comparator: integrateSymplectic() needs the particles' memory (a WCSPH state)");
    const long long bad = cpu::integrateSymplectic(b_.view(), res_.data(), 0, b_.size(), stage, p_, noPenOrNull());
    if (bad >= 0 && bad_ < 0) bad_ = bad;
    std::swap(a_, b_);
  }
  std::vector<double> probeSums(const std::vector<ProbePoint>& probes) override {
    return cpu::probeSums(a_.cview(), 0, a_.size(), probes, p_);
  }
  StateSums stateSums(const WallPlanes& walls) override { return sumState(a_, 0, a_.size(), walls, p_); }
  void setBoundaryGhosts(const std::vector<Vec4>& ghosts) override { ghosts_ = ghosts; }
  void setMdbcCorrection(bool on) override { mdbcCorrection_ = on; }
  long long firstBadCell() override { return bad_; }
  void stageBegin(Stage s) override { timer_.begin(s); }
  void stageEnd(Stage s) override { timer_.end(s); }
  StageTimes takeTimes() override { return timer_.take(); }
  std::size_t deviceBytes() const override {
    return 2 * a_.size() * kBytesPerParticleBuffer + 2 * a_.prev.size() * sizeof(Vec4) + res_.size() * sizeof(Vec4) +
           a_.size() * 4 + 2 * start_.size() * 4;
  }

 private:
  bool noPenetration() const { return p_.mdbcNoPenetration && !ghosts_.empty(); }
  const Vec4* noPenOrNull() const { return noPenetration() && noPen_.size() == b_.size() ? noPen_.data() : nullptr; }

  SphParams p_{};
  UniformGridSpec u_{};
  std::vector<Vec4> noPen_;  // mDBC's penetration control: each particle's shift at the last interaction
  StepMaxima maxima_;
  std::vector<Vec4> res_;
  std::vector<Vec4> ghosts_;  // mDBC: ghost node offsets by boundary id (empty: DBC)
  bool mdbcCorrection_ = true;
  HostState a_, b_;
  std::vector<std::uint32_t> start_, end_, scratch_;
  long long bad_ = -1;
  WallStageTimer timer_;
};

}  // namespace

std::unique_ptr<NgridBackend> makeCpuNgridBackend() { return std::make_unique<CpuNgrid>(); }
std::unique_ptr<UniformBackend> makeCpuUniformBackend() { return std::make_unique<CpuUniform>(); }

}  // namespace ngrid
