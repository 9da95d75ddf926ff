// The scene's named choices (README "Scene keys"): each an enum with one table of rows {value,
// "name", description} (kernels/choice_table.hpp). The scene reader parses a key's word through its
// table, once; everything after compares enums, and summary.json and provenance print the table's
// name. Adding a value is a row in src/scene_choices.cpp (and the code that runs it).
//
// The physics enums are the kernels' own (kernels/sph_params.hpp, kernels/probe_math.hpp), so the
// scene's value goes to the backends as it is; output.format's is the writers' (io/output_format.hpp).
#pragma once
#include "io/output_format.hpp"
#include "kernels/choice_table.hpp"
#include "kernels/probe_math.hpp"
#include "kernels/sph_params.hpp"

namespace ngrid {

// physics.integrator: WCSPH's time integration, a step policy each (src/step_policy.hpp): Verlet
// with an Euler step every physics.verlet_steps, or the symplectic position Verlet scheme
// (kernels/symplectic_math.hpp), both as DualSPHysics has them.
enum class Integrator { Verlet, Symplectic };
// boundary.lattice: where the particles of the fluid, the walls and the solids sit. Box (the default
// since 2026-12-25): one lattice of cells of a spacing from the box's lower corner for all of them,
// every face (the box's upper faces, the blocks', the solids') moved to the nearest cell face, so
// that fluid lies one spacing from every wall layer, as DualSPHysics' GenCase lays a case. Blocks
// (the layout before): each fluid and solid block on a lattice of its own, from half a spacing inside
// its lower faces, the walls on the box's; where a length is no multiple of the spacing, fluid
// starts 0.5 to 1.5 spacings from a wall's first layer, and on SPHERIC 2 at dp 0.01 fluid passed the
// x+ wall's plane (validation/README.md).
enum class Lattice { Blocks, Box };
// gpu.gather: the shape of the CUDA backend's gathers (its GpuTuning::gather takes the name).
enum class GpuGather { Tiled, Tiled1, Tiled4, Direct };
// gpu.exact_kernel: the exact grid's CUDA interaction for gpu.gather = "tiled" (its GpuTuning::exactKernel
// takes the name): the warp queues, or the flattened warp queues (EXPERIMENTAL: never run on a card).
enum class ExactKernel { Queued, Flat };
// gpu.list_walk: the CUDA walk of the exact grid's pair list (its GpuTuning::listWalk takes the name).
enum class ListWalk { Fused, Prefetch, Plain };
// gpu.list_build: the CUDA search of the pair list's candidates (its GpuTuning::listBuild takes the name).
enum class ListBuild { Warp, Thread };

const ChoiceTable<PhysicsModel>& choicesOf(PhysicsModel);      // physics.model
const ChoiceTable<KernelKind>& choicesOf(KernelKind);          // physics.kernel
const ChoiceTable<ViscosityModel>& choicesOf(ViscosityModel);  // physics.viscosity_model
const ChoiceTable<DiffusionTerm>& choicesOf(DiffusionTerm);    // physics.density_diffusion_term
const ChoiceTable<BoundaryModel>& choicesOf(BoundaryModel);    // boundary.model
const ChoiceTable<MdbcExtrapolation>& choicesOf(MdbcExtrapolation);  // boundary.mdbc_extrapolation
const ChoiceTable<Integrator>& choicesOf(Integrator);          // physics.integrator
const ChoiceTable<Lattice>& choicesOf(Lattice);                // boundary.lattice
const ChoiceTable<ProbeKind>& choicesOf(ProbeKind);            // [[probe]] kind
const ChoiceTable<OutputFormat>& choicesOf(OutputFormat);      // output.format
const ChoiceTable<GpuGather>& choicesOf(GpuGather);            // gpu.gather
const ChoiceTable<ExactKernel>& choicesOf(ExactKernel);        // gpu.exact_kernel
const ChoiceTable<ListWalk>& choicesOf(ListWalk);              // gpu.list_walk
const ChoiceTable<ListBuild>& choicesOf(ListBuild);            // gpu.list_build

}  // namespace ngrid
