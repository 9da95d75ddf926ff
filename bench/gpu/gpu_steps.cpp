// ngrid_gpu_steps: per-stage GPU timings of the neighbourhood grid (and the comparator) at sizes
// up to the card's memory, without the host-side placement of `ngrid bench`: the dam-break block
// of `ngrid bench` is laid out on its lattice directly in grid order (which is already sorted), loaded,
// and stepped. Usage: ngrid_gpu_steps [--sizes N,N,...] [--steps S] [--warmup W] [--model mueller|wcsph]
//                                     [--gather tiled|tiled1|tiled4|direct] [--staging auto|ring|stream]
//                                     [--sort-rounds R] [--stencil rx,ry,rz] [--uniform] [--ngrid-off]
// (--gather and --sort-rounds: the scene keys gpu.gather and gpu.sort_rounds, GpuTuning; --staging:
// GpuTuning::staging, the tiled WCSPH interaction's.)
//
// --model mueller (the default, as the committed tables): density, then forces and integration.
// --model wcsph: the step as the simulation runs it: maintenance, the interaction (the time step's
// maxima read back to the host: one synchronisation a step), the time step chosen from them as
// Simulation::chooseTimeStep does (CFL 0.2, an Euler step every 40), then the integration. The block
// of N fluid particles stands in the dam-break tank of `ngrid bench` (box 2 x 1 x 1.5 blocks) with
// its walls of boundary particles, the grid being the tank's lattice with void cells in the air (as
// the simulation lays it at t = 0), hydrostatic, with the derived stencil (kernels/stencil.hpp)
// unless --stencil. Columns: maintenance, interaction (with the maxima's read-back), integration,
// their sum (CUDA events), the wall time per step (host included), the last dt, device bytes per cell.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "kernels/backend.hpp"
#include "src/scene.hpp"
#include "src/setup.hpp"
#include "src/solver.hpp"
#include "src/void_cells.hpp"

using namespace ngrid;

namespace {

struct Block {
  long cx, cy, cz;
};

Block blockFor(long n) {
  const int e = int(std::round(std::log2(double(n))));
  const int ex = (e + 2) / 3, ey = (e - ex + 1) / 2, ez = e - ex - ey;
  return {1L << ex, 1L << ey, 1L << ez};
}

Scene sceneFor(Block b, const std::vector<long>& stencil, const std::string& model) {
  const double s = 0.01;
  std::ostringstream t;
  t.precision(10);
  t << "name = \"gpu_steps\"\n[box]\nmin = [0.0, 0.0, 0.0]\nmax = [" << 2.0 * b.cx * s << ", " << b.cy * s << ", "
    << 1.5 * b.cz * s << "]\n[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [" << b.cx * s << ", " << b.cy * s << ", "
    << b.cz * s << "]\n[physics]\nmodel = \"" << model << "\"\nspacing = " << s << "\n[run]\noutput_interval = 0.0\n";
  if (stencil.size() == 3) t << "[stencil]\nrx = " << stencil[0] << "\nry = " << stencil[1] << "\nrz = " << stencil[2] << "\n";
  return parseScene(t.str(), "<gpu_steps>", {});
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

// Mueller: the fluid block alone, at rest density, in grid order.
HostState muellerLattice(Block b, const Scene& sc) {
  const std::size_t cells = std::size_t(b.cx) * b.cy * b.cz;
  requireIdsFit(cells, "gpu_steps: the Mueller lattice");
  HostState s;
  s.dims = {int(b.cx), int(b.cy), int(b.cz)};
  s.nReal = std::uint32_t(cells);
  s.resize(cells);
  for (long k = 0; k < b.cz; ++k)
    for (long j = 0; j < b.cy; ++j)
      for (long i = 0; i < b.cx; ++i) {
        const std::size_t c = std::size_t(i) + std::size_t(b.cx) * (std::size_t(j) + std::size_t(b.cy) * k);
        s.posp[c] = {float((i + 0.5) * sc.spacing), float((j + 0.5) * sc.spacing), float((k + 0.5) * sc.spacing), 0.0f};
        s.veld[c] = {0.0f, 0.0f, 0.0f, float(sc.restDensity)};
        s.id[c] = makeCode(ParticleKind::Fluid, std::uint32_t(c));
      }
  return s;
}

// WCSPH: the tank's lattice (src/void_cells.hpp) as the simulation lays it at t = 0, every cell at its
// site, which is sorted by construction: the fluid block at its sites, the boundary particles of the
// walls (x-, x+, y-, y+, the floor) at theirs, void cells at the empty sites of the air. Every particle
// hydrostatic as fillScene makes it (a wall particle under the block's footprint widened by the
// support takes the depth under its top, any other rho0), the Verlet memory equal to the state. Ids:
// the fluid's, the boundary's, then the voids' (>= nReal), each in grid order.
HostState wcsphLattice(Block b, const Scene& sc, const DerivedPhysics& ph) {
  const SiteLattice l = siteLattice(sc, ph);
  const long nx = long(l.n[0]), ny = long(l.n[1]), nz = long(l.n[2]);
  const std::size_t cells = l.sites();
  requireIdsFit(cells, "gpu_steps: the tank's lattice");
  const double dp = sc.spacing, top = double(b.cz) * dp, lx = double(b.cx) * dp, ly = double(b.cy) * dp;
  auto site = [&](long i, int a) { return l.origin[a] + (double(i) + 0.5) * dp; };
  auto inside = [&](double v, int a) { return v > sc.boxMin[a] && v < sc.boxMax[a]; };
  // 0 fluid, 1 boundary, 2 void
  auto kind = [&](long i, long j, long k) {
    const double x = site(i, 0), y = site(j, 1), z = site(k, 2);
    if (!inside(x, 0) || !inside(y, 1) || !inside(z, 2)) return 1;
    return x < lx && y < ly && z < top ? 0 : 2;
  };
  HostState s;
  s.dims = {int(nx), int(ny), int(nz)};
  s.withPrev = true;
  s.resize(cells);
  std::uint32_t count[3] = {0, 0, 0};
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i) ++count[kind(i, j, k)];
  std::uint32_t next[3] = {0, count[0], count[0] + count[1]};
  const double rho0 = sc.restDensity, g = -sc.gravity[2], B = ph.c0 * ph.c0 * rho0 / 7.0;
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i) {
        const std::size_t c = std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k);
        const double x = site(i, 0), y = site(j, 1), z = site(k, 2);
        const int t = kind(i, j, k);
        const bool under = t == 0 || (t == 1 && x > -ph.h && x < lx + ph.h && y > -ph.h && y < ly + ph.h);
        const double p = under && top > z ? rho0 * g * (top - z) : 0.0;
        const double rho = t == 2 ? 0.0 : rho0 * std::pow(1.0 + p / B, 1.0 / 7.0);
        s.posp[c] = {float(x), float(y), float(z), float(p)};
        s.veld[c] = {0.0f, 0.0f, 0.0f, float(rho)};
        const std::uint32_t id = next[t]++;
        s.id[c] = t == 2 ? id : makeCode(t == 0 ? ParticleKind::Fluid : ParticleKind::Boundary, id);
      }
  s.prev = s.veld;
  s.nReal = count[0] + count[1];
  s.nBound = count[1];
  return s;
}

// Simulation::chooseTimeStep's variable step (DualSPHysics' DtVariable), floored at dt_min.
double timeStep(const StepMaxima& m, const Scene& sc, const DerivedPhysics& ph) {
  const double ace = std::sqrt(double(m.aceMax2));
  const double dtForce = ace > 0 ? std::sqrt(ph.kh / ace) : INFINITY;
  const double dtCourant = ph.kh / (std::max(ph.c0, 10.0 * std::sqrt(double(m.velMax2))) + ph.kh * double(m.viscMax));
  const double dt = sc.cfl * std::min(dtForce, dtCourant);
  return std::isfinite(dt) && dt > ph.dtMin ? dt : ph.dtMin;
}

std::vector<long> parseList(const char* s) {
  std::vector<long> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atol(item.c_str()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes = {1 << 20};
  int steps = 50, warmup = 10;
  bool uniform = false, ngridOn = true;
  std::string model = "mueller";
  std::vector<long> stencil;
  GpuTuning tuning;
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    auto next = [&]() -> const char* {
      if (a + 1 >= argc) throw std::runtime_error("missing value after " + k);
      return argv[++a];
    };
    if (k == "--sizes") sizes = parseList(next());
    else if (k == "--steps") steps = std::atoi(next());
    else if (k == "--warmup") warmup = std::atoi(next());
    else if (k == "--model") model = next();
    else if (k == "--gather") tuning.gather = next();
    else if (k == "--staging") tuning.staging = next();
    else if (k == "--sort-rounds") tuning.transpositionRounds = std::atoi(next());
    else if (k == "--uniform") uniform = true;
    else if (k == "--stencil") stencil = parseList(next());
    else if (k == "--ngrid-off") ngridOn = false;
    else {
      std::fprintf(stderr, "unknown argument %s\n", k.c_str());
      return 2;
    }
  }
  if (model != "mueller" && model != "wcsph") {
    std::fprintf(stderr, "--model must be mueller or wcsph, got %s\n", model.c_str());
    return 2;
  }
  const bool wcsph = model == "wcsph";
  try {
    if (wcsph)
      std::printf("| method | particles (fluid + boundary) | grid with voids (stencil) | maintain ms | interaction ms "
                  "| integrate ms | step ms | wall ms per step | last dt s | bytes/cell | bytes/particle | device |\n"
                  "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    else
      std::printf("| method | particles | grid (stencil) | maintain ms | density ms | forces ms | step ms | bytes/particle | device |\n"
                  "|---|---|---|---|---|---|---|---|---|\n");
    for (long n : sizes) {
      const Block b = blockFor(n);
      const Scene sc = sceneFor(b, stencil, model);
      const DerivedPhysics ph = derivePhysics(sc);
      const HostState s = wcsph ? wcsphLattice(b, sc, ph) : muellerLattice(b, sc);
      const std::size_t cells = s.size();
      const SphParams p = makeSphParams(sc, ph, s.nReal, s.nReal - s.nBound);
      const std::vector<CellOffset> st = buildStencil(sc.stencil);
      const std::string grid = std::to_string(s.dims.nx) + "x" + std::to_string(s.dims.ny) + "x" + std::to_string(s.dims.nz);
      // One step as the simulation takes it; returns the dt taken (WCSPH) or 0.
      int sinceEuler = 0;
      auto step = [&](Solver& solver) -> double {
        if (!wcsph) {
          solver.step();
          return 0.0;
        }
        const double dt = timeStep(solver.interact(), sc, ph);
        VerletStep vs;
        vs.dt = float(dt);
        vs.dtHalf2 = float(0.5 * dt * dt);
        vs.euler = ++sinceEuler >= sc.verletSteps ? 1 : 0;
        vs.dtRate = float(vs.euler ? dt : 2.0 * dt);
        if (vs.euler) sinceEuler = 0;
        solver.integrate(vs);
        return dt;
      };
      auto report = [&](const char* method, Solver& solver) {
        for (int i = 0; i < warmup; ++i) step(solver);
        solver.takeTimes();
        std::vector<double> m, d, f, t;
        double lastDt = 0;
        const auto w0 = std::chrono::steady_clock::now();
        for (int i = 0; i < steps; ++i) {
          lastDt = step(solver);
          const StageTimes stt = solver.takeTimes();
          m.push_back(stt.ms[kMaintain]);
          d.push_back(stt.ms[kDensity]);
          f.push_back(stt.ms[kForces]);
          t.push_back(stt.ms[kMaintain] + stt.ms[kDensity] + stt.ms[kForces]);
        }
        const long long bad = solver.firstBadCell();  // a synchronisation: the wall time includes every step
        const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
        const std::string suffix = bad >= 0 ? " (NON-FINITE STATE)" : "";
        if (wcsph)
          std::printf("| %s | %u (%u + %u) | %s = %zu cells (%zu-cell stencil) | %.4f | %.4f | %.4f | %.4f | %.4f | %.3g "
                      "| %.1f | %.1f | %s%s |\n",
                      method, s.nReal, s.nReal - s.nBound, s.nBound, grid.c_str(), cells, st.size(), median(m), median(d),
                      median(f), median(t), wall / std::max(1, steps), lastDt, double(solver.deviceBytes()) / double(cells),
                      double(solver.deviceBytes()) / double(s.nReal), solver.device().c_str(), suffix.c_str());
        else
          std::printf("| %s | %zu | %s (%zu cells) | %.4f | %.4f | %.4f | %.4f | %.1f | %s%s |\n", method, cells,
                      grid.c_str(), st.size(), median(m), median(d), median(f), median(t),
                      double(solver.deviceBytes()) / double(cells), solver.device().c_str(), suffix.c_str());
        std::fflush(stdout);
      };
      if (ngridOn) {
        auto solver = makeNgridSolver(makeNgridBackend(BackendKind::Cuda, 0, tuning), p, st);
        solver->load(s);
        sinceEuler = 0;
        report("ngrid", *solver);
      }
      if (uniform) {
        const double margin = wcsph ? (ph.boundaryLayers + 1) * sc.spacing : 0.0;
        auto solver = makeUniformSolver(makeUniformBackend(BackendKind::Cuda, 0), p, uniformGridFor(sc, p.h, margin));
        solver->load(s);
        sinceEuler = 0;
        report("uniform", *solver);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ngrid_gpu_steps: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
