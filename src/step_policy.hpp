// How one step of a physics model advances the solver: its time step and what it asks of the
// solver, one class per model (physics.model), chosen once by stepPolicyFor. src/simulation.cpp
// asks the policy, never the model's name.
#pragma once
#include <memory>

#include "io/run_point.hpp"
#include "mpi/collective.hpp"
#include "mpi/comm.hpp"
#include "scene.hpp"
#include "solver.hpp"
#include "time_step.hpp"

namespace ngrid {

// Thrown when the state stops being finite: names the step and the particle. On several ranks every
// rank throws it with the same message.
struct NonFiniteState : CollectiveError {
  using CollectiveError::CollectiveError;
};

class StepPolicy {
 public:
  virtual ~StepPolicy() = default;
  // One step of the solver from `at` (whose Verlet counter or symplectic step it moves); returns its
  // dt. Collective on several ranks (the same dt on every rank). Neither the time nor the step number
  // is moved here.
  virtual double advance(Solver& solver, const Comm& comm, RunPoint& at) = 0;
  // The time steps taken so far (zeros for a fixed step).
  virtual const TimeStepStats& timeSteps() const = 0;
};

// The policy of the scene's model: Mueller's fixed step (Solver::step), or WCSPH's variable step
// (DualSPHysics' DtVariable, src/time_step.hpp) with the scene's physics.integrator: the interaction
// and the Verlet integration with an Euler step every verlet_steps (DualSPHysics' ComputeVerlet), or
// the symplectic scheme's predictor and corrector, an interaction each (DualSPHysics'
// ComputeStep_Sym; kernels/symplectic_math.hpp), whose step carries over in RunPoint::symplecticDt.
std::unique_ptr<StepPolicy> stepPolicyFor(const Scene& scene, const DerivedPhysics& phys);

}  // namespace ngrid
