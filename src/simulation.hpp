// The simulation: a scene set up on a solver, stepped, with its grid kept in the fluid's shape and
// its state checked for NaN and Inf.
#pragma once
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "grid_layout.hpp"
#include "recall.hpp"
#include "scene.hpp"
#include "setup.hpp"
#include "solver.hpp"

namespace ngrid {

struct RelayoutRecord {
  long step;
  GridDims from, to;
  double recallBefore, recallAfter;  // sampled recall of the grid before, and of the best candidate
  std::string reason;                // "shape" or "recall"
  std::string method;                // the winning placement
  bool accepted;                     // false: no candidate beat the grid as it was, which stayed
};

struct SimulationOptions {
  std::string backend = "cpu";     // cpu | cuda | auto
  std::string neighbors;           // empty: the scene's run.neighbors
  int device = 0;
  long long nudgeId = -1;          // >= 0: move this particle's x by one ulp before placement (noise floor)
};

class Simulation {
 public:
  Simulation(const Scene& scene, const SimulationOptions& opt);

  void advance();              // one step, plus the periodic checks
  HostState fetch();           // the state (grid order for ngrid)
  RecallStats recall();        // sampled recall of the current grid (1 for the comparator)

  const Scene& scene() const { return scene_; }
  const DerivedPhysics& physics() const { return phys_; }
  const SphParams& params() const { return params_; }
  const std::vector<CellOffset>& stencil() const { return stencil_; }
  const std::vector<RelayoutRecord>& relayouts() const { return relayouts_; }
  Solver& solver() { return *solver_; }
  bool isNgrid() const { return neighbors_ == "ngrid"; }
  const std::string& neighbors() const { return neighbors_; }
  GridDims dims() const { return dims_; }
  long step() const { return step_; }
  double time() const { return double(step_) * phys_.dt; }
  std::uint32_t particles() const { return params_.nReal; }
  int placementRounds() const { return placementRounds_; }
  std::size_t bytesPerParticle() const;  // device bytes of the state and search structures, per real particle

  // Continues from a saved state (a checkpoint): the grid-ordered state, the step it was taken at
  // and the step before which no re-layout is tried. Bit for bit the run that was interrupted.
  void restore(long step, long nextRelayoutTry, const HostState& state);
  long nextRelayoutTry() const { return nextRelayoutTry_; }

  // Tries to re-lay the grid now (ngrid only) and records the attempt; returns whether the new
  // layout was taken. recallBefore < 0: measure it.
  bool relayout(const std::string& reason, double recallBefore);

 private:
  void checkFinite();
  void checkShape();

  Scene scene_;
  DerivedPhysics phys_;
  SphParams params_;
  std::vector<CellOffset> stencil_;
  std::string neighbors_;
  std::unique_ptr<Solver> solver_;
  GridDims dims_;
  long step_ = 0;
  long nextRelayoutTry_ = 0;
  int placementRounds_ = 0;
  std::vector<RelayoutRecord> relayouts_;
};

// Thrown when the state stops being finite: names the step and the particle.
struct NonFiniteState : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace ngrid
