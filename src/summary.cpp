#include "summary.hpp"

#include "build_info.hpp"
#include "io/atomic_file.hpp"

namespace ngrid {

nlohmann::json provenanceJson(const std::string& commandLine) {
  const BuildInfo& b = buildInfo();
  return {{"version", b.version},     {"commit", b.commit},       {"build_type", b.buildType},
          {"cxx_flags", b.cxxFlags},  {"cuda_flags", b.cudaFlags}, {"cuda", b.cuda},
          {"nccl", b.nccl},           {"parallel_hdf5", b.hdf5},  {"reproducible_gpu", b.reproducible},
          {"command_line", commandLine}};
}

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
                        {"max_position", d.maxPosition}};
    if (p.recall >= 0) e["recall"] = p.recall;
    a.push_back(e);
  }
  return a;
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
                         {"accepted", r.accepted}});
  const GridDims g = sim.dims();
  nlohmann::json j = {
      {"scene_name", sc.name},
      {"scene_toml", sc.sourceText},
      {"neighbors", sim.neighbors()},
      {"device", sim.solver().device()},
      {"particles", sim.particles()},
      {"bytes_per_particle", sim.bytesPerParticle()},
      {"physics",
       {{"h", ph.h}, {"sound_speed", ph.c0}, {"stiffness", ph.stiffness}, {"viscosity", ph.viscosity},
        {"mass", ph.mass}, {"dt", ph.dt}, {"dt_max", ph.dtMax}, {"fluid_height", ph.fluidHeight}}},
      {"relayouts", relayouts}};
  if (sim.isNgrid()) {
    j["grid"] = {{"dims", {g.nx, g.ny, g.nz}},
                 {"cells", g.cells()},
                 {"fillers", g.cells() - sim.particles()},
                 {"placement_rounds", sim.placementRounds()}};
    j["stencil"] = {{"rx", sc.stencil.rx},
                    {"ry", sc.stencil.ry},
                    {"rz", sc.stencil.rz},
                    {"ellipsoid", sc.stencil.ellipsoid},
                    {"cells_visited", sim.stencil().size()}};
  }
  return j;
}

nlohmann::json stageTimesJson(const StageTimes& t, double outputMs) {
  const double n = t.steps > 0 ? double(t.steps) : 1.0;
  const double total = (t.ms[kMaintain] + t.ms[kDensity] + t.ms[kForces] + outputMs) / n;
  return {{"maintenance", t.ms[kMaintain] / n},
          {"density", t.ms[kDensity] / n},
          {"forces", t.ms[kForces] / n},
          {"integration", 0.0},
          {"integration_note", "integration and walls are fused into the forces kernel; their time is in forces"},
          {"output", outputMs / n},
          {"total", total}};
}

void writeJsonFile(const std::string& path, const nlohmann::json& j) {
  io::AtomicFile f(path);
  f.write(j.dump(2));
  f.write(std::string("\n"));
  f.commit();
}

}  // namespace ngrid
