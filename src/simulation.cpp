#include "simulation.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "kernels/particle_fields.hpp"
#include "ngrid_solver.hpp"
#include "mpi/slab_transfer.hpp"
#include "mpi/transport.hpp"
#include "boundary_ghosts.hpp"
#include "relayout.hpp"
#include "void_cells.hpp"
#if NGRID_HAVE_CUDA
#include "kernels/cuda/cuda_backend.hpp"
#endif

namespace ngrid {
namespace {

using Clock = std::chrono::steady_clock;
double secondsBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

int visibleGpus() {
#if NGRID_HAVE_CUDA
  return cuda::deviceCount();
#else
  return 0;
#endif
}

}  // namespace

// Both backends run every model and wall; what is refused depends on the ranks and the search.
void refuseUnsupported(const Scene& scene, int ranks, NeighbourSearch search) {
  if (scene.model != kModelWcsph) return;
  if (scene.boundaryModel == kBoundaryMdbc) {
    const std::string what = "boundary.model = \"mdbc\" ";
    if (ranks > 1)
      throw std::runtime_error(what + "runs on one rank only for now (a ghost node's fluid can lie beyond the "
                                      "halo), not on " + std::to_string(ranks) + " ranks");
    if (!traitsOf(search).exact)
      throw std::runtime_error(what + "needs an exact neighbour search around its ghost nodes: --neighbors grid "
                                      "(the default) or uniform, not " + std::string(nameOf(search)));
  }
}

std::string Simulation::integrator() const { return phys_.wcsph ? nameOf(scene_.integrator) : nameOf(scene_.model); }

Simulation::Simulation(const Scene& scene, const SimulationOptions& opt)
    : scene_(scene), phys_(derivePhysics(scene)), step_(stepPolicyFor(scene_, phys_)), comm_(opt.comm) {
  collectively(comm_, [&] {
    balance_ = parseSlabBalance(opt.balance);
    if (opt.balanceEvery < 0)
      throw std::runtime_error("--balance-every must be >= 0 steps, got " + std::to_string(opt.balanceEvery));
    balanceEvery_ = opt.balanceEvery;
    search_ = opt.neighbors.empty() ? scene.neighbors : parseNeighbourSearch(opt.neighbors, "--neighbors");
    if (comm_.size > 1 && !traitsOf(search_).severalRanks)
      throw std::runtime_error("--neighbors uniform: the exact comparator runs on one rank only, not on " +
                               std::to_string(comm_.size) + " ranks; run it as a single process");
    kind_ = resolveBackend(opt.backend);
    refuseUnsupported(scene, comm_.size, search_);
  });
  stencil_ = buildStencil(scene_.stencil);
  const bool voidsWanted = scene_.voidCellsSet ? scene_.voidCells : traitsOf(search_).voidCells;
  voids_ = isNgrid() && phys_.wcsph && voidsWanted && (!scene_.boundaryFaces.empty() || !scene_.solids.empty());
  const int rz = std::max(1, scene_.stencil.rz);
  minLayers_ = opt.minLayers > 0 ? opt.minLayers : (comm_.size > 1 ? comm_.size * rz : 1);
  // Two buffers of the state and the Verlet memory; the comparator adds its cell arrays.
  const std::size_t perParticle = 2 * kBytesPerParticleBuffer + 2 * sizeof(Vec4) + 8;
  const std::size_t maxParticles = availableHostMemory() / (perParticle * 2);
  // The scene and its placement are made once, on rank 0: they never depend on the rank count.
  HostState s;
  collectively(comm_, [&] {
    if (!comm_.root()) return;
    s = fillScene(scene_, phys_, maxParticles);
    if (opt.nudgeId >= 0) {
      if (opt.nudgeId >= (long long)s.nReal) throw std::runtime_error("nudge: no particle with id " + std::to_string(opt.nudgeId));
      s.posp[opt.nudgeId].x = std::nextafter(s.posp[opt.nudgeId].x, INFINITY);
    }
    if (isNgrid()) {
      dims_ = gridFor(s, voidCells_);
      placementRounds_ = placeInGrid(s, dims_);
      if (phys_.wcsph && traitsOf(search_).measuresRecall) improvePlacement(s);
    }
  });
  std::uint32_t counts[2] = {s.nReal, s.nBound};
  broadcastValue(comm_, counts);
  broadcastValue(comm_, dims_);
  broadcastValue(comm_, placementRounds_);
  broadcastValue(comm_, placementRecall_);
  broadcastValue(comm_, voidCells_);
  placementMethod_ = broadcastString(comm_, placementMethod_);
  params_ = makeSphParams(scene_, phys_, counts[0], counts[0] - counts[1]);
  const double margin = phys_.wcsph ? (phys_.boundaryLayers + 1) * scene_.spacing : 0.0;
  gridSearch_.kind = search_;
  gridSearch_.stencil = stencil_;
  if (search_ == NeighbourSearch::Grid) {
    gridSearch_.exact = exactSearchFor(scene_, params_, margin);
    // WCSPH's interaction walks a pair list (kernels/pair_list.hpp); Mueller's passes search.
    if (phys_.wcsph && scene_.listSkin > 0) {
      gridSearch_.listSkin = float(scene_.listSkin);
      gridSearch_.list = exactSearchFor(scene_, params_, margin, 1.0 + scene_.listSkin);
      gridSearch_.list.closeFirst = scene_.listCloseFirst;
      // An inner list only where it is thinner than the list (else the list itself is walked).
      if (scene_.listInnerSkin > 0 && scene_.listInnerSkin < scene_.listSkin)
        gridSearch_.listInnerSkin = float(scene_.listInnerSkin);
    }
  }
  // mDBC's ghost nodes, by boundary id (one rank: the check above).
  std::vector<Vec4> ghosts;
  if (phys_.wcsph && scene_.boundaryModel == kBoundaryMdbc) ghosts = boundaryGhosts(scene_, s, params_.nFluid);
  if (!isNgrid()) {
    s.dims = {int(s.size()), 1, 1};
    solver_ = makeUniformSolver(makeUniformBackend(kind_, opt.device), params_,
                                uniformGridFor(scene_, params_.h, margin));
    if (!ghosts.empty()) solver_->setBoundaryGhosts(ghosts);
    solver_->load(s);
    return;
  }
  // One GPU per rank, by rank within the node (ranks beyond the node's GPUs share them round robin;
  // the NCCL transport refuses that). The backend first, then the transport on its device.
  const int localRank = comm_.size > 1 ? comm_.localRank() : 0;
  collectively(comm_, [&] {
    const int gpus = kind_ == BackendKind::Cuda ? visibleGpus() : 0;
    const int device = comm_.size > 1 && gpus > 0 ? localRank % gpus : opt.device;
    GpuTuning tuning;
    tuning.gather = nameOf(scene_.gpuGather);
    tuning.exactKernel = nameOf(scene_.exactKernel);
    tuning.listWalk = nameOf(scene_.listWalk);
    tuning.listBuild = nameOf(scene_.listBuild);
    tuning.listRoom = scene_.listRoom;
    tuning.placeOnDevice = scene_.relayoutOnDevice;
    tuning.transpositionRounds = scene_.gpuSortRounds;
    std::unique_ptr<NgridBackend> backend = makeNgridBackend(kind_, device, tuning);
    std::unique_ptr<HaloTransport> transport = makeHaloTransport(opt.transport, comm_, gpus, gpus > 0 ? device : -1);
    auto solver = std::make_unique<NgridSolver>(comm_, std::move(backend), std::move(transport), params_, gridSearch_,
                                                rz, opt.interiorChunks, opt.overlap);
    ngrid_ = solver.get();
    solver_ = std::move(solver);
    if (!ghosts.empty()) solver_->setBoundaryGhosts(ghosts);
  });
  distribute(s, "start");
}

void Simulation::improvePlacement(HostState& s) {
  // Walls of boundary particles make the fluid's neighbourhood a hollow box, which a z-first
  // lexicographic placement lays badly (the dam break at 7,7,7: 0.67 of the interacting pairs found).
  // The re-layout's candidates, refined (src/relayout.hpp), do far better; the placed grid is kept
  // if none does.
  const float h = float(phys_.h);
  const std::vector<CellOffset> st = buildStencil(scene_.stencil);
  placementRecall_ = measureRecall(s, st, h, scene_.recallSamples).recall;
  if (placementRecall_ >= 0.999) return;  // a tank laid on its lattice (void cells): nothing to gain
  RelayoutChoice best = bestRelayout(s, s.dims, st, h, scene_.recallSamples, kRefinements);
  if (best.recall > placementRecall_) {
    s = std::move(best.state);
    placementRecall_ = best.recall;
    placementMethod_ = best.method;
  }
}

void Simulation::distribute(const HostState& g, const std::string& reason, std::vector<double> work, bool measured,
                            double imbalanceMeasured) {
  const int halo = std::max(1, scene_.stencil.rz);
  // Equal layers first, on every rank: the depth check (too many ranks) and its message.
  collectively(comm_, [&] { decomp_ = SlabDecomposition(dims_, comm_.size, halo); });
  std::vector<int> starts = decomp_.starts();
  double predicted = 1.0;
  if (comm_.size > 1) {
    collectively(comm_, [&] {
      if (!comm_.root()) return;
      if (work.empty() && balance_ != SlabBalance::Layers) {
        const LayerCensus c = censusOfLayers(g);
        work = balance_ == SlabBalance::Particles ? c.particles() : c.work(costs_);
      }
      if (work.empty()) return;
      const SlabDecomposition b = SlabDecomposition::balanced(dims_, comm_.size, halo, work);
      starts = b.starts();
      predicted = imbalanceOf(b.slabSums(work));
    });
    broadcastVector(comm_, starts);
    broadcastValue(comm_, predicted);
  }
  rebalances_.push_back({point_.step, reason, measured, imbalanceMeasured, predicted, {}});
  applyCuts(g, starts);
}

void Simulation::applyCuts(const HostState& g, const std::vector<int>& starts) {
  collectively(comm_, [&] { decomp_ = SlabDecomposition(dims_, std::max(1, scene_.stencil.rz), starts); });
  std::vector<int>& layers = rebalances_.back().layers;
  layers.clear();
  for (int r = 0; r < decomp_.ranks(); ++r) layers.push_back(decomp_.owned(r));
  const HostState mine = scatterSlabs(comm_, decomp_, g);
  collectively(comm_, [&] {
    ngrid_->setLayout(decomp_);
    ngrid_->load(mine);
  });
  work_.reset(comm_.size);  // a new measurement window for the new cuts
}

void Simulation::collectWork() { work_.add(comm_, ngrid_->takeWork()); }

bool Simulation::rebalance(bool force) {
  if (!isNgrid() || comm_.size == 1) return false;
  collectWork();
  const double imbalance = work_.imbalance();
  if (balance_ != SlabBalance::Work || imbalance <= 0) return false;
  if (!force && imbalance <= 1.0 + kBalanceTolerance) return false;
  const HostState g = fetchWithList();  // a re-cut builds the same pair list again
  int move = 0;
  std::vector<int> starts = decomp_.starts();
  double predicted = 0;
  collectively(comm_, [&] {
    if (!comm_.root()) return;
    const std::vector<double> lw = spreadWork(censusOfLayers(g), costs_, work_.pieces());
    const SlabDecomposition b = SlabDecomposition::balanced(dims_, comm_.size, decomp_.halo(), lw);
    predicted = imbalanceOf(b.slabSums(lw));
    // Moved only for a clear gain: the measurement is noisy, and a move costs a gather and a scatter.
    const double gain = imbalanceOf(decomp_.slabSums(lw)) - predicted;
    if (b.starts() != starts && (gain >= 0.5 * kBalanceTolerance || (force && gain > 0))) {
      move = 1;
      starts = b.starts();
    }
  });
  broadcastValue(comm_, move);
  if (!move) return false;
  broadcastVector(comm_, starts);
  broadcastValue(comm_, predicted);
  rebalances_.push_back({point_.step, "measured", true, imbalance, predicted, {}});
  applyCuts(g, starts);
  return true;
}

std::vector<double> Simulation::measuredWorkPerRank() {
  std::vector<double> all(std::size_t(comm_.size), 0.0);
  if (!isNgrid()) return all;
  collectWork();
  return allGather(comm_, work_.totalMs());
}

std::string Simulation::workTiming() const { return ngrid_ ? ngrid_->workTiming() : "none"; }

std::size_t Simulation::bytesPerParticle() const {
  const double bytes = sumOverRanks(comm_, double(solver_->deviceBytes()));
  return std::size_t((bytes + params_.nReal - 1) / params_.nReal);
}

void Simulation::advance() {
  Clock::time_point t = Clock::now();
  const auto lap = [&t](double& into) {
    const Clock::time_point now = Clock::now();
    into += secondsBetween(t, now);
    t = now;
  };
  const double dt = step_->advance(*solver_, comm_, point_);
  point_.time += dt;
  ++point_.step;
  lap(advanceSeconds_.step);
  if (point_.step % scene_.checkEvery == 0) {
    checkFinite();
    lap(advanceSeconds_.finiteCheck);
  }
  const bool layoutDue = scene_.relayoutCheckEvery > 0 && point_.step % scene_.relayoutCheckEvery == 0;
  if (traitsOf(search_).measuresRecall && layoutDue) checkShape();
  if (isNgrid() && traitsOf(search_).exact && layoutDue) checkHaloSpread();
  lap(advanceSeconds_.layoutChecks);
  if (isNgrid() && comm_.size > 1 && balanceEvery_ > 0 && point_.step % balanceEvery_ == 0) {
    rebalance();
    lap(advanceSeconds_.rebalance);
  }
}

namespace {

std::string nonFiniteMessage(const HostState& s, long long bad, long step, double time, int checkEvery) {
  std::ostringstream os;
  os.precision(9);
  os << "the state is not finite at step " << step << " (t = " << time << " s; checked every " << checkEvery
     << " steps)";
  if (bad >= 0 && bad < (long long)s.size()) {
    const Vec4 p = s.posp[bad], v = s.veld[bad];
    os << ": particle id " << s.id[bad] << " has position (" << p.x << ", " << p.y << ", " << p.z << "), velocity ("
       << v.x << ", " << v.y << ", " << v.z << "), density " << stateDensity(v) << ", pressure " << statePressure(p)
       << "; try a smaller physics.dt or a larger physics.viscosity";
  }
  return os.str();
}

}  // namespace

void Simulation::checkFinite() {
  if (!isNgrid()) {
    const long long bad = solver_->firstBadCell();
    if (bad < 0) return;
    HostState s;
    solver_->fetch(s);
    throw NonFiniteState(nonFiniteMessage(s, bad, step(), time(), scene_.checkEvery));
  }
  // The lowest bad global cell; its owner describes it to everyone.
  const long long local = solver_->firstBadCell();
  const long long first = (long long)decomp_.firstOwnedCell(comm_.rank);
  const long long bad = minOverRanks(comm_, local >= 0 ? first + local : LLONG_MAX);
  if (bad == LLONG_MAX) return;
  const int owner = decomp_.ownerOfLayer(int(bad / (long long)decomp_.layerCells()));
  std::string message;
  if (comm_.rank == owner) message = nonFiniteMessage(fetchLocal(), bad - first, step(), time(), scene_.checkEvery);
  throw NonFiniteState(broadcastString(comm_, message, owner));
}

void Simulation::checkShape() {
  if (voids_) return;  // the grid is the tank's lattice: its shape does not follow the fluid
  const std::size_t cells = dims_.cells();
  const std::size_t stride = std::max<std::size_t>(1, cells / 8192);
  // The same global cells on any rank count, gathered on rank 0 in global order.
  const std::vector<Vec4> sample = gatherSamples(comm_, solver_->samplePositions(stride));
  bool drifted = false;
  collectively(comm_, [&] {
    if (!comm_.root()) return;
    const GridDims ideal = chooseGridDims(sample, params_.nReal, scene_.spacing, minLayers_);
    drifted = gridShapeDrifted(dims_, ideal, scene_.relayoutTolerance);
  });
  broadcastValue(comm_, drifted);
  if (drifted) relayout("shape", -1.0);
}

void Simulation::checkHaloSpread() {
  // The exact grid on any rank count: a splash spreads the grid's layers in z until a cut between
  // two of them would need a halo deeper than the thinnest slab the cuts leave (rz layers; on P
  // ranks a deeper need ends the run, src/ngrid_solver.cpp). Past rz the grid is laid afresh from
  // the state, as at the start, which brings its layers back to z-planes. The test depends on the
  // grid alone, so 1 and P ranks re-lay at the same steps, into the same grid, and stay bit for bit
  // equal. A re-lay that does not bring the need back under rz is not tried again for a while.
  const int limit = std::max(1, scene_.stencil.rz);
  if (point_.step < point_.nextRelayoutTry || ngrid_->deepestHaloNeed() <= limit) return;
  if (!relayOnDevice()) relayOnHost();
  if (ngrid_->deepestHaloNeed() > limit) backOffRelayouts();
  else point_.relayoutBackoff = 5;
}

bool Simulation::relayOnDevice() {
  // One rank, a backend that lays its grid where the state lives (gpu.relayout_on_device): the same
  // dims from the same positions, the same placement and the same slab as relayOnHost, bit for bit,
  // without the state's trip to the host and back. false: not here, or declined (the new grid would
  // not fit on the card), nothing changed.
  if (voids_ || !ngrid_->placesInGrid()) return false;
  const Clock::time_point t0 = Clock::now();
  float lo[3], hi[3];
  if (ngrid_->activeExtents(lo, hi) == 0) throw std::invalid_argument("grid: no particles to measure");
  const GridDims to = chooseGridDims(lo, hi, params_.nReal, scene_.spacing, minLayers_);
  const Clock::time_point t1 = Clock::now();
  // As distribute(s, "relayout") cuts and records one rank's slab.
  const int halo = std::max(1, scene_.stencil.rz);
  const SlabDecomposition d(to, halo, SlabDecomposition(to, comm_.size, halo).starts());
  if (!ngrid_->placeInGrid(d)) return false;
  relayouts_.push_back({point_.step, dims_, to, 1.0, 1.0, "halo", kInitialPlacement, true});
  dims_ = to;
  decomp_ = d;
  rebalances_.push_back({point_.step, "relayout", false, 0.0, 1.0, {decomp_.owned(0)}});
  work_.reset(comm_.size);
  RelayoutRecord& r = relayouts_.back();
  r.fetchSeconds = secondsBetween(t0, t1);
  r.placeSeconds = secondsBetween(t1, Clock::now());
  r.onDevice = true;
  return true;
}

void Simulation::relayOnHost() {
  const Clock::time_point t0 = Clock::now();
  HostState s = fetch();
  const Clock::time_point t1 = Clock::now();
  GridDims to{};
  std::size_t newVoids = voidCells_;
  collectively(comm_, [&] {
    if (!comm_.root()) return;
    to = gridFor(s, newVoids);
    placeInGrid(s, to);
  });
  broadcastValue(comm_, to);
  broadcastValue(comm_, newVoids);
  const Clock::time_point t2 = Clock::now();
  relayouts_.push_back({point_.step, dims_, to, 1.0, 1.0, "halo", kInitialPlacement, true});
  dims_ = to;
  voidCells_ = newVoids;
  distribute(s, "relayout");
  RelayoutRecord& r = relayouts_.back();
  r.fetchSeconds = secondsBetween(t0, t1);
  r.placeSeconds = secondsBetween(t1, t2);
  r.loadSeconds = secondsBetween(t2, Clock::now());
}

void Simulation::backOffRelayouts() {
  // Twice as long after each fruitless re-layout in a row (5, 10, 20, ... checks, at most 160).
  point_.nextRelayoutTry = point_.step + point_.relayoutBackoff * std::max(1, scene_.relayoutCheckEvery);
  point_.relayoutBackoff = std::min(point_.relayoutBackoff * 2, 160L);
}

GridDims Simulation::gridFor(HostState& s, std::size_t& voids) const {
  if (!voids_) return chooseGridDims(s, scene_.spacing, minLayers_);
  // The voids laid anew where the tank's sites are empty now.
  const SiteLattice lattice = siteLattice(scene_, phys_);
  voids = fillVoids(s, lattice);
  return voidGridDims(lattice, s.size(), minLayers_);
}

RecallStats Simulation::recall() {
  if (!traitsOf(search_).measuresRecall) return {};
  return recallOf(fetch());
}

RecallStats Simulation::recallOf(const HostState& fetched) {
  if (!traitsOf(search_).measuresRecall) return {};
  RecallStats r;
  collectively(comm_, [&] {
    if (comm_.root()) r = measureRecall(fetched, stencil_, params_.h, scene_.recallSamples);
  });
  broadcastValue(comm_, r);
  return r;
}

void Simulation::restore(const RunPoint& at, const HostState& state) {
  collectively(comm_, [&] {
    if (!comm_.root()) return;
    if (state.nReal != params_.nReal)
      throw std::runtime_error("restart: the checkpoint holds " + std::to_string(state.nReal) + " particles, the scene " +
                               std::to_string(params_.nReal));
    if (isNgrid() && state.size() != state.dims.cells())
      throw std::runtime_error("restart: the checkpoint's grid " + dimsString(state.dims) + " does not match its " +
                               std::to_string(state.size()) + " cells");
    if (state.nFluid() != params_.nFluid)
      throw std::runtime_error("restart: the checkpoint holds " + std::to_string(state.nBound) +
                               " boundary particles, the scene " + std::to_string(params_.nReal - params_.nFluid));
    if (state.withPrev != phys_.wcsph || (state.withPrev && state.prev.size() != state.size()))
      throw std::runtime_error(std::string("restart: the checkpoint was written by the ") +
                               (state.withPrev ? "wcsph" : "mueller") + " model, the scene runs " +
                               (phys_.wcsph ? "wcsph" : "mueller"));
  });
  point_ = at;
  if (!isNgrid()) {
    solver_->load(state);
    return;
  }
  GridDims d = state.dims;
  broadcastValue(comm_, d);
  dims_ = d;
  distribute(state, "restart");
}

HostState Simulation::fetchLocal() {
  HostState s;
  solver_->fetch(s);
  return s;
}

Diagnostics Simulation::diagnostics() {
  WallPlanes walls;
  if (!wallPlanesOf(&scene_, walls)) {  // more solids than the sums test: from the fetched state
    const HostState s = fetch();
    return comm_.root() ? computeDiagnostics(s, params_, &scene_) : Diagnostics{};
  }
  const StateSums mine = solver_->stateSums(walls);
  std::vector<double> v(mine.sum, mine.sum + kStateSums);
  v.insert(v.end(), mine.top, mine.top + kStateTops);
  const std::vector<double> all = gatherOnRoot(comm_, v);
  StateSums total;
  for (std::size_t r = 0; r + v.size() <= all.size(); r += v.size()) {
    StateSums one;
    std::copy_n(all.begin() + long(r), kStateSums, one.sum);
    std::copy_n(all.begin() + long(r) + kStateSums, kStateTops, one.top);
    total.add(one);
  }
  return diagnosticsFromSums(total, params_);
}

HostState Simulation::fetch() {
  if (!isNgrid()) return fetchLocal();
  return gatherSlabs(comm_, decomp_, fetchLocal());
}

HostState Simulation::fetchWithList() {
  if (!ngrid_) return fetch();
  HostState s;
  ngrid_->fetchWithList(s);
  return gatherSlabs(comm_, decomp_, s);
}

std::vector<long long> Simulation::activeParticlesPerRank() {
  const HostState s = fetchLocal();
  long long n = 0;
  for (std::size_t c = 0; c < s.size(); ++c) n += isActive(s.id[c], params_.nReal) ? 1 : 0;
  return allGather(comm_, n);
}

bool Simulation::relayout(const std::string& reason, double recallBefore) {
  // A refused attempt backs off, except that a recall well under the threshold (by 0.02) always
  // gets its attempt: the fluid has changed since.
  const bool urgent = recallBefore >= 0 && recallBefore < scene_.recallThreshold - 0.02;
  if (!isNgrid() || (point_.step < point_.nextRelayoutTry && !urgent)) return false;
  // On several ranks rank 0 decides on the gathered state and tells everyone.
  HostState s = fetch();
  struct Decision {
    GridDims to;
    double before, after;
    int accepted;
  } dec{};
  std::string method;
  HostState chosen;
  std::size_t newVoids = voidCells_;
  // Slabs weighted by work: where each real particle was in the old grid, so that it carries the
  // time measured there into the new one.
  const bool carry = balance_ == SlabBalance::Work && comm_.size > 1;
  LayerCensus oldCensus;
  std::vector<int> oldLayer;
  collectively(comm_, [&] {
    if (!comm_.root()) return;
    dec.before = recallBefore >= 0 ? recallBefore : measureRecall(s, stencil_, params_.h, scene_.recallSamples).recall;
    if (carry) {
      oldCensus = censusOfLayers(s);
      oldLayer.assign(params_.nReal, 0);
      const std::size_t layer = std::size_t(s.dims.nx) * std::size_t(s.dims.ny);
      for (std::size_t c = 0; c < s.size(); ++c)
        if (isActive(s.id[c], params_.nReal)) oldLayer[idOf(s.id[c])] = int(c / layer);
    }
    dec.to = gridFor(s, newVoids);
    RelayoutChoice best =
        bestRelayout(s, dec.to, stencil_, params_.h, scene_.recallSamples, phys_.wcsph ? kRefinements : 0);
    dec.after = best.recall;
    dec.accepted = best.recall > dec.before ? 1 : 0;
    method = best.method;
    chosen = std::move(best.state);
  });
  broadcastValue(comm_, dec);
  method = broadcastString(comm_, method);
  const bool accepted = dec.accepted != 0;
  relayouts_.push_back({point_.step, dims_, dec.to, dec.before, dec.after, reason, method, accepted});
  if (!accepted) {
    // The grid as it is beats every re-layout: leave it, and wait before trying again.
    backOffRelayouts();
    return false;
  }
  point_.relayoutBackoff = 5;
  dims_ = dec.to;
  broadcastValue(comm_, newVoids);
  voidCells_ = newVoids;
  if (!carry) {
    distribute(chosen, "relayout");
    return true;
  }
  // Each particle's share of its old layer's measured time (as the cost model splits a layer among
  // its cells), and a void cell's, summed over the new grid's layers.
  collectWork();
  const double imbalance = work_.imbalance();
  std::vector<double> work;
  collectively(comm_, [&] {
    if (!comm_.root() || imbalance <= 0) return;
    const std::vector<double> measured = spreadWork(oldCensus, costs_, work_.pieces());
    const std::vector<double> model = oldCensus.work(costs_);
    std::vector<double> perUnit(model.size(), 0.0);
    double measuredSum = 0, modelSum = 0;
    for (std::size_t k = 0; k < model.size(); ++k) {
      perUnit[k] = model[k] > 0 ? measured[k] / model[k] : 0.0;
      measuredSum += measured[k];
      modelSum += model[k];
    }
    const double voidCost = (modelSum > 0 ? measuredSum / modelSum : 1.0) * costs_.voidCell;
    const std::size_t layer = std::size_t(chosen.dims.nx) * std::size_t(chosen.dims.ny);
    work.assign(std::size_t(chosen.dims.nz), 0.0);
    for (std::size_t c = 0; c < chosen.size(); ++c) {
      const std::uint32_t id = chosen.id[c];
      double w = 0;
      if (isActive(id, params_.nReal))
        w = perUnit[oldLayer[idOf(id)]] * (isFluid(id, params_) ? costs_.fluid : costs_.boundary);
      else if (std::isfinite(chosen.posp[c].x)) w = voidCost;
      work[c / layer] += w;
    }
  });
  distribute(chosen, "relayout", work, imbalance > 0, imbalance);
  return true;
}

}  // namespace ngrid
