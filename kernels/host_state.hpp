// The particle state on the host, in grid order (neighbourhood grid) or in any order (particle sets).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "kernels/excluded.hpp"
#include "kernels/particle_state.hpp"

namespace ngrid {

struct HostState {
  GridDims dims;                  // for the neighbourhood grid: cells = posp.size()
  std::vector<Vec4> posp, veld;   // (x, y, z, pressure), (vx, vy, vz, density)
  std::vector<std::uint32_t> id;  // particle codes (kernels/particle_code.hpp): kind and id; ids >= nReal are fillers
  // The model's memory of the step before, per cell (WCSPH's Verlet: velocity and density of step
  // n - 1), kept when withPrev; it travels with its particle wherever the particle goes.
  std::vector<Vec4> prev;
  bool withPrev = false;
  // The exact grid's pair list (kernels/pair_list.hpp): each cell's position when the list was last
  // built, so that the list is built again exactly as it was (a checkpoint, a re-cut of the slabs).
  // Empty when none travels; only fetches that ask for it fill it, and no re-layout keeps it.
  std::vector<Vec4> listRef;
  std::uint32_t nReal = 0;
  std::uint32_t nBound = 0;       // of the real particles, how many are of kind ParticleKind::Boundary

  std::size_t size() const { return posp.size(); }
  std::uint32_t nFluid() const { return nReal - nBound; }
  void resize(std::size_t n) {
    posp.resize(n);
    veld.resize(n);
    id.resize(n);
    prev.resize(withPrev ? n : 0);
  }
  // The same fields as `o` (dims, counts, whether it keeps prev), no cells.
  void shapeLike(const HostState& o) {
    dims = o.dims;
    nReal = o.nReal;
    nBound = o.nBound;
    withPrev = o.withPrev;
  }
  // Cell `to` of this state becomes cell `from` of `o` (every field).
  void copyCell(std::size_t to, const HostState& o, std::size_t from) {
    posp[to] = o.posp[from];
    veld[to] = o.veld[from];
    id[to] = o.id[from];
    if (withPrev) prev[to] = o.prev[from];
  }
  void pushCell(const HostState& o, std::size_t from) {
    posp.push_back(o.posp[from]);
    veld.push_back(o.veld[from]);
    id.push_back(o.id[from]);
    if (withPrev) prev.push_back(o.prev[from]);
  }
  StateView view() { return {posp.data(), veld.data(), id.data(), withPrev ? prev.data() : nullptr}; }
  ConstStateView cview() const { return {posp.data(), veld.data(), id.data(), withPrev ? prev.data() : nullptr}; }
};

// The real particles of s (holdsParticle: those in the run and the excluded ones) in their
// order, with no grid: what the comparator keeps of the state it is given.
inline HostState realParticles(const HostState& s) {
  HostState real;
  real.shapeLike(s);
  real.dims = GridDims{};
  for (std::size_t c = 0; c < s.size(); ++c)
    if (holdsParticle(s.id[c], s.nReal)) real.pushCell(s, c);
  return real;
}

}  // namespace ngrid
