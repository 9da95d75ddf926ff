// A solver: one neighbour method (neighbourhood grid or the uniform-grid comparator) on one backend.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "kernels/backend.hpp"
#include "scene.hpp"

namespace ngrid {

class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string method() const = 0;
  virtual std::string device() const = 0;
  virtual void load(const HostState& s) = 0;  // ngrid: a placed grid; uniform: any order
  virtual void fetch(HostState& s) = 0;       // ngrid: grid order; uniform: cell order
  // Mueller (physics.model = "mueller"): maintain, density, forces + integration at its fixed dt.
  virtual void step() = 0;
  // WCSPH, in two halves around the choice of the time step: maintain, then the interaction (one
  // neighbour pass), returning this rank's maxima; then the integration with the step chosen.
  virtual StepMaxima interact() = 0;
  virtual void integrate(const VerletStep& s) = 0;
  // WCSPH's symplectic integrator: the same interaction twice a step, each followed by one stage
  // (kernels/symplectic_math.hpp); a step is counted at its corrector.
  virtual void integrateSymplectic(const SymplecticStage& s) = 0;
  // mDBC walls: whether the interactions from now on set the boundary densities from their ghost
  // nodes first (true, the default; not before the symplectic corrector's interaction).
  virtual void setMdbcCorrection(bool on) = 0;
  // This rank's sums of every probe (two each, kernels/probe_math.hpp) over its particles.
  virtual std::vector<double> probeSums(const std::vector<ProbePoint>& probes) = 0;
  // This rank's diagnostic sums (kernels/state_sums.hpp) over its particles, where they live.
  virtual StateSums stateSums(const WallPlanes& walls) = 0;
  // mDBC walls: each boundary particle's ghost node offset, by id - nFluid (src/boundary_ghosts.hpp).
  virtual void setBoundaryGhosts(const std::vector<Vec4>& ghosts) = 0;
  virtual long long firstBadCell() = 0;       // cell of the fetched state, or -1
  virtual StageTimes takeTimes() = 0;
  virtual std::size_t deviceBytes() const = 0;
  virtual std::vector<Vec4> samplePositions(std::size_t stride) = 0;
};

// The neighbourhood grid on this process alone (src/ngrid_solver.hpp: one slab, no neighbours); its
// load() takes a placed grid of any dimensions.
std::unique_ptr<Solver> makeNgridSolver(std::unique_ptr<NgridBackend> b, const SphParams& p,
                                        const std::vector<CellOffset>& stencil);
std::unique_ptr<Solver> makeUniformSolver(std::unique_ptr<UniformBackend> b, const SphParams& p,
                                          const UniformGridSpec& u);
// Cells of size h over the box, widened by `margin` (m) on every side (the walls' boundary particles).
UniformGridSpec uniformGridFor(const Scene& s, float h, double margin);

}  // namespace ngrid
