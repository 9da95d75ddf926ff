#include "summary.hpp"

#include "kernels/cpu_exact.hpp"

#include "io/build_info.hpp"
#include "io/atomic_file.hpp"
#include "mpi/collective.hpp"
#include "ngrid_solver.hpp"

namespace ngrid {

nlohmann::json provenanceJson(const std::string& commandLine) {
  const BuildInfo& b = buildInfo();
  return {{"version", b.version},     {"commit", b.commit},       {"build_type", b.buildType},
          {"cxx_flags", b.cxxFlags},  {"cuda_flags", b.cudaFlags}, {"cuda", b.cuda},
          {"nccl", b.nccl},           {"parallel_hdf5", b.hdf5},  {"reproducible_gpu", b.reproducible},
          {"command_line", commandLine}};
}

namespace {
// Diagnostics::escapedBy by name: the faces as the scene names them, then "solids".
nlohmann::json escapedByWallJson(const Diagnostics& d) {
  nlohmann::json o = nlohmann::json::object();
  for (int w = 0; w < kEscapedWalls; ++w) o[escapedWallName(w)] = d.escapedBy[std::size_t(w)];
  return o;
}
}  // namespace

nlohmann::json seriesJson(const std::vector<SeriesPoint>& series) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : series) {
    const Diagnostics& d = p.diag;
    nlohmann::json e = {{"step", p.step},
                        {"time", p.time},
                        {"mass", d.mass},
                        {"momentum", d.momentum},
                        {"kinetic_energy", d.kinetic},
                        {"potential_energy", d.potential},
                        {"total_energy", d.total()},
                        {"density_min", d.densityMin},
                        {"density_max", d.densityMax},
                        {"density_mean", d.densityMean},
                        {"density_std", d.densityStd},
                        {"max_position", d.maxPosition},
                        {"escaped_fluid_particles", d.escaped},
                        {"escaped_by_wall", escapedByWallJson(d)},
                        {"escape_depth_m", d.escapeDepth},
                        {"excluded_particles", d.excluded}};
    if (p.recall >= 0) e["recall"] = p.recall;
    a.push_back(e);
  }
  return a;
}

nlohmann::json physicsJson(Simulation& sim) {
  const DerivedPhysics& ph = sim.physics();
  const Scene& sc = sim.scene();
  if (!ph.wcsph)
    return {{"model", nameOf(sc.model)},    {"spacing", sc.spacing}, {"gravity", sc.gravity}, {"h", ph.h},   {"sound_speed", ph.c0}, {"stiffness", ph.stiffness},
            {"viscosity", ph.viscosity}, {"mass", ph.mass}, {"dt", ph.dt}, {"dt_max", ph.dtMax},
            {"fluid_height", ph.fluidHeight}};
  const SphParams& p = sim.params();
  return {{"model", nameOf(sc.model)},
          {"spacing", sc.spacing},
          {"gravity", sc.gravity},
          {"kernel", nameOf(sc.kernel)},
          {"coefh", sc.coefh},
          {"h", ph.kh},
          {"support", ph.h},
          {"sound_speed", ph.c0},
          {"coefsound", sc.coefsound},
          {"tait_b", double(p.taitB)},
          {"gamma", 7},
          {"rest_density", sc.restDensity},
          {"mass", ph.mass},
          {"viscosity_model", nameOf(sc.viscosityModel)},
          {"alpha", sc.alpha},
          {"kinematic_viscosity", sc.kinematicViscosity},
          {"density_diffusion_term", nameOf(DiffusionTerm(p.diffusionTerm))},
          {"density_diffusion", sc.densityDiffusion},
          {"density_out",
           p.rhoOutMax > 0 ? nlohmann::json::array({double(p.rhoOutMin), double(p.rhoOutMax)}) : nlohmann::json(nullptr)},
          {"integrator", nameOf(sc.integrator)},
          {"verlet_steps", sc.integrator == Integrator::Verlet ? nlohmann::json(sc.verletSteps) : nlohmann::json(nullptr)},
          {"cfl", sc.cfl},
          {"dt", sc.dt > 0 ? nlohmann::json(sc.dt) : nlohmann::json("variable")},
          {"dt_min", ph.dtMin},
          {"boundary_layers", ph.boundaryLayers},
          {"boundary_model", nameOf(sc.boundaryModel)},
          {"mdbc_extrapolation",
           sc.boundaryModel == kBoundaryMdbc ? nlohmann::json(nameOf(sc.mdbcExtrapolation)) : nlohmann::json(nullptr)},
          {"mdbc_no_penetration", sc.boundaryModel == kBoundaryMdbc ? nlohmann::json(sc.mdbcNoPenetration) : nlohmann::json(nullptr)},
          {"boundary_faces", sc.boundaryFaces},
          {"solids", sc.solids.size()},
          {"fluid_height", ph.fluidHeight}};
}

nlohmann::json timeStepJson(Simulation& sim) {
  const TimeStepStats& t = sim.timeSteps();
  if (!sim.wcsph()) return {{"mode", "fixed"}, {"dt", sim.physics().dt}};
  return {{"mode", sim.scene().dt > 0 ? "fixed" : "variable (CFL)"},
          {"last", t.last},
          {"min", t.min},
          {"max", t.max},
          {"steps_at_dt_min", t.atFloor},
          {"euler_steps", t.eulerSteps},
          {"mean", sim.step() > 0 ? sim.time() / double(sim.step()) : 0.0}};
}

nlohmann::json simulationJson(Simulation& sim) {
  const DerivedPhysics& ph = sim.physics();
  const Scene& sc = sim.scene();
  nlohmann::json relayouts = nlohmann::json::array();
  for (const auto& r : sim.relayouts())
    relayouts.push_back({{"step", r.step},
                         {"reason", r.reason},
                         {"from", {r.from.nx, r.from.ny, r.from.nz}},
                         {"to", {r.to.nx, r.to.ny, r.to.nz}},
                         {"recall_before", r.recallBefore},
                         {"recall_after", r.recallAfter},
                         {"method", r.method},
                         {"accepted", r.accepted},
                         {"on_device", r.onDevice},
                         {"host_seconds", {{"fetch", r.fetchSeconds}, {"place", r.placeSeconds}, {"load", r.loadSeconds}}}});
  const GridDims g = sim.dims();
  nlohmann::json j = {
      {"scene_name", sc.name},
      {"scene_toml", sc.sourceText},
      {"neighbors", sim.neighbors()},
      {"device", sim.solver().device()},
      {"particles", sim.particles()},
      {"fluid_particles", sim.params().nFluid},
      {"boundary_particles", sim.particles() - sim.params().nFluid},
      {"bytes_per_particle", sim.bytesPerParticle()},
      {"physics", physicsJson(sim)},
      {"neighbour_passes_per_step", ph.wcsph && sc.integrator == Integrator::Verlet ? 1 : 2},
      {"relayouts", relayouts}};
  if (sim.isNgrid()) {
    j["grid"] = {{"dims", {g.nx, g.ny, g.nz}},
                 {"cells", g.cells()},
                 {"fillers", g.cells() - sim.particles() - sim.voidCells()},
                 {"placement_rounds", sim.placementRounds()},
                 {"placement_recall", sim.placementRecall()},
                 {"placement_method", sim.placementMethod()},
                 {"void_cells", sim.voidCellsOn() ? nlohmann::json(sim.voidCells()) : nlohmann::json("off")}};
    j["stencil"] = {{"rx", sc.stencil.rx},
                    {"ry", sc.stencil.ry},
                    {"rz", sc.stencil.rz},
                    {"ellipsoid", sc.stencil.ellipsoid},
                    {"derived_from_support", sc.stencil.derived},
                    {"cells_visited", sim.stencil().size()}};
  }
  return j;
}

nlohmann::json searchJson(Simulation& sim) {
  nlohmann::json j = {{"kind", sim.neighbors()}, {"exact", sim.searchTraits().exact}};
  if (sim.search() != NeighbourSearch::Grid) return j;
  const HostState g = sim.fetch();  // collective; the global state on rank 0
  if (sim.ngridSolver()) j["halo_deepenings"] = sim.ngridSolver()->haloDeepenings();
  if (sim.ngridSolver() && sim.ngridSolver()->pairListOn()) {
    const PairListCounters l = sim.ngridSolver()->pairListCounters();
    const double cand = sumOverRanks(sim.comm(), double(l.candidates));
    const double bytes = sumOverRanks(sim.comm(), double(l.bytes));
    const double relocations = sumOverRanks(sim.comm(), double(l.relocations));  // one-pass builds that moved groups
    const double skin = sim.gridSearch().listSkin, support = sim.params().h, n = double(sim.particles());
    j["pair_list"] = {{"skin", skin},
                      {"reach_m", support * (1.0 + skin)},
                      {"builds", l.builds},
                      {"builds_relocated", relocations},
                      {"interactions", l.interactions},
                      {"interactions_per_build", l.builds ? double(l.interactions) / double(l.builds) : 0.0},
                      {"candidates_per_particle", cand / n},
                      {"bytes_per_particle", bytes / n},
                      {"largest_displacement_m", l.largestDisplacement},
                      {"allowed_displacement_m", 0.5 * skin * support},
                      {"note", "the exact grid's buffered pair list (grid.list_skin): built after a sort with every "
                               "candidate closer than the support times (1 + skin), rebuilt before any particle has "
                               "moved half the skin since; candidates at the last build"}};
    const double innerSkin = sim.gridSearch().listInnerSkin;
    if (innerSkin > 0) {
      const double inner = sumOverRanks(sim.comm(), double(l.innerCandidates));
      j["pair_list"]["inner"] = {
          {"skin", innerSkin},
          {"reach_m", support * (1.0 + innerSkin)},
          {"prunes", l.prunes},
          {"interactions_per_prune", double(l.interactions) / double(l.builds + l.prunes ? l.builds + l.prunes : 1)},
          {"candidates_per_particle", inner / n},
          {"note", "the inner list walked instead (grid.list_inner_skin): the list's candidates closer than the "
                   "support times (1 + inner skin), pruned from it at every build and whenever a particle has "
                   "moved half the inner skin since (prunes: those between builds); candidates at the last prune"}};
    } else {
      j["pair_list"]["inner"] = {{"skin", 0.0}, {"note", "no inner list: the list itself walked (grid.list_inner_skin)"}};
    }
  }
  if (!sim.comm().root()) return j;
  // What the search costs on the final state, counted on the host (the same build as the step's).
  cpu::ExactSearch x;
  x.spec = sim.gridSearch().exact;
  cpu::buildExactSearch(g.cview(), g.dims, sim.params(), x);
  // One pass: the kernel's warps (8 x 4 cells) on this state; their lanes test exactly each particle's
  // own candidates and keep its pairs (tests/test_exact_grid.cpp), so the per-particle figures are theirs.
  const cpu::WarpCounts w = cpu::exactWarpCounts(g.cview(), g.dims, x, 0, g.dims.nz, sim.params());
  const cpu::SearchCounts c{w.laneCells, w.lanePairs};
  const double n = double(sim.particles());
  j["brick_cells"] = x.spec.bx;
  j["bin_size_m"] = 1.0 / double(x.spec.invBin);
  j["brick_extent_m"] = {x.spec.maxExtent[0], x.spec.maxExtent[1], x.spec.maxExtent[2]};
  j["bricks"] = x.bricks;
  j["split_bricks"] = x.splitBricks;
  j["entries"] = x.entries.size();
  j["candidates_per_particle"] = double(c.candidates) / n;
  j["pairs_per_particle"] = double(c.pairs) / n;
  j["candidates_per_pair"] = c.pairs ? double(c.candidates) / double(c.pairs) : 0.0;
  j["note"] = "counted on the final state: the cells the search visits per real particle, and the pairs within the support";
  if (w.warps > 0) {
    const double nw = double(w.warps), nl = double(w.lanes);
    j["warps"] = {{"warps", w.warps},
                  {"real_lanes_per_warp", nl / nw},
                  {"entries_scanned_per_warp", double(w.scanned) / nw},
                  {"entries_near_warp_box", double(w.nearWarp) / nw},
                  {"entries_near_usable", double(w.nearUsable) / nw},
                  {"warps_without_fluid", w.boundaryWarps},
                  {"entries_scanned_without_fluid", w.boundaryWarps ? double(w.boundaryScanned) / double(w.boundaryWarps) : 0.0},
                  {"entries_near_without_fluid", w.boundaryWarps ? double(w.boundaryNear) / double(w.boundaryWarps) : 0.0},
                  {"lane_entries", double(w.laneEntries) / nl},
                  {"lane_cells", double(w.laneCells) / nl},
                  {"lane_pairs", double(w.lanePairs) / nl},
                  {"warp_max_lane_entries", double(w.maxEntries) / nw},
                  {"warp_max_lane_cells", double(w.maxCells) / nw},
                  {"warp_max_lane_pairs", double(w.maxPairs) / nw},
                  {"note", "the CUDA kernel's warps of 8 x 4 cells: per warp with a real particle, the entries its "
                           "bins hold and those within reach of its box; per real lane (mean), and the warp's "
                           "largest lane (mean over warps), the entries within reach of its particle, the cells "
                           "it tests and the pairs it keeps; of the entries near the box, those some lane can use "
                           "(near the box of its fluid lanes, or holding fluid); the warps without a fluid lane, "
                           "and the entries they scan and find near their box"}};
  }
  return j;
}

nlohmann::json stageTimesJson(const StageTimes& t, double outputMs, bool wcsph) {
  const double n = t.steps > 0 ? double(t.steps) : 1.0;
  const double total = (t.ms[kMaintain] + t.ms[kSearch] + t.ms[kDensity] + t.ms[kForces] + outputMs) / n;
  if (wcsph)
    return {{"maintenance", t.ms[kMaintain] / n},
            {"search", t.ms[kSearch] / n},
            {"search_note", "the exact grid's per-step build of its bricks' boxes and bins (0 for the stencil; the "
                            "comparator's sort by cell is in maintenance)"},
            {"interaction", t.ms[kDensity] / n},
            {"integration", t.ms[kForces] / n},
            {"interaction_note", "the step's neighbour passes (one with the Verlet integrator, two with the "
                                 "symplectic): density rate, pressure and viscous forces (and the halo exchange "
                                 "before each on several ranks)"},
            {"output", outputMs / n},
            {"total", total}};
  return {{"maintenance", t.ms[kMaintain] / n},
          {"search", t.ms[kSearch] / n},
          {"density", t.ms[kDensity] / n},
          {"forces", t.ms[kForces] / n},
          {"integration", 0.0},
          {"integration_note", "integration and walls are fused into the forces kernel; their time is in forces"},
          {"output", outputMs / n},
          {"total", total}};
}

nlohmann::json distributionJson(Simulation& sim, const SlabCounters& c) {
  const Comm& comm = sim.comm();
  // One rank is one slab with no neighbours: no halo, no transport in use.
  NgridSolver* slabs = comm.size > 1 ? sim.ngridSolver() : nullptr;
  nlohmann::json layers = nlohmann::json::array();
  if (slabs)
    for (int r = 0; r < comm.size; ++r) layers.push_back(sim.decomposition().owned(r));
  else if (sim.isNgrid())
    layers.push_back(sim.dims().nz);
  const std::vector<long long> active = sim.activeParticlesPerRank();
  // Per step and rank, then the mean and the largest over ranks.
  const double steps = c.steps > 0 ? double(c.steps) : 1.0;
  auto spread = [&](double mine) {
    return nlohmann::json{{"mean", sumOverRanks(comm, mine) / comm.size}, {"max", maxOverRanks(comm, mine)}};
  };
  const double haloBytes = slabs ? double(slabs->haloBytesPerStep()) : 0.0;
  const bool wcsph = sim.wcsph();
  const double exchangeMs = (c.haloA.blockedMs + c.haloB.blockedMs) / steps;
  const double hiddenMs = (c.haloA.hiddenMs + c.haloB.hiddenMs) / steps;
  const double zsortBytes = c.zsort.bytesSent / steps;
  const double zsortMs = c.zsort.ms / steps;
  const double rounds = double(c.zsort.rounds), sorts = double(c.zsort.sorts);
  // Slabs weighted by work: the cuts' mode, the measured work of each rank, every placement of the cuts.
  const std::vector<double> work = sim.measuredWorkPerRank();
  nlohmann::json workPerStep = nlohmann::json::array();
  for (double w : work) workPerStep.push_back(w / steps);
  nlohmann::json placements = nlohmann::json::array();
  for (const RebalanceRecord& b : sim.rebalances())
    placements.push_back({{"step", b.step},
                          {"reason", b.reason},
                          {"weights", b.measured ? "measured" : slabBalanceName(sim.balance())},
                          {"measured_imbalance_before", b.imbalanceMeasured > 0 ? nlohmann::json(b.imbalanceMeasured)
                                                                                 : nlohmann::json(nullptr)},
                          {"predicted_imbalance", b.imbalancePredicted},
                          {"layers_per_rank", b.layers}});
  const CellCosts& cc = sim.cellCosts();
  const nlohmann::json balance = {
      {"mode", slabBalanceName(sim.balance())},
      {"note", "where the slab cuts go (--balance): layers (equal layers), particles (equal real particles, fluid "
               "and boundary) or work (the cell costs below at set-up, each layer's measured time after: re-balanced "
               "at every re-layout and when the largest rank's measured work exceeds the mean by more than 10% at a "
               "check); any choice gives the same state bit for bit"},
      {"cell_costs", {{"fluid", cc.fluid}, {"boundary", cc.boundary}, {"void", cc.voidCell}}},
      {"check_every_steps", sim.balanceEvery()},
      {"tolerance", Simulation::kBalanceTolerance},
      {"timing", sim.workTiming()},
      {"work_ms_per_step_per_rank", workPerStep},
      {"work_imbalance", imbalanceOf(work)},
      {"work_note", "work: the time each rank spent computing its layers (gathers and integration, no halo wait, no "
                    "sorts); work_imbalance is the largest over the mean, 1 when even"},
      {"placements", placements}};
  nlohmann::json j = {
      {"ranks", comm.size},
      {"transport", slabs ? slabs->transport() : "none"},
      {"transport_path", slabs ? slabs->transportPath() : "none"},
      {"staging",
       {{"to_host_bytes_per_step", sumOverRanks(comm, c.staging.bytesToHost / steps)},
        {"to_device_bytes_per_step", sumOverRanks(comm, c.staging.bytesToDevice / steps)},
        {"note", "transport_path: how the halo and Z-pass messages travel: host (the CPU state, sent in place), "
                 "staged (the GPU state's message layers copied through page-locked host buffers, nothing else), "
                 "direct (CUDA-aware MPI on device memory) or nccl (device memory); staging: the bytes so copied"}}},
      {"min_layers", sim.minLayers()},
      {"halo_layers", slabs ? sim.decomposition().halo() : 0},
      {"layers_per_rank", layers},
      {"active_particles_per_rank", active},
      {"halo",
       {{"exchanges_per_step", slabs ? (wcsph ? 1 : 2) : 0},
        {"note", wcsph ? "before the interaction: positions, pressures, velocities, densities and ids (36 B a cell); "
                         "rz layers to each neighbour"
                       : "before density: positions (16 B a cell); before forces: positions, pressures, velocities, "
                         "densities (32 B); rz layers to each neighbour"},
        {"bytes_per_step", sumOverRanks(comm, haloBytes)},
        {"bytes_per_step_per_rank", spread(haloBytes)},
        {"exchange_ms_per_step", spread(exchangeMs)},
        {"hidden_ms_per_step", spread(hiddenMs)},
        {"exchange_note", "exchange: time a rank spent posting (staging the sends on the GPU), waiting for and "
                          "delivering halo layers; hidden: time the messages were in flight while the rank computed "
                          "interior layers"}}},
      {"balance", balance},
      {"zsort",
       {{"rounds_max", int(maxOverRanks(comm, double(c.zsort.maxRounds)))},
        {"rounds_mean", sorts > 0 ? rounds / sorts : 0.0},
        {"bytes_per_step", sumOverRanks(comm, zsortBytes)},
        {"ms_per_step", spread(zsortMs)}}}};
  return j;
}

void writeJsonFile(const std::string& path, const nlohmann::json& j) {
  io::AtomicFile f(path);
  f.write(j.dump(2));
  f.write(std::string("\n"));
  f.commit();
}

}  // namespace ngrid
