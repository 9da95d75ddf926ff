#include "scene_choices.hpp"

namespace ngrid {
namespace {

constexpr Choice<PhysicsModel> kModels[] = {
    {kModelWcsph, "wcsph", "weakly compressible SPH of the class DualSPHysics validates (README \"Physics\")"},
    {kModelMueller, "mueller", "the paper's graphics SPH (poly6, spiky, viscosity Laplacian), for its Tables 1 and 2"},
};

constexpr Choice<KernelKind> kKernels[] = {
    {kKernelWendland, "wendland", "Wendland C2, support 2h"},
    {kKernelCubic, "cubic", "the cubic spline with Monaghan's tensile correction"},
};

constexpr Choice<ViscosityModel> kViscosities[] = {
    {kViscosityArtificial, "artificial", "Monaghan's artificial viscosity, physics.alpha"},
    {kViscosityLaminar, "laminar", "laminar viscosity, physics.kinematic_viscosity"},
};

constexpr Choice<DiffusionTerm> kDiffusionTerms[] = {
    {kDiffusionFourtakas, "fourtakas", "Fourtakas et al. 2019, off beside a boundary (DualSPHysics' DensityDT=2)"},
    {kDiffusionFourtakasFull, "fourtakas_full", "Fourtakas et al. 2019, fluid-fluid pairs everywhere (DensityDT=3)"},
    {kDiffusionNone, "none", "no density diffusion"},
};

constexpr Choice<BoundaryModel> kBoundaryModels[] = {
    {kBoundaryDbc, "dbc", "dynamic boundary particles, density by continuity (Crespo et al. 2007)"},
    {kBoundaryMdbc, "mdbc", "modified DBC, density from a ghost node in the fluid (English et al. 2022); CPU"},
};

constexpr Choice<MdbcExtrapolation> kMdbcExtrapolations[] = {
    {kMdbcPressureClone, "pressure_clone", "the node's density, then rho0 g.n along the normal (DualSPHysics 5.4)"},
    {kMdbcGradient, "gradient", "along the interpolated density gradient (English et al. 2022; DualSPHysics 5.0)"},
    {kMdbcShepard, "shepard", "the node's Shepard density as it is"},
};

constexpr Choice<Integrator> kIntegrators[] = {
    {Integrator::Verlet, "verlet", "Verlet with an Euler step every physics.verlet_steps (DualSPHysics' Verlet)"},
    {Integrator::Symplectic, "symplectic",
     "symplectic position Verlet, predictor and corrector: two interactions a step (DualSPHysics' Symplectic)"},
};

constexpr Choice<Lattice> kLattices[] = {
    {Lattice::Box, "box", "one lattice from the box's lower corner, every face moved to its nearest cell face (GenCase)"},
    {Lattice::Blocks, "blocks", "each fluid and solid block on its own lattice, the walls on the box's"},
};

constexpr Choice<ProbeKind> kProbeKinds[] = {
    {kProbeHeight, "height", "the water depth under (x, y)"},
    {kProbePressure, "pressure", "the fluid's pressure at the point"},
};

constexpr Choice<OutputFormat> kFormats[] = {
    {OutputFormat::Vtk, "vtk", "VTK XML PolyData: .vtp per snapshot, .pvtp on several ranks, a .pvd series"},
    {OutputFormat::Hdf5, "hdf5", "one parallel HDF5 file per snapshot with an XDMF .xmf, and a .xmf series"},
    {OutputFormat::None, "none", "no snapshots"},
};

constexpr Choice<GpuGather> kGathers[] = {
    {GpuGather::Tiled, "tiled", "shared-memory tiles of the stencil's layers, 2 cells a thread"},
    {GpuGather::Tiled1, "tiled1", "shared-memory tiles, 1 cell a thread"},
    {GpuGather::Tiled4, "tiled4", "shared-memory tiles, 4 cells a thread"},
    {GpuGather::Direct, "direct", "one thread a cell, neighbours from global memory"},
};

constexpr Choice<ExactKernel> kExactKernels[] = {
    {ExactKernel::Queued, "queued", "warp queues: a round opens one entry a lane (measured on the card)"},
    {ExactKernel::Flat, "flat", "flattened warp queues: a round tests one cell a lane (EXPERIMENTAL: exact, measured slower than queued)"},
};

constexpr Choice<ListWalk> kListWalks[] = {
    {ListWalk::Prefetch, "prefetch", "one loop for fluid and boundary particles, the neighbour's kind from its entry, the pair terms' options compiled in, every listed neighbour through the pair terms, the next one's state loaded ahead"},
    {ListWalk::Fused, "fused", "the prefetch walk with the neighbours beyond the support passed over before the pair terms (measured 1.7x slower on an H200: each skip is two dependent loads)"},
    {ListWalk::Plain, "plain", "the shared cell update over the list (an id read a neighbour)"},
};

constexpr Choice<ListBuild> kListBuilds[] = {
    {ListBuild::Warp, "warp", "a warp's 32 cells share one search: each entry and particle near their box read once and shuffled round"},
    {ListBuild::Thread, "thread", "each cell searches its own window (forEachListCandidate, as the CPU does)"},
};

constexpr ChoiceTable<PhysicsModel> kModelTable{kModels};
constexpr ChoiceTable<KernelKind> kKernelTable{kKernels};
constexpr ChoiceTable<ViscosityModel> kViscosityTable{kViscosities};
constexpr ChoiceTable<DiffusionTerm> kDiffusionTable{kDiffusionTerms};
constexpr ChoiceTable<ProbeKind> kProbeTable{kProbeKinds};
constexpr ChoiceTable<BoundaryModel> kBoundaryTable{kBoundaryModels};
constexpr ChoiceTable<MdbcExtrapolation> kMdbcTable{kMdbcExtrapolations};
constexpr ChoiceTable<Integrator> kIntegratorTable{kIntegrators};
constexpr ChoiceTable<Lattice> kLatticeTable{kLattices};
constexpr ChoiceTable<OutputFormat> kFormatTable{kFormats};
constexpr ChoiceTable<GpuGather> kGatherTable{kGathers};
constexpr ChoiceTable<ExactKernel> kExactKernelTable{kExactKernels};
constexpr ChoiceTable<ListWalk> kListWalkTable{kListWalks};
constexpr ChoiceTable<ListBuild> kListBuildTable{kListBuilds};

}  // namespace

const ChoiceTable<PhysicsModel>& choicesOf(PhysicsModel) { return kModelTable; }
const ChoiceTable<KernelKind>& choicesOf(KernelKind) { return kKernelTable; }
const ChoiceTable<ViscosityModel>& choicesOf(ViscosityModel) { return kViscosityTable; }
const ChoiceTable<DiffusionTerm>& choicesOf(DiffusionTerm) { return kDiffusionTable; }
const ChoiceTable<ProbeKind>& choicesOf(ProbeKind) { return kProbeTable; }
const ChoiceTable<BoundaryModel>& choicesOf(BoundaryModel) { return kBoundaryTable; }
const ChoiceTable<MdbcExtrapolation>& choicesOf(MdbcExtrapolation) { return kMdbcTable; }
const ChoiceTable<Integrator>& choicesOf(Integrator) { return kIntegratorTable; }
const ChoiceTable<Lattice>& choicesOf(Lattice) { return kLatticeTable; }
const ChoiceTable<OutputFormat>& choicesOf(OutputFormat) { return kFormatTable; }
const ChoiceTable<GpuGather>& choicesOf(GpuGather) { return kGatherTable; }
const ChoiceTable<ExactKernel>& choicesOf(ExactKernel) { return kExactKernelTable; }
const ChoiceTable<ListWalk>& choicesOf(ListWalk) { return kListWalkTable; }
const ChoiceTable<ListBuild>& choicesOf(ListBuild) { return kListBuildTable; }

}  // namespace ngrid
