// A SIMT cost model of the exact grid's CUDA interaction (exploration tool, not built by default).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "kernels/cpu_exact.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

using namespace ngrid;

struct Ev {  // one lane's events in order: 0 open entry, 1 cell test (pair = 1 when kept)
  unsigned char kind, pair;
};

struct Cost {
  double chunks = 0, boxTests = 0, fill = 0, drain = 0, drainUsed = 0, lanes = 0, warps = 0, scan = 0;
};

// Simulate fill/drain given each lane's event sequence split into segments (segment s of lane l is
// available only once the warp reaches sync point s): cap C, drain d when any lane is full.
void simulate(const std::vector<std::vector<std::vector<Ev>>>& seg, int nSeg, int C, int d, Cost& c, bool drainAtEnd = false) {
  const int n = int(seg.size());
  std::vector<int> cnt(n, 0);
  for (int s = 0; s < nSeg; ++s) {
    std::vector<std::size_t> pos(n, 0);
    for (;;) {
      int iters = 0;
      bool anyLeft = false;
      for (int l = 0; l < n; ++l) {
        int it = 0;
        const auto& e = seg[l][s];
        while (pos[l] < e.size() && cnt[l] < C) {
          if (e[pos[l]].kind == 1 && e[pos[l]].pair) ++cnt[l];
          ++pos[l];
          ++it;
        }
        iters = std::max(iters, it);
        if (pos[l] < e.size()) anyLeft = true;
      }
      c.fill += iters;
      if (!anyLeft) break;
      int m = 0;
      for (int l = 0; l < n; ++l) {
        const int k = std::min(cnt[l], d);
        m = std::max(m, k);
        c.drainUsed += k;
        cnt[l] -= k;
      }
      c.drain += m;
    }
    if (drainAtEnd && s + 1 < nSeg) {
      int m = 0;
      for (int l = 0; l < n; ++l) {
        m = std::max(m, cnt[l]);
        c.drainUsed += cnt[l];
        cnt[l] = 0;
      }
      c.drain += m;
    }
  }
  int m = 0;
  for (int l = 0; l < n; ++l) {
    m = std::max(m, cnt[l]);
    c.drainUsed += cnt[l];
  }
  c.drain += m;
}

int main(int argc, char** argv) {
  const double dp = argc > 1 ? std::atof(argv[1]) : 0.0068;
  const int C = argc > 2 ? std::atoi(argv[2]) : 32;
  const int bx = argc > 3 ? std::atoi(argv[3]) : 8;
  const int R = argc > 4 ? std::atoi(argv[4]) : 4;
  char set[64], setb[64];
  std::snprintf(set, sizeof set, "physics.spacing=%g", dp);
  std::snprintf(setb, sizeof setb, "grid.brick_cells=%d", bx);
  SimulationOptions o;
  o.backend = "cpu";
  o.neighbors = "grid";
  Simulation sim(loadSceneFile("scenes/dsph_dambreak.toml", {set, setb}), o);
  const HostState g = sim.fetch();
  const SphParams& p = sim.params();
  cpu::ExactSearch x;
  x.spec = sim.gridSearch().exact;
  cpu::buildExactSearch(g.cview(), g.dims, p, x);
  const ConstStateView src = g.cview();
  const GridDims gd = g.dims;
  const int W = 32 / R;
  const long long xs = (gd.nx + W - 1) / W, ys = (gd.ny + R - 1) / R;
  Cost A, B, Dinf, E, F;
  for (long long w = 0; w < xs * ys * gd.nz; ++w) {
    const int k = int(w / (xs * ys));
    const long long rest = w % (xs * ys);
    std::vector<std::size_t> cells;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int lane = 0; lane < 32; ++lane) {
      const int i = int(rest % xs) * W + lane % W, j = int(rest / xs) * R + lane / W;
      if (i >= gd.nx || j >= gd.ny) continue;
      const std::size_t c = gd.index(i, j, k);
      if (src.id[c] >= p.nReal) continue;
      cells.push_back(c);
      const Vec4 q = src.posp[c];
      const float v[3] = {q.x, q.y, q.z};
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
    }
    if (cells.empty()) continue;
    const int n = int(cells.size());
    const ExactSearchSpec& s = x.spec;
    auto openEvents = [&](int l, const SearchEntry& en, std::vector<Ev>& out) {
      const Vec4 pa = src.posp[cells[l]];
      const bool fo = isBoundary(src.id[cells[l]], p);
      out.push_back({0, 0});
      const std::uint32_t masks = entryMasks(en);
      for (std::uint32_t m = fo ? masks >> 16 : masks & 0xffffu; m; m &= m - 1) {
        int b = __builtin_ctz(m);
        const Vec4 pb = src.posp[entryCell(en) + b];
        const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
        const float r2 = dx * dx + dy * dy + dz * dz;
        out.push_back({1, (unsigned char)(r2 < p.h2 * 1.0001f && entryCell(en) + b != cells[l])});
      }
    };
    // A: the warp's chunks.
    const BinWindow bw = binWindow(s, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    std::vector<std::vector<std::vector<Ev>>> seg(n);
    int nSeg = 0;
    for (int z = bw.z0; z <= bw.z1; ++z)
      for (int y = bw.y0; y <= bw.y1; ++y) {
        const std::uint32_t e0 = x.binStart[s.binIndex(bw.x0, y, z)], e1 = x.binStart[s.binIndex(bw.x1, y, z) + 1];
        A.scan += e1 - e0;
        for (std::uint32_t b = e0; b < e1; b += 32) {
          ++nSeg;
          A.chunks += 1;
          for (auto& v : seg) v.emplace_back();
          for (std::uint32_t e = b; e < std::min(e1, b + 32); ++e) {
            const SearchEntry& en = x.entries[e];
            if (!(boxDistance2(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], en) < s.reach2)) continue;
            A.boxTests += 1;
            for (int l = 0; l < n; ++l) {
              const Vec4 pa = src.posp[cells[l]];
              if (boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, en) < s.reach2) openEvents(l, en, seg[l].back());
            }
          }
        }
      }
    A.lanes += n;
    A.warps += 1;
    simulate(seg, nSeg, C, C / 2, A);
    // Dinf: one list of everything (no drains until the end).
    {
      std::vector<std::vector<std::vector<Ev>>> one(n, std::vector<std::vector<Ev>>(1));
      for (int l = 0; l < n; ++l)
        for (auto& sg : seg[l]) one[l][0].insert(one[l][0].end(), sg.begin(), sg.end());
      Dinf.warps += 1;
      simulate(one, 1, 1 << 30, 0, Dinf);
    }
    // E: the warp's list of entries near its box, every lane walks all of it at its own pace.
    {
      std::vector<std::vector<std::vector<Ev>>> own(n, std::vector<std::vector<Ev>>(1));
      for (int z = bw.z0; z <= bw.z1; ++z)
        for (int y = bw.y0; y <= bw.y1; ++y) {
          const std::uint32_t e0 = x.binStart[s.binIndex(bw.x0, y, z)], e1 = x.binStart[s.binIndex(bw.x1, y, z) + 1];
          for (std::uint32_t e = e0; e < e1; ++e) {
            const SearchEntry& en = x.entries[e];
            if (!(boxDistance2(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], en) < s.reach2)) continue;
            for (int l = 0; l < n; ++l) {
              const Vec4 pa = src.posp[cells[l]];
              own[l][0].push_back({2, 0});
              if (boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, en) < s.reach2) openEvents(l, en, own[l][0]);
            }
          }
        }
      E.warps += 1;
      simulate(own, 1, C, C - 16, E);
    }
    // F: E in segments of L entries near the warp's box, every list drained at a segment's end.
    {
      const int L = std::getenv("SEG") ? std::atoi(std::getenv("SEG")) : 64;
      std::vector<std::vector<std::vector<Ev>>> own(n);
      int nearCount = 0, nS = 0;
      for (int z = bw.z0; z <= bw.z1; ++z)
        for (int y = bw.y0; y <= bw.y1; ++y) {
          const std::uint32_t e0 = x.binStart[s.binIndex(bw.x0, y, z)], e1 = x.binStart[s.binIndex(bw.x1, y, z) + 1];
          for (std::uint32_t e = e0; e < e1; ++e) {
            const SearchEntry& en = x.entries[e];
            if (!(boxDistance2(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], en) < s.reach2)) continue;
            if (nearCount++ % L == 0) {
              ++nS;
              for (auto& v : own) v.emplace_back();
              F.chunks += 1;
            }
            for (int l = 0; l < n; ++l) {
              const Vec4 pa = src.posp[cells[l]];
              own[l].back().push_back({2, 0});
              if (boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, en) < s.reach2) openEvents(l, en, own[l].back());
            }
          }
        }
      F.warps += 1;
      if (nS) simulate(own, nS, C, C - 16, F, std::getenv("FORCE") != nullptr);
    }
    // B: every lane scans its own window (events: 2 = entry box test), drains C - 16 when a lane is full.
    {
      std::vector<std::vector<std::vector<Ev>>> own(n, std::vector<std::vector<Ev>>(1));
      for (int l = 0; l < n; ++l) {
        const Vec4 pa = src.posp[cells[l]];
        const BinWindow lw = binWindow(s, pa.x, pa.y, pa.z, pa.x, pa.y, pa.z);
        for (int z = lw.z0; z <= lw.z1; ++z)
          for (int y = lw.y0; y <= lw.y1; ++y) {
            const std::uint32_t e0 = x.binStart[s.binIndex(lw.x0, y, z)], e1 = x.binStart[s.binIndex(lw.x1, y, z) + 1];
            own[l][0].push_back({2, 0});
            for (std::uint32_t e = e0; e < e1; ++e) {
              own[l][0].push_back({2, 0});
              if (boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, x.entries[e]) < s.reach2) openEvents(l, x.entries[e], own[l][0]);
            }
          }
      }
      B.warps += 1;
      simulate(own, 1, C, C - 16, B);
    }
  }
  const double nw = A.warps;
  std::printf("dp %g C %d bx %d rows %d: warps %.0f, lanes/warp %.1f, entries scanned/warp %.0f, chunks/warp %.1f\n", dp, C, bx, R,
              nw, A.lanes / nw, A.scan / nw, A.chunks / nw);
  auto show = [&](const char* name, const Cost& c) {
    const double est = 40 * c.chunks / nw + 15 * c.boxTests / nw + 25 * c.fill / nw + 180 * c.drain / nw;
    std::printf("%-34s box tests %6.0f  fill iters %6.0f  drain iters %6.0f (used %.2f)  est. instr/warp %6.0fk\n", name,
                c.boxTests / nw, c.fill / nw, c.drain / nw, c.drainUsed / (c.drain * A.lanes / nw), est / 1000);
  };
  show("A warp chunks, drain C/2", A);
  show("D warp chunks, one unbounded list", Dinf);
  show("B own scan, drain C-16", B);
  show("E warp list, own pace, drain C-16", E);
  std::printf("F segments per warp %.2f\n", F.chunks / nw);
  show("F E in segments, drained at ends", F);
}
