#include "cpu_exact.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "cell_update.hpp"
#include "wcsph_cell.hpp"

namespace ngrid::cpu {

void buildExactSearch(ConstStateView s, GridDims g, const SphParams& p, ExactSearch& x) {
  const ExactSearchSpec& spec = x.spec;
  const std::size_t nBricks = std::size_t(bricksPerRow(g, spec.bx)) * std::size_t(g.ny) * std::size_t(g.nz);
  x.offsets.assign(nBricks + 1, 0);
  std::size_t used = 0, split = 0;
#pragma omp parallel for schedule(static) reduction(+ : used, split)
  for (long long b = 0; b < (long long)nBricks; ++b) {
    const BrickSummary sum = summarizeBrick(s, g, spec.bx, std::size_t(b), p);
    const int n = brickEntries(sum, spec);
    x.offsets[std::size_t(b) + 1] = std::uint32_t(n);
    used += sum.real ? 1 : 0;
    split += sum.real && !brickFits(sum, spec) ? 1 : 0;
  }
  for (std::size_t b = 0; b < nBricks; ++b) x.offsets[b + 1] += x.offsets[b];
  const std::size_t n = x.offsets[nBricks];
  x.bricks = used;
  x.splitBricks = split;
  x.unsorted.resize(n);
  x.keys.resize(n);
#pragma omp parallel for schedule(static)
  for (long long b = 0; b < (long long)nBricks; ++b) {
    const std::size_t e0 = x.offsets[std::size_t(b)];
    if (x.offsets[std::size_t(b) + 1] == e0) continue;
    const BrickSummary sum = summarizeBrick(s, g, spec.bx, std::size_t(b), p);
    writeBrickEntries(s, g, sum, std::size_t(b), spec, x.unsorted.data() + e0);
    for (std::size_t e = e0; e < x.offsets[std::size_t(b) + 1]; ++e) x.keys[e] = spec.binOf(x.unsorted[e].lo);
  }
  // A stable counting sort by bin: the entries of a bin keep their generation order.
  const std::uint32_t bins = spec.bins();
  x.binStart.assign(std::size_t(bins) + 1, 0);
  for (std::size_t e = 0; e < n; ++e) ++x.binStart[std::size_t(x.keys[e]) + 1];
  for (std::uint32_t b = 0; b < bins; ++b) x.binStart[b + 1] += x.binStart[b];
  x.entries.resize(n);
  std::vector<std::uint32_t>& next = x.offsets;  // reused: the next free slot of each bin
  next.assign(x.binStart.begin(), x.binStart.end() - 1);
  for (std::size_t e = 0; e < n; ++e) x.entries[next[x.keys[e]]++] = x.unsorted[e];
}

namespace {

// The entries within reach of one brick's box, in the search's order: its particles' candidates are
// among them (a particle's point lies in the brick's box).
void brickCandidates(const ExactSearch& x, const BrickSummary& b, std::vector<std::uint32_t>& out) {
  out.clear();
  const ExactSearchSpec& s = x.spec;
  const BinWindow w = binWindow(s, b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
  for (int z = w.z0; z <= w.z1; ++z)
    for (int y = w.y0; y <= w.y1; ++y) {
      const std::uint32_t e0 = x.binStart[s.binIndex(w.x0, y, z)], e1 = x.binStart[s.binIndex(w.x1, y, z) + 1];
      for (std::uint32_t e = e0; e < e1; ++e)
        if (boxDistance2(b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z, x.entries[e]) < s.reach2) out.push_back(e);
    }
}

// The neighbours functor of the shared cell updates (kernels/cell_update.hpp, wcsph_cell.hpp) for a
// particle of a brick: the brick's candidate entries, culled by the particle's own point.
struct BrickNeighbours {
  const ExactSearch& x;
  const std::vector<std::uint32_t>& candidates;
  bool fluidOnly;
  template <class Visit>
  void operator()(const Vec4& pa, Visit&& visit) const {
    for (const std::uint32_t e : candidates) {
      const SearchEntry& en = x.entries[e];
      if (!(boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, en) < x.spec.reach2)) continue;
      const std::uint32_t c0 = entryCell(en), masks = entryMasks(en);
      for (std::uint32_t m = fluidOnly ? masks >> 16 : masks & 0xffffu; m; m &= m - 1)
        visit(std::size_t(c0) + std::size_t(__builtin_ctz(m)));
    }
  }
};

// perBrick(brick, candidates) for every brick with a real particle in layers [k0, k1), in parallel;
// each thread keeps its own candidate list.
template <class PerBrick>
void forBricks(ConstStateView s, GridDims g, const ExactSearch& x, int k0, int k1, const SphParams& p,
               PerBrick&& perBrick) {
  const std::size_t perLayer = std::size_t(bricksPerRow(g, x.spec.bx)) * std::size_t(g.ny);
  const long long b0 = (long long)(perLayer * std::size_t(k0)), b1 = (long long)(perLayer * std::size_t(k1));
#pragma omp parallel
  {
    std::vector<std::uint32_t> candidates;
#pragma omp for schedule(dynamic, 16)
    for (long long b = b0; b < b1; ++b) {
      const BrickSummary sum = summarizeBrick(s, g, x.spec.bx, std::size_t(b), p);
      if (sum.real) brickCandidates(x, sum, candidates);
      else candidates.clear();
      perBrick(std::size_t(b), candidates);
    }
  }
}

// The cells of a brick: c0 .. c0 + n.
template <class PerCell>
void forBrickCells(GridDims g, int bx, std::size_t brick, PerCell&& perCell) {
  const std::size_t c0 = brickFirstCell(g, bx, brick);
  const int n = brickCells(g, bx, brick);
  for (int t = 0; t < n; ++t) perCell(c0 + std::size_t(t));
}

}  // namespace

StepMaxima exactInteract(ConstStateView src, Vec4* res, GridDims g, const ExactSearch& x, int k0, int k1,
                         const SphParams& p) {
  const int threads = omp_get_max_threads();
  std::vector<StepMaxima> perThread(static_cast<std::size_t>(threads), StepMaxima{});
  forBricks(src, g, x, k0, k1, p, [&](std::size_t b, const std::vector<std::uint32_t>& cand) {
    StepMaxima& m = perThread[std::size_t(omp_get_thread_num())];
    forBrickCells(g, x.spec.bx, b, [&](std::size_t c) {
      interactionCell(src, res, c, p, m, BrickNeighbours{x, cand, isBoundary(src.id[c], p)});
    });
  });
  StepMaxima all;
  for (const StepMaxima& m : perThread) all.merge(m);
  return all;
}

void exactDensity(ConstStateView src, StateView dst, GridDims g, const ExactSearch& x, int k0, int k1,
                  const SphParams& p) {
  forBricks(src, g, x, k0, k1, p, [&](std::size_t b, const std::vector<std::uint32_t>& cand) {
    forBrickCells(g, x.spec.bx, b, [&](std::size_t c) { densityCell(src, dst, c, p, BrickNeighbours{x, cand, false}); });
  });
}

long long exactForces(ConstStateView src, StateView dst, GridDims g, const ExactSearch& x, int k0, int k1,
                      const SphParams& p) {
  long long bad = -1;
  forBricks(src, g, x, k0, k1, p, [&](std::size_t b, const std::vector<std::uint32_t>& cand) {
    forBrickCells(g, x.spec.bx, b, [&](std::size_t c) {
      if (!forcesCell(src, dst, c, p, BrickNeighbours{x, cand, false})) {
#pragma omp critical(ngrid_exact_bad)
        bad = std::max(bad, (long long)c);
      }
    });
  });
  return bad;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> exactPairs(ConstStateView src, GridDims g, const ExactSearch& x,
                                                                int k0, int k1, const SphParams& p) {
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> perThread(static_cast<std::size_t>(omp_get_max_threads()));
  forBricks(src, g, x, k0, k1, p, [&](std::size_t b, const std::vector<std::uint32_t>& cand) {
    auto& out = perThread[std::size_t(omp_get_thread_num())];
    forBrickCells(g, x.spec.bx, b, [&](std::size_t c) {
      const std::uint32_t ida = src.id[c];
      if (isFiller(ida, p)) return;
      const Vec4 pa = src.posp[c];
      BrickNeighbours{x, cand, isBoundary(ida, p)}(pa, [&](std::size_t n) {
        if (pairTermsCount(pa, ida, src.posp[n], src.id[n], p)) out.push_back({ida, src.id[n]});
      });
    });
  });
  std::vector<std::pair<std::uint32_t, std::uint32_t>> all;
  for (const auto& v : perThread) all.insert(all.end(), v.begin(), v.end());
  return all;
}

namespace {
// A pair the counts count: closer than the support and not coincident (the pair terms' own test).
bool withinSupport(const Vec4& pa, const Vec4& pb, const SphParams& p) {
  const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
  return withinPairTerms(dx * dx + dy * dy + dz * dz, p);
}
}  // namespace

SearchCounts exactSearchCounts(ConstStateView src, GridDims g, const ExactSearch& x, int k0, int k1,
                               const SphParams& p) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const long long rows = (long long)g.ny * (k1 - k0);
  long long cand = 0, pairs = 0;
#pragma omp parallel for schedule(dynamic, 4) reduction(+ : cand, pairs)
  for (long long r = 0; r < rows; ++r) {
    const std::size_t c0 = layer * std::size_t(k0) + std::size_t(r) * std::size_t(g.nx);
    for (std::size_t c = c0; c < c0 + std::size_t(g.nx); ++c) {
      const std::uint32_t id = src.id[c];
      if (isFiller(id, p)) continue;
      const Vec4 pa = src.posp[c];
      const bool boundary = isBoundary(id, p);
      forEachExactNeighbour(x.spec, x.entries.data(), x.binStart.data(), pa, boundary, [&](std::size_t n) {
        ++cand;
        if (withinSupport(pa, src.posp[n], p)) ++pairs;
      });
    }
  }
  return {cand, pairs};
}

WarpCounts exactWarpCounts(ConstStateView src, GridDims g, const ExactSearch& x, int k0, int k1, const SphParams& p) {
  using Shape = ExactWarpShape<4>;  // the default kernel's warps (gpu.gather "tiled")
  const long long warps = (long long)(Shape::perLayer(g) * std::size_t(k1 - k0));
  WarpCounts t;
  long long nW = 0, nL = 0, sc = 0, nw = 0, le = 0, lc = 0, lp = 0, me = 0, mc = 0, mp = 0, nu = 0, up = 0, bW = 0,
            bS = 0, bN = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : nW, nL, sc, nw, le, lc, lp, me, mc, mp, nu, up, bW, bS, bN)
  for (long long w = 0; w < warps; ++w) {
    std::size_t cells[32];
    int n = 0;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    float flo[3] = {INFINITY, INFINITY, INFINITY}, fhi[3] = {-INFINITY, -INFINITY, -INFINITY};  // fluid lanes
    for (int lane = 0; lane < 32; ++lane) {
      std::size_t c = 0;
      if (!Shape::cell(g, k0, std::size_t(w), lane, c) || isFiller(src.id[c], p)) continue;
      cells[n++] = c;
      const Vec4 q = src.posp[c];
      const float v[3] = {q.x, q.y, q.z};
      const bool fluid = isFluid(src.id[c], p);
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], v[a]);
        hi[a] = std::max(hi[a], v[a]);
        if (fluid) {
          flo[a] = std::min(flo[a], v[a]);
          fhi[a] = std::max(fhi[a], v[a]);
        }
      }
    }
    if (!n) continue;
    ++nW;
    nL += n;
    const bool noFluidLane = !(flo[0] <= fhi[0]);
    const ExactSearchSpec& s = x.spec;
    const BinWindow bw = binWindow(s, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    std::vector<std::uint32_t> near;
    std::vector<char> usable;  // near[i] is of use to some lane (the kernel's WarpBoxes::useful)
    for (int z = bw.z0; z <= bw.z1; ++z)
      for (int y = bw.y0; y <= bw.y1; ++y) {
        const std::uint32_t e0 = x.binStart[s.binIndex(bw.x0, y, z)], e1 = x.binStart[s.binIndex(bw.x1, y, z) + 1];
        sc += e1 - e0;
        if (noFluidLane) bS += e1 - e0;
        for (std::uint32_t e = e0; e < e1; ++e) {
          const SearchEntry& en = x.entries[e];
          if (!(boxDistance2(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], en) < s.reach2)) continue;
          near.push_back(e);
          const bool use = (entryMasks(en) >> 16) != 0 ||
                           (!noFluidLane && boxDistance2(flo[0], flo[1], flo[2], fhi[0], fhi[1], fhi[2], en) < s.reach2);
          usable.push_back(use);
          nu += use;
        }
      }
    nw += (long long)near.size();
    if (noFluidLane) {
      ++bW;
      bN += (long long)near.size();
    }
    long long we = 0, wc = 0, wp = 0;
    for (int l = 0; l < n; ++l) {
      const Vec4 pa = src.posp[cells[l]];
      const bool fluidOnly = isBoundary(src.id[cells[l]], p);
      long long ce = 0, cc = 0, cp = 0;
      for (std::size_t i = 0; i < near.size(); ++i) {
        const SearchEntry& en = x.entries[near[i]];
        if (!(boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, en) < s.reach2)) continue;
        ++ce;
        const std::uint32_t masks = entryMasks(en);
        for (std::uint32_t m = fluidOnly ? masks >> 16 : masks & 0xffffu; m; m &= m - 1) {
          ++cc;
          if (withinSupport(pa, src.posp[entryCell(en) + std::uint32_t(__builtin_ctz(m))], p)) {
            ++cp;
            up += usable[i];
          }
        }
      }
      le += ce;
      lc += cc;
      lp += cp;
      we = std::max(we, ce);
      wc = std::max(wc, cc);
      wp = std::max(wp, cp);
    }
    me += we;
    mc += wc;
    mp += wp;
  }
  t.warps = nW;
  t.lanes = nL;
  t.scanned = sc;
  t.nearWarp = nw;
  t.laneEntries = le;
  t.laneCells = lc;
  t.lanePairs = lp;
  t.maxEntries = me;
  t.maxCells = mc;
  t.maxPairs = mp;
  t.nearUsable = nu;
  t.usablePairs = up;
  t.boundaryWarps = bW;
  t.boundaryScanned = bS;
  t.boundaryNear = bN;
  return t;
}

}  // namespace ngrid::cpu
