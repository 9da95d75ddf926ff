#include "simulation.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "relayout.hpp"

namespace ngrid {

Simulation::Simulation(const Scene& scene, const SimulationOptions& opt)
    : scene_(scene), phys_(derivePhysics(scene)), neighbors_(opt.neighbors.empty() ? scene.neighbors : opt.neighbors) {
  if (neighbors_ != "ngrid" && neighbors_ != "uniform")
    throw std::runtime_error("--neighbors must be ngrid or uniform, got \"" + neighbors_ + "\"");
  const BackendKind kind = resolveBackend(opt.backend);
  // Two buffers of the state; the comparator adds its cell arrays, small beside them.
  const std::size_t perParticle = 2 * kBytesPerParticleBuffer + 8;
  const std::size_t maxParticles = availableHostMemory() / (perParticle * 2);
  HostState s = fillScene(scene_, maxParticles);
  if (opt.nudgeId >= 0) {
    if (opt.nudgeId >= (long long)s.nReal) throw std::runtime_error("nudge: no particle with id " + std::to_string(opt.nudgeId));
    s.posp[opt.nudgeId].x = std::nextafter(s.posp[opt.nudgeId].x, INFINITY);
  }
  params_ = makeSphParams(scene_, phys_, s.nReal);
  stencil_ = buildStencil(scene_.stencil);
  if (isNgrid()) {
    dims_ = chooseGridDims(s, scene_.spacing);
    placementRounds_ = placeInGrid(s, dims_);
    solver_ = makeNgridSolver(makeNgridBackend(kind, opt.device), params_, stencil_);
  } else {
    s.dims = {int(s.size()), 1, 1};
    solver_ = makeUniformSolver(makeUniformBackend(kind, opt.device), params_, uniformGridFor(scene_, params_.h));
  }
  solver_->load(s);
}

std::size_t Simulation::bytesPerParticle() const {
  return (solver_->deviceBytes() + params_.nReal - 1) / params_.nReal;
}

void Simulation::advance() {
  solver_->step();
  ++step_;
  if (step_ % scene_.checkEvery == 0) checkFinite();
  if (isNgrid() && scene_.relayoutCheckEvery > 0 && step_ % scene_.relayoutCheckEvery == 0) checkShape();
}

void Simulation::checkFinite() {
  const long long bad = solver_->firstBadCell();
  if (bad < 0) return;
  HostState s;
  solver_->fetch(s);
  std::ostringstream os;
  os.precision(9);
  os << "the state is not finite at step " << step_ << " (t = " << time() << " s; checked every "
     << scene_.checkEvery << " steps)";
  if (bad < (long long)s.size()) {
    const Vec4 p = s.posp[bad], v = s.veld[bad];
    os << ": particle id " << s.id[bad] << " has position (" << p.x << ", " << p.y << ", " << p.z << "), velocity ("
       << v.x << ", " << v.y << ", " << v.z << "), density " << v.w << ", pressure " << p.w
       << "; try a smaller physics.dt or a larger physics.viscosity";
  }
  throw NonFiniteState(os.str());
}

void Simulation::checkShape() {
  const std::size_t cells = dims_.cells();
  const std::size_t stride = std::max<std::size_t>(1, cells / 8192);
  const std::vector<Vec4> sample = solver_->samplePositions(stride);
  const GridDims ideal = chooseGridDims(sample, params_.nReal, scene_.spacing);
  if (gridShapeDrifted(dims_, ideal, scene_.relayoutTolerance)) relayout("shape", -1.0);
}

RecallStats Simulation::recall() {
  if (!isNgrid()) return {};
  HostState s;
  solver_->fetch(s);
  return measureRecall(s, stencil_, params_.h, scene_.recallSamples);
}

void Simulation::restore(long step, long nextRelayoutTry, long relayoutBackoff, const HostState& state) {
  if (state.nReal != params_.nReal)
    throw std::runtime_error("restart: the checkpoint holds " + std::to_string(state.nReal) + " particles, the scene " +
                             std::to_string(params_.nReal));
  if (isNgrid() && state.size() != state.dims.cells())
    throw std::runtime_error("restart: the checkpoint's grid " + dimsString(state.dims) + " does not match its " +
                             std::to_string(state.size()) + " cells");
  step_ = step;
  nextRelayoutTry_ = nextRelayoutTry;
  relayoutBackoff_ = relayoutBackoff;
  if (isNgrid()) dims_ = state.dims;
  solver_->load(state);
}

HostState Simulation::fetch() {
  HostState s;
  solver_->fetch(s);
  return s;
}

bool Simulation::relayout(const std::string& reason, double recallBefore) {
  if (!isNgrid() || step_ < nextRelayoutTry_) return false;
  HostState s;
  solver_->fetch(s);
  if (recallBefore < 0) recallBefore = measureRecall(s, stencil_, params_.h, scene_.recallSamples).recall;
  const GridDims to = chooseGridDims(s, scene_.spacing);
  RelayoutChoice best = bestRelayout(s, to, stencil_, params_.h, scene_.recallSamples);
  const bool accepted = best.recall > recallBefore;
  relayouts_.push_back({step_, dims_, to, recallBefore, best.recall, reason, best.method, accepted});
  if (!accepted) {
    // The grid as it is beats every re-layout: leave it, and wait before trying again, twice as long
    // after each refusal in a row (5, 10, 20, ... checks, at most 160).
    nextRelayoutTry_ = step_ + relayoutBackoff_ * std::max(1, scene_.relayoutCheckEvery);
    relayoutBackoff_ = std::min(relayoutBackoff_ * 2, 160L);
    return false;
  }
  relayoutBackoff_ = 5;
  dims_ = to;
  solver_->load(best.state);
  return true;
}

}  // namespace ngrid
