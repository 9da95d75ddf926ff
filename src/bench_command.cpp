// ngrid bench: the paper's Table 1 (maintenance and simulation ms per step, neighbourhood grid
// against the uniform-grid comparator) and Table 2 (memory, recall, position error against the
// comparator beside the comparator's own noise floor). JSON plus a Markdown table.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "commands.hpp"
#include "io/atomic_file.hpp"
#include "mpi/collective.hpp"
#include "simulation.hpp"
#include "summary.hpp"

namespace ngrid {
namespace {

// A dam-break block of about n particles (exactly n for powers of two), released in a box twice as long.
Scene benchScene(long n, const std::vector<std::string>& sets) {
  const int e = int(std::round(std::log2(double(n))));
  long cx, cy, cz;
  if ((1L << e) == n) {
    const int ex = (e + 2) / 3, ey = (e - ex + 1) / 2, ez = e - ex - ey;
    cx = 1L << ex;
    cy = 1L << ey;
    cz = 1L << ez;
  } else {
    cx = cy = cz = std::max(1L, long(std::ceil(std::cbrt(double(n)))));
  }
  const double s = 0.01;
  std::ostringstream t;
  t.precision(10);
  t << "name = \"bench_" << n << "\"\n"
    << "[box]\nmin = [0.0, 0.0, 0.0]\nmax = [" << 2.0 * cx * s << ", " << cy * s << ", " << 1.5 * cz * s << "]\n"
    << "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [" << cx * s << ", " << cy * s << ", " << cz * s << "]\n"
    << "[physics]\nmodel = \"mueller\"\nspacing = " << s << "\n"
    << "[run]\noutput_interval = 0.0\n";
  return parseScene(t.str(), "<bench " + std::to_string(n) + ">", sets);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct Timing {
  double maintain, simulate, total;
  std::size_t bytesPerParticle;
  std::string device;
  long particles;
  GridDims dims;
  std::size_t stencilCells;
  double dt = 0;       // s: the mean step of the timed steps (WCSPH's varies)
  double recall = 1;   // sampled recall after the timed steps (ngrid)
  std::size_t cells = 0;
};

Timing timeMethod(const Scene& sc, const std::string& method, const BenchArgs& a) {
  SimulationOptions opt;
  opt.backend = a.backend;
  opt.neighbors = method;
  Scene s = sc;
  s.relayoutCheckEvery = 0;  // the timed steps measure the step itself
  Simulation sim(s, opt);
  for (int i = 0; i < a.warmup; ++i) sim.advance();
  sim.solver().takeTimes();
  std::vector<double> m, d, f, tot;
  for (int i = 0; i < a.steps; ++i) {
    sim.advance();
    const StageTimes t = sim.solver().takeTimes();
    m.push_back(t.ms[kMaintain] + t.ms[kSearch]);
    d.push_back(t.ms[kDensity]);
    f.push_back(t.ms[kForces]);
    tot.push_back(t.ms[kMaintain] + t.ms[kSearch] + t.ms[kDensity] + t.ms[kForces]);
  }
  std::vector<double> simv(a.steps);
  for (int i = 0; i < a.steps; ++i) simv[i] = d[i] + f[i];
  Timing t{median(m), median(simv), median(tot), sim.bytesPerParticle(), sim.solver().device(), long(sim.particles()),
           sim.dims(), sim.stencil().size()};
  t.dt = sim.step() > 0 ? sim.time() / double(sim.step()) : 0.0;
  t.recall = sim.searchTraits().measuresRecall ? sim.recall().recall : 1.0;
  t.cells = sim.isNgrid() ? sim.dims().cells() : std::size_t(sim.particles());
  return t;
}

std::unordered_map<std::uint32_t, Vec4> positionsById(const HostState& s) {
  std::unordered_map<std::uint32_t, Vec4> m;
  m.reserve(s.nReal);
  for (std::size_t c = 0; c < s.size(); ++c)
    if (isActive(s.id[c], s.nReal)) m[idOf(s.id[c])] = s.posp[c];
  return m;
}

struct ErrorStats {
  double mean, variance, max;
};

ErrorStats positionError(const HostState& a, const HostState& b, double spacing) {
  auto pa = positionsById(a);
  double sum = 0, sum2 = 0, mx = 0;
  long n = 0;
  for (std::size_t c = 0; c < b.size(); ++c) {
    if (!isActive(b.id[c], b.nReal)) continue;
    const Vec4 p = b.posp[c], q = pa.at(idOf(b.id[c]));
    const double dx = double(p.x) - q.x, dy = double(p.y) - q.y, dz = double(p.z) - q.z;
    const double e = std::sqrt(dx * dx + dy * dy + dz * dz) / spacing;
    sum += e;
    sum2 += e * e;
    mx = std::max(mx, e);
    ++n;
  }
  const double mean = sum / double(n);
  return {mean, std::max(0.0, sum2 / double(n) - mean * mean), mx};
}

HostState runFor(const Scene& sc, const std::string& method, const BenchArgs& a, long steps, long long nudge,
                 double* recallMin, std::size_t* bpp, std::vector<RelayoutRecord>* relayouts) {
  SimulationOptions opt;
  opt.backend = a.backend;
  opt.neighbors = method;
  opt.nudgeId = nudge;
  Simulation sim(sc, opt);
  const long every = std::max(1L, steps / 10);
  double rmin = 1.0;
  for (long i = 0; i < steps; ++i) {
    sim.advance();
    if (recallMin && (sim.step() % every == 0 || sim.step() == steps)) rmin = std::min(rmin, sim.recall().recall);
  }
  if (recallMin) *recallMin = rmin;
  if (bpp) *bpp = sim.bytesPerParticle();
  if (relayouts) *relayouts = sim.relayouts();
  return sim.fetch();
}

std::string human(double bytes) {
  char b[32];
  if (bytes >= 1e9) std::snprintf(b, sizeof b, "%.2f GB", bytes / 1e9);
  else if (bytes >= 1e6) std::snprintf(b, sizeof b, "%.2f MB", bytes / 1e6);
  else std::snprintf(b, sizeof b, "%.1f kB", bytes / 1e3);
  return b;
}

// Table 1: milliseconds per step of both methods at each size, into `md` and the returned rows.
nlohmann::json tableOne(const BenchArgs& a, const std::vector<long>& sizes, std::ostringstream& md, std::string& device) {
  const bool wcsph = benchScene(8, a.sets).model == kModelWcsph;
  md << "### Table 1: milliseconds per step (median of " << a.steps << " steps after " << a.warmup
     << " warm-up steps)\n\n"
     << "| particles | uniform maintenance | uniform simulation | ngrid maintenance | ngrid simulation | ngrid step | "
        "speedup (step) | grid | stencil cells |"
     << (wcsph ? " recall | dt (s) | ngrid wall time per simulated s |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
               : "\n|---|---|---|---|---|---|---|---|---|\n");
  nlohmann::json rows = nlohmann::json::array();
  for (long n : sizes) {
    const Scene sc = benchScene(n, a.sets);
    const Timing u = timeMethod(sc, "uniform", a);
    const Timing g = timeMethod(sc, a.search, a);
    device = g.device;
    nlohmann::json row = {{"particles", g.particles},
                          {"model", nameOf(sc.model)},
                          {"search", a.search},
                          {"uniform", {{"maintenance_ms", u.maintain}, {"simulation_ms", u.simulate}, {"step_ms", u.total}, {"bytes_per_particle", u.bytesPerParticle}}},
                          {"ngrid", {{"maintenance_ms", g.maintain}, {"simulation_ms", g.simulate}, {"step_ms", g.total}, {"bytes_per_particle", g.bytesPerParticle},
                                     {"grid", {g.dims.nx, g.dims.ny, g.dims.nz}}, {"cells", g.cells}, {"stencil_cells", g.stencilCells},
                                     {"recall", g.recall}}},
                          {"speedup", u.total / g.total}};
    if (sc.model == kModelWcsph) {
      // The variable step: per simulated second is the figure that counts.
      row["ngrid"]["dt_s"] = g.dt;
      row["uniform"]["dt_s"] = u.dt;
      row["ngrid"]["ms_per_simulated_s"] = g.total / g.dt;
      row["uniform"]["ms_per_simulated_s"] = u.total / u.dt;
    }
    rows.push_back(row);
    md << "| " << g.particles << " | " << u.maintain << " | " << u.simulate << " | " << g.maintain << " | " << g.simulate
       << " | " << g.total << " | " << u.total / g.total << " | " << dimsString(g.dims) << " | " << g.stencilCells << " |";
    if (sc.model == kModelWcsph) md << " " << g.recall << " | " << g.dt << " | " << g.total / g.dt / 1000.0 << " s |";
    md << "\n";
    std::fprintf(stderr, "[bench] table 1: %ld particles done\n", g.particles);
  }
  md << "\n";
  return rows;
}

// Table 2: memory, recall and the position error against the comparator beside its noise floor.
nlohmann::json tableTwo(const BenchArgs& a, const std::vector<long>& sizes, std::ostringstream& md) {
  md << "### Table 2: memory, recall and position error after " << a.accuracyTime
     << " s simulated (error in particle spacings; noise floor: comparator against itself after a 1-ulp nudge of one particle)\n\n"
     << "| particles | uniform memory | ngrid memory | ngrid B/particle | recall (min) | mean error | variance | max error | "
        "noise-floor mean | noise-floor variance |\n|---|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json rows = nlohmann::json::array();
  for (long n : sizes) {
    const Scene sc = benchScene(n, a.sets);
    const DerivedPhysics ph = derivePhysics(sc);
    const long steps = std::max(1L, long(std::llround(a.accuracyTime / ph.dt)));
    double recallMin = 1;
    std::size_t bppG = 0, bppU = 0;
    std::vector<RelayoutRecord> rel;
    const HostState g = runFor(sc, a.search, a, steps, -1, &recallMin, &bppG, &rel);
    const HostState u = runFor(sc, "uniform", a, steps, -1, nullptr, &bppU, nullptr);
    const HostState un = runFor(sc, "uniform", a, steps, (long long)(g.nReal / 2), nullptr, nullptr, nullptr);
    const ErrorStats e = positionError(u, g, sc.spacing);
    const ErrorStats f = positionError(u, un, sc.spacing);
    rows.push_back({{"particles", g.nReal}, {"steps", steps}, {"simulated_time_s", double(steps) * ph.dt},
                    {"uniform_bytes", double(bppU) * g.nReal}, {"ngrid_bytes", double(bppG) * g.nReal},
                    {"ngrid_bytes_per_particle", bppG}, {"uniform_bytes_per_particle", bppU},
                    {"recall_min", recallMin}, {"relayouts", rel.size()},
                    {"error", {{"mean", e.mean}, {"variance", e.variance}, {"max", e.max}}},
                    {"noise_floor", {{"mean", f.mean}, {"variance", f.variance}, {"max", f.max}}}});
    md << "| " << g.nReal << " | " << human(double(bppU) * g.nReal) << " | " << human(double(bppG) * g.nReal) << " | "
       << bppG << " | " << recallMin << " | " << e.mean << " | " << e.variance << " | " << e.max << " | " << f.mean
       << " | " << f.variance << " |\n";
    std::fprintf(stderr, "[bench] table 2: %u particles done\n", g.nReal);
  }
  return rows;
}

}  // namespace

int benchCommand(const BenchArgs& a, const Comm& comm, const std::string& commandLine) {
  if (comm.size > 1)
    throw CollectiveError("ngrid bench runs on one rank, got " + std::to_string(comm.size) +
                          "; for halo traffic and step times on several ranks run jobs/scaling_study.sh (bench/mpi/README.md)");
  if (a.threads > 0) omp_set_num_threads(a.threads);
  if (a.steps < 1) throw std::runtime_error("--steps must be >= 1, got " + std::to_string(a.steps));
  std::vector<long> sizes = a.sizes, acc = a.accuracySizes;
  if (sizes.empty()) sizes = {1024, 4096, 16384, 65536, 262144, 1048576};
  if (acc.empty()) acc = {1024, 4096, 16384, 65536, 262144};
  for (long n : sizes)
    if (n < 8) throw std::runtime_error("--sizes: each size must be >= 8, got " + std::to_string(n));

  nlohmann::json out = {{"provenance", provenanceJson(commandLine)}, {"threads", omp_get_max_threads()}};
  std::ostringstream md;
  md.precision(4);
  std::string device;
  if (!a.skipTiming) out["table1"] = tableOne(a, sizes, md, device);
  if (!a.skipAccuracy) out["table2"] = tableTwo(a, acc, md);
  out["device"] = device;
  const std::string text = "Device: " + device + "\n\n" + md.str();
  std::printf("%s", text.c_str());
  writeJsonFile(a.json, out);
  if (!a.markdown.empty()) {
    io::AtomicFile f(a.markdown);
    f.write(text);
    f.commit();
  }
  return 0;
}

}  // namespace ngrid
