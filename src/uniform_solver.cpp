#include <cmath>
#include <stdexcept>

#include "solver.hpp"

namespace ngrid {
namespace {

class UniformSolver final : public Solver {
 public:
  UniformSolver(std::unique_ptr<UniformBackend> b, const SphParams& p, const UniformGridSpec& u) : b_(std::move(b)) {
    b_->setParams(p, u);
  }
  std::string method() const override { return "uniform"; }
  std::string device() const override { return b_->device(); }
  void load(const HostState& s) override { b_->load(s); }
  void fetch(HostState& s) override { b_->fetch(s); }
  void step() override {
    b_->stageBegin(kMaintain);
    b_->build();
    b_->stageEnd(kMaintain);
    b_->stageBegin(kDensity);
    b_->density();
    b_->stageEnd(kDensity);
    b_->stageBegin(kForces);
    b_->forces();
    b_->stageEnd(kForces);
  }
  StepMaxima interact() override {
    b_->stageBegin(kMaintain);
    b_->build();
    b_->stageEnd(kMaintain);
    b_->stageBegin(kDensity);
    b_->interact();
    const StepMaxima m = b_->takeMaxima();
    b_->stageEnd(kDensity);
    return m;
  }
  void integrate(const VerletStep& s) override {
    b_->stageBegin(kForces);
    b_->integrate(s);
    b_->stageEnd(kForces);
  }
  void integrateSymplectic(const SymplecticStage& s) override {
    b_->stageBegin(kForces);
    b_->integrateSymplectic(s);
    b_->stageEnd(kForces);
    if (s.part == kSymplecticPredictor) ++predictors_;
  }
  void setMdbcCorrection(bool on) override { b_->setMdbcCorrection(on); }
  std::vector<double> probeSums(const std::vector<ProbePoint>& probes) override { return b_->probeSums(probes); }
  StateSums stateSums(const WallPlanes& walls) override { return b_->stateSums(walls); }
  void setBoundaryGhosts(const std::vector<Vec4>& ghosts) override { b_->setBoundaryGhosts(ghosts); }
  long long firstBadCell() override { return b_->firstBadCell(); }
  StageTimes takeTimes() override {
    StageTimes t = b_->takeTimes();
    t.steps -= predictors_;  // the backend counts a step at each integration
    predictors_ = 0;
    return t;
  }
  std::size_t deviceBytes() const override { return b_->deviceBytes(); }
  std::vector<Vec4> samplePositions(std::size_t) override { return {}; }

 private:
  std::unique_ptr<UniformBackend> b_;
  long long predictors_ = 0;  // symplectic predictors since takeTimes
};

}  // namespace

std::unique_ptr<Solver> makeUniformSolver(std::unique_ptr<UniformBackend> b, const SphParams& p,
                                          const UniformGridSpec& u) {
  return std::make_unique<UniformSolver>(std::move(b), p, u);
}

UniformGridSpec uniformGridFor(const Scene& s, float h, double margin) {
  UniformGridSpec u{};
  // Cells a hair larger than half the cutoff h, so that float rounding never puts a pair within h
  // three cells apart: the search reaches two cells on each side (DualSPHysics' -cellmode:h).
  const double cell = 0.5 * double(h) * (1.0 + 1e-5);
  u.reach = 2;
  u.invCell = float(1.0 / cell);
  for (int a = 0; a < 3; ++a) {
    u.lo[a] = float(s.boxMin[a] - margin);
    u.nc[a] = std::max(1, int(std::ceil((s.boxMax[a] - s.boxMin[a] + 2 * margin) / cell)));
  }
  if (double(u.nc[0]) * u.nc[1] * u.nc[2] > 4.0e9)
    throw std::runtime_error("uniform grid: the box holds more than 4e9 cells of half the cutoff");
  return u;
}

}  // namespace ngrid
