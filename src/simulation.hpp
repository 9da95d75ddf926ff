// The simulation: a scene set up on a solver, stepped, with its grid kept in the fluid's shape and
// its state checked for NaN and Inf.
#pragma once
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "diagnostics.hpp"
#include "grid_layout.hpp"
#include "io/run_point.hpp"
#include "mpi/collective.hpp"
#include "mpi/comm.hpp"
#include "mpi/slab_decomposition.hpp"
#include "recall.hpp"
#include "scene.hpp"
#include "search_choice.hpp"
#include "setup.hpp"
#include "solver.hpp"
#include "step_policy.hpp"
#include "work_window.hpp"

namespace ngrid {

struct RelayoutRecord {
  long step;
  GridDims from, to;
  double recallBefore, recallAfter;  // sampled recall of the grid before, and of the best candidate
  std::string reason;                // "shape" or "recall" (the stencil), "halo" (the exact grid)
  std::string method;                // the winning placement
  bool accepted;                     // false: no candidate beat the grid as it was, which stayed
  // Host seconds (rank 0's clock): gathering the state, laying it into the new grid, scattering it
  // onto the ranks and loading it (the halo re-layout's; 0 where not measured). On the device
  // (gpu.relayout_on_device): the extents' order statistics for the dims, then the whole placement.
  double fetchSeconds = 0, placeSeconds = 0, loadSeconds = 0;
  // Laid on the card (gpu.relayout_on_device); false: on the host, where the card declined (the new
  // grid outgrew its buffers, or the placement's scratch did not fit) or does not lay.
  bool onDevice = false;
};

// A placement of the slab cuts (ngrid run --balance), for summary.json.
struct RebalanceRecord {
  long step;
  std::string reason;          // "start", "restart", "relayout" or "measured" (the periodic check)
  bool measured;               // the weights were measured times (else the cost model or the counts)
  double imbalanceMeasured;    // the ranks' measured work over the window before, max / mean (0: none)
  double imbalancePredicted;   // of the weights under the new cuts, max / mean
  std::vector<int> layers;     // per rank, after
};

struct SimulationOptions {
  std::string backend = "cpu";     // cpu | cuda | auto
  std::string neighbors;           // empty: the scene's run.neighbors
  int device = 0;
  long long nudgeId = -1;          // >= 0: move this particle's x by one ulp before placement (noise floor)

  // Distribution: one Z slab of the grid per rank of `comm` (mpi/); one rank is one slab with no
  // neighbours, and makes no MPI call.
  Comm comm = Comm::self();
  std::string transport = "mpi";   // halo transport: mpi | nccl
  // Floor on NZ for every grid choice (start and re-layouts); 0: 1 on one rank, ranks * rz on
  // several, so that every slab keeps rz layers. Runs with the same floor are bit-identical at
  // any rank count.
  int minLayers = 0;
  int interiorChunks = 4;          // chunks of interior layers between polls of the halo messages
  // Where the slab cuts go (mpi/slab_decomposition.hpp): layers | particles | work. Any choice
  // gives the same state bit for bit; work balances the cost model at set-up and the measured
  // time per layer after, re-balanced at every re-layout and at the periodic check.
  std::string balance = "work";
  // work: every this many steps the ranks compare their work measured since the cuts last moved;
  // when the largest exceeds the mean by more than 10% the cuts move to the measured layer times
  // (0: at set-up and re-layouts only).
  int balanceEvery = 100;
  bool overlap = true;             // false: every layer after the halo exchange (for measurements)
};

class NgridSolver;

// The host's wall-clock seconds inside advance(), by part: the step itself (its kernels, their
// synchronisations and the host work between them), the periodic non-finite check, the grid's
// shape and halo-spread checks with the re-layouts they start, and the periodic re-balance. Beside
// the stage times (the device's own timers, which leave out the gaps between stages) they say where
// a run's wall time goes (summary.json "host_seconds").
struct AdvanceSeconds {
  double step = 0, finiteCheck = 0, layoutChecks = 0, rebalance = 0;
};

// What `ranks` ranks with `search` cannot run of the scene (mDBC walls on several ranks or without an
// exact search; both backends run every model and wall): throws, naming the key and what to run
// instead. Simulation's constructor asks it first; it needs no device.
void refuseUnsupported(const Scene& scene, int ranks, NeighbourSearch search);

class Simulation {
 public:
  Simulation(const Scene& scene, const SimulationOptions& opt);

  // On several ranks every call below that touches the state is collective: every rank calls it.
  void advance();              // one step (WCSPH: its dt from the CFL condition), plus the periodic checks
  HostState fetch();           // the global state (grid order for ngrid); on several ranks on rank 0 only
  // fetch(), with the pair list's reference (HostState::listRef) when the exact grid keeps a list:
  // restore() or a re-cut of the result builds the same list again.
  HostState fetchWithList();
  HostState fetchLocal();      // this rank's owned layers (dims NX x NY x owned); one rank: the state
  // The global state's diagnostics (src/diagnostics.hpp) summed where each rank's state lives
  // (Solver::stateSums) and added on rank 0 in rank order; valid on rank 0 only. Moves a few
  // kilobytes, not the state: an output that writes no snapshot takes it instead of fetch().
  Diagnostics diagnostics();
  RecallStats recall();        // sampled recall of the current grid (1 for the comparator), on every rank
  // Recall of a state fetched with fetch(): measured on rank 0, the result on every rank.
  RecallStats recallOf(const HostState& fetched);

  const Scene& scene() const { return scene_; }
  const DerivedPhysics& physics() const { return phys_; }
  const SphParams& params() const { return params_; }
  const std::vector<CellOffset>& stencil() const { return stencil_; }
  const std::vector<RelayoutRecord>& relayouts() const { return relayouts_; }
  const AdvanceSeconds& advanceSeconds() const { return advanceSeconds_; }
  Solver& solver() { return *solver_; }
  // Whether the search runs on the neighbourhood grid (the exact grid or the stencil), else the comparator.
  bool isNgrid() const { return traitsOf(search_).onGrid; }
  NeighbourSearch search() const { return search_; }
  SearchTraits searchTraits() const { return traitsOf(search_); }
  std::string neighbors() const { return searchName(search_); }
  const GridSearch& gridSearch() const { return gridSearch_; }
  GridDims dims() const { return dims_; }
  long step() const { return point_.step; }
  double time() const { return point_.time; }
  const RunPoint& point() const { return point_; }
  const TimeStepStats& timeSteps() const { return step_->timeSteps(); }
  bool wcsph() const { return phys_.wcsph; }
  // The time integration, as summary.json and the checkpoints name it: the scene's physics.integrator
  // for WCSPH, "mueller" (its semi-implicit Euler) for Mueller.
  std::string integrator() const;
  std::uint32_t particles() const { return params_.nReal; }
  int placementRounds() const { return placementRounds_; }
  double placementRecall() const { return placementRecall_; }
  const std::string& placementMethod() const { return placementMethod_; }
  bool voidCellsOn() const { return voids_; }
  std::size_t voidCells() const { return voidCells_; }
  std::size_t bytesPerParticle() const;  // device bytes of the state and search structures, per real particle

  const Comm& comm() const { return comm_; }
  BackendKind backendKind() const { return kind_; }  // the backend this rank runs on
  NgridSolver* ngridSolver() { return ngrid_; }  // null for the comparator
  const SlabDecomposition& decomposition() const { return decomp_; }  // ngrid only
  int minLayers() const { return minLayers_; }
  std::vector<long long> activeParticlesPerRank();  // real particles in each rank's owned layers

  // Continues from a saved state (a checkpoint): the grid-ordered state and where the run stood.
  // Bit for bit the run that was interrupted.
  // On several ranks `state` is the global state, read on rank 0 and scattered to the slabs.
  void restore(const RunPoint& at, const HostState& state);

  // Tries to re-lay the grid now (ngrid only) and records the attempt; returns whether the new
  // layout was taken. recallBefore < 0: measure it.
  bool relayout(const std::string& reason, double recallBefore);

  // Slabs weighted by work. rebalance() adds the work measured since the last check to the window
  // (since the cuts last moved; collective); with --balance work and the largest rank's work in it
  // more than kBalanceTolerance over the mean (or `force`), moves the cuts to the measured time of
  // each layer, when that promises at least half the tolerance, and returns whether they moved.
  bool rebalance(bool force = false);
  SlabBalance balance() const { return balance_; }
  int balanceEvery() const { return balanceEvery_; }
  const CellCosts& cellCosts() const { return costs_; }
  const std::vector<RebalanceRecord>& rebalances() const { return rebalances_; }
  double lastMeasuredImbalance() const { return work_.imbalance(); }  // of the window (0: none yet)
  // Every rank's measured work (ms) since set-up, on every rank (collective; takes the pending pieces).
  std::vector<double> measuredWorkPerRank();
  std::string workTiming() const;
  // 10%: on the shared 2-core machine the same cuts measured 5 to 7% apart from window to window.
  static constexpr double kBalanceTolerance = 0.10;

 private:
  void checkFinite();
  void checkShape();
  void checkHaloSpread();
  // checkHaloSpread's re-layout: where the state lives (one rank, a backend that lays the grid;
  // false where not, nothing changed), else fetched, laid on rank 0 and distributed.
  bool relayOnDevice();
  void relayOnHost();
  void backOffRelayouts();  // the next re-layout try later, by the growing back-off of point_
  // The grid dims for the global state s (on rank 0) as a fresh placement lays it: with void cells,
  // the voids laid anew into s (their count into `voids`).
  GridDims gridFor(HostState& s, std::size_t& voids) const;
  void improvePlacement(HostState& s);
  // The cuts for the grid dims_ (on rank 0 from `workOnRoot`, one weight per layer, or when empty
  // from the --balance mode and the state), then scatter and load.
  void distribute(const HostState& globalOnRoot, const std::string& reason, std::vector<double> workOnRoot = {},
                  bool measured = false, double imbalanceMeasured = 0);
  void applyCuts(const HostState& globalOnRoot, const std::vector<int>& starts);
  void collectWork();  // collective: the pieces since the last call into the window (on rank 0) and the totals

  Scene scene_;
  DerivedPhysics phys_;
  SphParams params_;
  std::vector<CellOffset> stencil_;
  NeighbourSearch search_ = NeighbourSearch::Grid;
  GridSearch gridSearch_;
  std::unique_ptr<Solver> solver_;
  GridDims dims_;
  RunPoint point_;
  std::unique_ptr<StepPolicy> step_;  // the model's step (src/step_policy.hpp)
  int placementRounds_ = 0;
  double placementRecall_ = -1;   // sampled recall of the initial placement (WCSPH), -1 if not measured
  static constexpr const char* kInitialPlacement = "lexicographic z,y,x";
  std::string placementMethod_ = kInitialPlacement;
  bool voids_ = false;            // the grid is the tank's lattice, its empty sites void cells
  std::size_t voidCells_ = 0;
  static constexpr int kRefinements = 8;  // WCSPH re-layouts: refinements of the best candidate
  std::vector<RelayoutRecord> relayouts_;
  AdvanceSeconds advanceSeconds_;
  Comm comm_;
  BackendKind kind_ = BackendKind::Cpu;
  int minLayers_ = 1;
  SlabDecomposition decomp_;
  NgridSolver* ngrid_ = nullptr;  // solver_, when it is the neighbourhood grid
  SlabBalance balance_ = SlabBalance::Work;
  int balanceEvery_ = 100;
  CellCosts costs_;
  std::vector<RebalanceRecord> rebalances_;
  WorkWindow work_;  // the work measured since the cuts last moved (src/work_window.hpp)
};

}  // namespace ngrid
