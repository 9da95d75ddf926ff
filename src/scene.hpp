// A scene: the box, the fluid blocks, the physics, the stencil and the run settings.
// Parsed from TOML (see README "Scene keys"); every value validated with the key in the message.
// The keys that choose among named options hold enums (src/scene_choices.hpp).
#pragma once
#include <array>
#include <string>
#include <vector>

#include "kernels/neighbour_search.hpp"
#include "kernels/stencil.hpp"
#include "scene_choices.hpp"

namespace ngrid {

using Vec3d = std::array<double, 3>;

struct FluidBlock {
  Vec3d min{}, max{};   // m
  Vec3d velocity{};     // m/s
};

// A solid block of fixed boundary particles (physics.model = "wcsph"): filled with the lattice like
// a fluid block, the layers within the boundary depth of its faces kept; fluid lattice points inside
// it are removed.
struct SolidBlock {
  Vec3d min{}, max{};   // m
};

// A probe sampled every run.probe_interval into OUT/probes.csv.
struct Probe {
  std::string name;
  ProbeKind kind = kProbeHeight;  // height: water depth under (x, y); pressure: the pressure at the point
  Vec3d position{};     // m
};

struct Scene {
  std::string name = "dam_break";
  Vec3d boxMin{}, boxMax{};
  std::vector<FluidBlock> fluid;
  std::vector<SolidBlock> solids;   // wcsph only
  std::vector<Probe> probes;

  // physics; 0 means "derive" where the README says so
  PhysicsModel model = kModelWcsph;  // wcsph | mueller
  double spacing = 0;        // lattice spacing (m)
  double restDensity = 1000; // kg/m^3
  Vec3d gravity{0, 0, -9.81};
  double soundSpeed = 0;     // m/s; default: wcsph coefsound sqrt(g H), mueller 10 sqrt(2 g H)
  double dt = 0;             // s; wcsph: 0 = variable (CFL); mueller: default 0.2 h / c0

  // physics.model = "wcsph" (README "Physics")
  KernelKind kernel = kKernelWendland;        // wendland | cubic
  double coefh = 1.0;                         // h = coefh sqrt(3) dp; the support is 2h
  double coefsound = 20.0;                    // c0 = coefsound sqrt(g H), H the highest still-water level
  ViscosityModel viscosityModel = kViscosityArtificial;  // artificial | laminar
  double alpha = 0.01;                        // artificial viscosity
  double kinematicViscosity = 1e-6;           // m^2/s, laminar viscosity
  DiffusionTerm diffusionTerm = kDiffusionFourtakas;     // fourtakas | fourtakas_full | none
  double densityDiffusion = 0.1;              // delta
  double densityOutMin = 0, densityOutMax = 0;  // kg/m^3: fluid whose density leaves the range is excluded; 0: none
  double cfl = 0.2;
  Integrator integrator = Integrator::Verlet;  // verlet | symplectic (src/step_policy.hpp)
  int verletSteps = 40;                       // verlet: an Euler step every verletSteps steps
  std::vector<std::string> boundaryFaces{"x-", "x+", "y-", "y+", "z-"};  // the box's walls (z+: a lid)
  int boundaryLayers = 0;                     // 0: ceil(2h / dp - 1/2), the support behind a wall's face
  BoundaryModel boundaryModel = kBoundaryDbc;  // dbc | mdbc (kernels/sph_params.hpp)
  MdbcExtrapolation mdbcExtrapolation = kMdbcPressureClone;  // pressure_clone | gradient | shepard
  bool mdbcNoPenetration = false;             // mdbc: DualSPHysics 5.4's penetration control (kernels/mdbc_math.hpp)
  bool allowThinBoundary = false;             // layers under the support, as DualSPHysics' single-layer tanks
  Lattice lattice = Lattice::Box;             // box | blocks (src/scene_choices.hpp); box: the faces below are moved onto it

  // physics.model = "mueller" (the paper's graphics SPH, for its Tables 1 and 2)
  double h = 0;              // smoothing radius (m); default 2 * spacing
  double stiffness = 0;      // m^2/s^2; default c0^2
  double viscosity = 0;      // Pa s; default 5e-4 rho0 h c0 (README)
  double mass = 0;           // kg; default rho0 / (lattice poly6 sum)
  double wallDamping = 0.9;
  bool clampNegativePressure = true;  // p = max(0, k (rho - rho0)): no tensile clumping

  StencilSpec stencil;

  // grid maintenance
  int relayoutCheckEvery = 10;       // steps between shape checks
  double relayoutTolerance = 0.25;   // relative change of a grid dimension that triggers a re-layout
  double recallThreshold = 0.99;     // sampled recall under this triggers a re-layout
  int recallSamples = 2048;          // particles sampled for recall
  bool voidCells = true;             // WCSPH with walls or solids: fill the tank's empty sites (src/void_cells.hpp)
  bool voidCellsSet = false;         // grid.void_cells was given (else the search's default: the stencil's)
  // the exact grid (run.neighbors = "grid", kernels/exact_search.hpp)
  int brickCells = 8;                // cells per brick along an X row
  double binSize = 1.0;              // the bins' size, in supports (2h for WCSPH, h for Mueller)
  Vec3d brickExtent{10.0, 3.0, 4.0}; // spacings: a brick's box wider than this on an axis is split into its cells
  double listSkin = 0.15;            // WCSPH: the pair list's skin, a fraction of the support (0: search every step)
  bool listCloseFirst = false;       // true: the list's candidates within the support first (measured slower); false: the search's order
  // WCSPH: the inner list's skin (kernels/pair_list.hpp pruneCandidates), a fraction of the support;
  // 0, or not under listSkin: none, the list itself walked
  double listInnerSkin = 0.03;

  // run
  double endTime = 1.0;      // s
  long steps = 0;            // overrides endTime when > 0
  double outputInterval = 0.02; // s of simulated time between snapshots; 0 = none
  NeighbourSearch neighbors = NeighbourSearch::Grid;  // grid | stencil | uniform (src/search_choice.hpp)
  OutputFormat format = OutputFormat::Vtk;  // vtk | hdf5 | none
  double checkpointInterval = 0.2;  // s of simulated time between checkpoints; 0 = only on SIGTERM
  bool finalCheckpoint = true;      // a checkpoint of the last step when the run completes
  double probeInterval = 0.001;     // s of simulated time between probe samples
  int checkEvery = 20;       // steps between NaN/Inf checks of the state

  // GPU tuning (the CUDA backend; the CPU ignores it): the gather kernels' shape and the rounds of
  // odd-even transposition tried before the bitonic network in the line sorts (README "Scene keys").
  GpuGather gpuGather = GpuGather::Tiled;  // tiled | tiled1 | tiled4 | direct
  ExactKernel exactKernel = ExactKernel::Queued;  // queued | flat (EXPERIMENTAL)
  ListWalk listWalk = ListWalk::Prefetch;         // prefetch | fused | plain
  ListBuild listBuild = ListBuild::Warp;          // warp | thread
  bool relayoutOnDevice = true;                    // gpu.relayout_on_device: one rank's halo re-layout on the card
  double listRoom = 0.125;                        // the CUDA list build's room to spare (0: none)
  int gpuSortRounds = 4;

  std::string sourceText;    // the TOML text after --set overrides (for provenance)
};

// Derived physical constants, computed once from a validated scene.
struct DerivedPhysics {
  bool wcsph = true;
  double h = 0;            // the neighbour cutoff (m): Mueller's h, WCSPH's support 2 kh
  double kh = 0;           // WCSPH: the smoothing length (m)
  double c0 = 0;           // m/s
  double mass = 0;         // kg
  double fluidHeight = 0;  // m: the highest still-water level above the box floor
  double dt = 0;           // s: the fixed step (Mueller, or physics.dt); WCSPH variable: 0
  double dtMax = 0;        // s: Mueller's stability bound
  double dtEstimate = 0;   // s: CFL kh / c0, the variable step at rest (progress estimates)
  double dtMin = 0;        // s: WCSPH's floor on the variable step, 0.05 kh / c0 (as DualSPHysics)
  int boundaryLayers = 0;  // WCSPH: layers of boundary particles on each wall and solid face
  double stiffness = 0, viscosity = 0;  // Mueller
};

// boundary.lattice = "box": moves the box's upper faces and every face of the fluid and solid blocks
// to the nearest face of the cells of a spacing laid from the box's lower corner (parseScene does).
void snapToBoxLattice(Scene& s);

// Parses TOML text (from `origin`, used in messages) and applies `key=value` overrides.
Scene parseScene(const std::string& text, const std::string& origin, const std::vector<std::string>& overrides);
Scene loadSceneFile(const std::string& path, const std::vector<std::string>& overrides);
// The keys (dotted, arrays of tables indexed: "fluid[1].min") whose values differ between two scene
// texts, or that one of them lacks; a text that does not parse gives one entry saying so.
std::vector<std::string> sceneKeysDiffering(const std::string& a, const std::string& b);
Scene defaultScene(const std::vector<std::string>& overrides = {});
const char* defaultSceneText();

DerivedPhysics derivePhysics(const Scene& s);

}  // namespace ngrid
