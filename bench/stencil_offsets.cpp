// Which stencil cells hold the neighbours: runs a scene (default: the embedded dam break) with the
// default stencil and, at every output, records for every true neighbour pair (within the cutoff;
// WCSPH: the pairs that interact, not two boundary particles) the grid
// offset between the two cells. Prints the recall the ellipsoid stencils reach against the recall
// of the K offsets that held the most neighbours (symmetric, as a stencil must be), for the same K.
//   ngrid_stencil_offsets [--set key=value ...]
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "bench/scene_outputs.hpp"
#include "src/recall.hpp"
#include "src/simulation.hpp"

using namespace ngrid;

namespace {
constexpr int R = 8;  // offsets recorded up to this radius per axis; farther pairs count as missed
constexpr int W = 2 * R + 1;
int slot(int di, int dj, int dk) { return (dk + R) * W * W + (dj + R) * W + (di + R); }
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  Scene sc = defaultScene(bench::setOverrides(argc, argv));
  Simulation sim(sc, SimulationOptions{});
  std::vector<double> hist(std::size_t(W) * W * W, 0.0);
  double pairs = 0;
  const int outputs = bench::forEachOutput(sim, sc, [&](const HostState& s) {
    std::vector<std::uint32_t> ids;
    std::unordered_map<std::uint32_t, std::size_t> cellOf;
    for (std::size_t c = 0; c < s.size(); ++c)
      if (isActive(s.id[c], s.nReal)) ids.push_back(s.id[c]), cellOf[s.id[c]] = c;
    const auto nb = exactNeighbourIds(s, sim.params().h, ids);
    const GridDims g = s.dims;
    auto ijk = [&](std::size_t c) {
      return std::make_tuple(int(c % g.nx), int((c / g.nx) % g.ny), int(c / (std::size_t(g.nx) * g.ny)));
    };
    for (std::size_t a = 0; a < ids.size(); ++a) {
      const auto [i, j, k] = ijk(cellOf[ids[a]]);
      for (std::uint32_t n : nb[a]) {
        const bool walls = kindOf(ids[a]) == ParticleKind::Boundary && kindOf(n) == ParticleKind::Boundary;
        if (walls) continue;  // two boundary particles do not interact
        const auto [i2, j2, k2] = ijk(cellOf[n]);
        const int di = i2 - i, dj = j2 - j, dk = k2 - k;
        pairs += 1;
        if (std::abs(di) <= R && std::abs(dj) <= R && std::abs(dk) <= R) hist[std::size_t(slot(di, dj, dk))] += 1;
      }
    }
  });
  // Symmetric offsets ranked by the neighbours they held (s and -s together, so that the chosen
  // set is a valid stencil); the centre holds none (self is not a neighbour) but is always taken.
  struct Off {
    int di, dj, dk;
    double n;
  };
  std::vector<Off> offs;
  for (int dk = -R; dk <= R; ++dk)
    for (int dj = -R; dj <= R; ++dj)
      for (int di = -R; di <= R; ++di) {
        const int a = slot(di, dj, dk), b = slot(-di, -dj, -dk);
        if (a > b) continue;
        offs.push_back({di, dj, dk, hist[std::size_t(a)] + (a == b ? 0.0 : hist[std::size_t(b)])});
      }
  std::sort(offs.begin(), offs.end(), [](const Off& x, const Off& y) { return x.n > y.n; });
  std::vector<double> cum(1, 0.0);  // cum[cells] = recall of the best stencil with that many cells
  std::vector<int> cellsAt(1, 1);
  double found = 0;
  int cells = 1;
  for (const Off& o : offs) {
    if (o.di == 0 && o.dj == 0 && o.dk == 0) continue;
    found += o.n;
    cells += 2;
    cellsAt.push_back(cells);
    cum.push_back(found / pairs);
  }
  auto bestAt = [&](std::size_t c) {
    double r = 0;
    for (std::size_t t = 0; t < cellsAt.size(); ++t)
      if (std::size_t(cellsAt[t]) <= c) r = cum[t];
    return r;
  };
  std::printf("scene %s, %u particles, %d outputs, %.0f neighbour pairs recorded (offsets up to %d per axis)\n\n",
              sc.name.c_str(), sim.particles(), outputs, pairs, R);
  std::printf("| stencil | cells | recall over the run | best %s-cell set | \n|---|---|---|---|\n", "K");
  // Mueller's cutoff is 2 spacings, WCSPH's support 2h = 3.46 at coefh 1: the candidates around each.
  const std::vector<StencilSpec> mueller = {{2, 2, 2, true}, {2, 2, 4, true}, {3, 3, 3, true}, {3, 3, 4, true},
                                            {4, 4, 3, true}, {4, 4, 4, true}, {5, 5, 4, true}, {5, 5, 5, true},
                                            {4, 3, 4, true}, {5, 3, 4, true}, {5, 3, 5, true}, {6, 3, 5, true},
                                            {4, 2, 4, true}, {3, 2, 3, true}};
  const std::vector<StencilSpec> wcsph = {{4, 4, 4, true}, {5, 5, 5, true}, {5, 5, 6, true}, {6, 5, 6, true},
                                          {6, 6, 5, true}, {6, 6, 6, true}, {7, 6, 7, true}, {7, 7, 7, true},
                                          {6, 6, 6, false}};
  for (const StencilSpec sp : sc.model == kModelMueller ? mueller : wcsph) {
    const auto st = buildStencil(sp);
    double f = 0;
    for (const CellOffset& o : st)
      if (std::abs(o.di) <= R && std::abs(o.dj) <= R && std::abs(o.dk) <= R) f += hist[std::size_t(slot(o.di, o.dj, o.dk))];
    std::printf("| %d, %d, %d %s | %zu | %.4f | %.4f |\n", sp.rx, sp.ry, sp.rz, sp.ellipsoid ? "ellipsoid" : "box", st.size(), f / pairs,
                bestAt(st.size()));
  }
  for (double target : {0.98, 0.99, 0.995}) {
    std::size_t t = 0;
    while (t < cum.size() && cum[t] < target) ++t;
    std::printf("best set reaching recall %.3f: %d cells\n", target, t < cum.size() ? cellsAt[t] : -1);
  }
  // Per axis, the extent of the best sets, for choosing radii.
  for (int c : sc.model == kModelMueller ? std::vector<int>{133, 229, 309, 389} : std::vector<int>{389, 739, 795, 951, 1189}) {
    int ex[3] = {0, 0, 0};
    int taken = 1;
    for (const Off& o : offs) {
      if (o.di == 0 && o.dj == 0 && o.dk == 0) continue;
      if (taken + 2 > c) break;
      taken += 2;
      ex[0] = std::max(ex[0], std::abs(o.di)), ex[1] = std::max(ex[1], std::abs(o.dj)), ex[2] = std::max(ex[2], std::abs(o.dk));
    }
    std::printf("best %d-cell set reaches |di| %d, |dj| %d, |dk| %d\n", taken, ex[0], ex[1], ex[2]);
  }
  MPI_Finalize();
  return 0;
}
