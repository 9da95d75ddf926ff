// How compact a warp's 32 cells are, for the tile shapes a pair-list build could give a warp: reads a
// checkpoint (one rank) and, for each shape tx x ty x tz of 32 cells, reports the mean number of real
// particles within the list's reach of each warp's bounding box (what the warp build hands round its
// lanes, and the footprint its walk reads), against the mean number within reach of one particle.
//   ngrid_group_boxes CHECKPOINT REACH_M
// REACH_M: the list's reach in metres (the support times 1 + grid.list_skin).
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "io/checkpoint.hpp"
#include "kernels/particle_code.hpp"

using namespace ngrid;

namespace {

struct Bins {
  float lo[3], size;
  int n[3];
  std::vector<std::uint32_t> start, items;
  int axis(float x, int a) const { return std::clamp(int(std::floor((x - lo[a]) / size)), 0, n[a] - 1); }
};

Bins binParticles(const std::vector<Vec4>& pts, float size) {
  Bins b{};
  float hi[3] = {-1e30f, -1e30f, -1e30f};
  for (int a = 0; a < 3; ++a) b.lo[a] = 1e30f;
  for (const Vec4& p : pts) {
    const float c[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
  }
  b.size = size;
  for (int a = 0; a < 3; ++a) b.n[a] = std::max(1, int((hi[a] - b.lo[a]) / size) + 1);
  const std::size_t nb = std::size_t(b.n[0]) * b.n[1] * b.n[2];
  b.start.assign(nb + 1, 0);
  auto idx = [&](const Vec4& p) {
    return std::size_t(b.axis(p.x, 0)) + std::size_t(b.n[0]) * (b.axis(p.y, 1) + std::size_t(b.n[1]) * b.axis(p.z, 2));
  };
  for (const Vec4& p : pts) ++b.start[idx(p) + 1];
  for (std::size_t i = 0; i < nb; ++i) b.start[i + 1] += b.start[i];
  b.items.resize(pts.size());
  std::vector<std::uint32_t> at(b.start.begin(), b.start.end() - 1);
  for (std::uint32_t i = 0; i < pts.size(); ++i) b.items[at[idx(pts[i])]++] = i;
  return b;
}

// Real particles within reach of the box [lo, hi].
long countNear(const Bins& b, const std::vector<Vec4>& pts, const float lo[3], const float hi[3], float reach) {
  int a0[3], a1[3];
  for (int a = 0; a < 3; ++a) a0[a] = b.axis(lo[a] - reach, a), a1[a] = b.axis(hi[a] + reach, a);
  const float r2 = reach * reach;
  long n = 0;
  for (int z = a0[2]; z <= a1[2]; ++z)
    for (int y = a0[1]; y <= a1[1]; ++y)
      for (int x = a0[0]; x <= a1[0]; ++x) {
        const std::size_t k = std::size_t(x) + std::size_t(b.n[0]) * (y + std::size_t(b.n[1]) * z);
        for (std::uint32_t i = b.start[k]; i < b.start[k + 1]; ++i) {
          const Vec4& p = pts[b.items[i]];
          const float c[3] = {p.x, p.y, p.z};
          float d2 = 0;
          for (int a = 0; a < 3; ++a) {
            const float d = c[a] < lo[a] ? lo[a] - c[a] : (c[a] > hi[a] ? c[a] - hi[a] : 0.0f);
            d2 += d * d;
          }
          n += d2 < r2;
        }
      }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  if (argc != 3) {
    std::fprintf(stderr, "usage: ngrid_group_boxes CHECKPOINT REACH_M\n");
    MPI_Finalize();
    return 2;
  }
  const float reach = std::strtof(argv[2], nullptr);
  const io::CheckpointData d = io::readCheckpoint(argv[1], Comm::world());
  const HostState& s = d.state;
  const GridDims g = s.dims;
  std::vector<Vec4> real;
  for (std::size_t c = 0; c < s.size(); ++c)
    if (holdsParticle(s.id[c], s.nReal)) real.push_back(s.posp[c]);
  const Bins b = binParticles(real, reach);
  // One particle's reach: the mean over a sample.
  double own = 0;
  long sampled = 0;
  for (std::size_t i = 0; i < real.size(); i += 97, ++sampled) {
    const float c[3] = {real[i].x, real[i].y, real[i].z};
    own += double(countNear(b, real, c, c, reach));
  }
  own /= double(std::max(1L, sampled));
  std::printf("grid %d x %d x %d, %zu real particles, reach %.4g m: %.1f within reach of a particle\n", g.nx, g.ny,
              g.nz, real.size(), reach, own);
  std::printf("| tile | warps | real lanes a warp | within reach of the warp's box | per real lane | / a particle's |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: |\n");
  const std::array<std::array<int, 3>, 7> shapes{{{32, 1, 1}, {16, 2, 1}, {8, 4, 1}, {8, 2, 2}, {4, 4, 2}, {4, 8, 1}, {2, 4, 4}}};
  for (const auto& t : shapes) {
    long warps = 0, lanes = 0;
    double near = 0;
    for (int z0 = 0; z0 < g.nz; z0 += t[2])
      for (int y0 = 0; y0 < g.ny; y0 += t[1])
        for (int x0 = 0; x0 < g.nx; x0 += t[0]) {
          float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
          int n = 0;
          for (int z = z0; z < std::min(g.nz, z0 + t[2]); ++z)
            for (int y = y0; y < std::min(g.ny, y0 + t[1]); ++y)
              for (int x = x0; x < std::min(g.nx, x0 + t[0]); ++x) {
                const std::size_t c = std::size_t(x) + std::size_t(g.nx) * (y + std::size_t(g.ny) * z);
                if (!holdsParticle(s.id[c], s.nReal)) continue;
                const float p[3] = {s.posp[c].x, s.posp[c].y, s.posp[c].z};
                for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
                ++n;
              }
          if (n == 0) continue;
          ++warps;
          lanes += n;
          near += double(countNear(b, real, lo, hi, reach));
        }
    std::printf("| %dx%dx%d | %ld | %.1f | %.0f | %.0f | %.2f |\n", t[0], t[1], t[2], warps, double(lanes) / warps,
                near / warps, near / warps, near / warps / own);
  }
  // The pair list's expiry by relative motion: per bin of the reach, the box of its real particles'
  // velocities; two particles within the support lie in the same or adjacent bins, and their relative
  // speed is at most the largest corner-to-corner span of their bins' boxes. Against the largest
  // speed twice (what the displacement test assumes, two particles moving apart at full speed), the
  // ratio is how much longer a list would last were its expiry the relative motion's.
  {
    const Bins vb = binParticles(real, reach);
    const std::size_t nb = vb.start.size() - 1;
    std::vector<std::array<float, 6>> box(nb, {1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f});
    std::vector<Vec4> vel;
    for (std::size_t c = 0; c < s.size(); ++c)
      if (holdsParticle(s.id[c], s.nReal)) vel.push_back(kindOf(s.id[c]) == ParticleKind::Fluid ? s.veld[c] : Vec4{});
    double vmax = 0;
    for (std::size_t k = 0; k < nb; ++k)
      for (std::uint32_t i = vb.start[k]; i < vb.start[k + 1]; ++i) {
        const Vec4& v = vel[vb.items[i]];
        const float c[3] = {v.x, v.y, v.z};
        for (int a = 0; a < 3; ++a) box[k][a] = std::min(box[k][a], c[a]), box[k][3 + a] = std::max(box[k][3 + a], c[a]);
        vmax = std::max(vmax, std::sqrt(double(v.x) * v.x + double(v.y) * v.y + double(v.z) * v.z));
      }
    double rel = 0;
    for (int z = 0; z < vb.n[2]; ++z)
      for (int y = 0; y < vb.n[1]; ++y)
        for (int x = 0; x < vb.n[0]; ++x) {
          const std::size_t k = std::size_t(x) + std::size_t(vb.n[0]) * (y + std::size_t(vb.n[1]) * z);
          if (vb.start[k] == vb.start[k + 1]) continue;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int X = x + dx, Y = y + dy, Z = z + dz;
                if (X < 0 || Y < 0 || Z < 0 || X >= vb.n[0] || Y >= vb.n[1] || Z >= vb.n[2]) continue;
                const std::size_t o = std::size_t(X) + std::size_t(vb.n[0]) * (Y + std::size_t(vb.n[1]) * Z);
                if (vb.start[o] == vb.start[o + 1]) continue;
                double b2 = 0;
                for (int a = 0; a < 3; ++a) {
                  const double m = std::max(box[k][3 + a] - box[o][a], box[o][3 + a] - box[k][a]);
                  b2 += m * m;
                }
                rel = std::max(rel, std::sqrt(b2));
              }
        }
    std::printf("largest speed %.3f m/s; largest relative speed bound over bins of the reach %.3f m/s: "
                "a list would last %.2f times as long\n", vmax, rel, 2 * vmax / std::max(rel, 1e-30));
  }
  MPI_Finalize();
  return 0;
}
