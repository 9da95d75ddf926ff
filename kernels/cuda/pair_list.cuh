// The exact grid's pair list on the GPU (kernels/pair_list.hpp): built from the step's search
// (ExactGather's entries and bins) by a count, a scan over the groups of 32 cells and a fill; the
// interaction a thread per cell walking its list (warps read their 32 lists' slots coalesced), in
// the search's order at the build, as on the CPU (kernels/cpu_pair_list.cpp). Included by .cu files.
#pragma once
#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "device_support.cuh"
#include "kernels/pair_list.hpp"

namespace ngrid::cuda {

class PairListGpu {
 public:
  // The list of the cells of layers [k0, k1) of s, from the search (entries, bins) built on it,
  // queried with listSpec; two synchronisations (the total, for the allocation).
  void build(ConstStateView s, GridDims g, const SearchEntry* entries, const std::uint32_t* binStart,
             const ExactSearchSpec& listSpec, int k0, int k1, const SphParams& p, cudaStream_t st);
  // WCSPH: the interaction of the cells of layers [k0, k1) (within the list's) into res.
  void interact(ConstStateView src, Vec4* res, GridDims g, int k0, int k1, const SphParams& p, unsigned* maxima,
                cudaStream_t st);
  // The largest squared displacements of a real particle of the listed cells since the build and
  // since the prune (0 without an inner list); syncs.
  ListDisplacement2 displacement2(ConstStateView s, const SphParams& p, cudaStream_t st);
  // The inner list's skin (0: none; kernels/pair_list.hpp pruneCandidates) and the pairs' cutoff.
  void setInner(float innerSkin, float support) {
    innerSkin_ = innerSkin;
    support_ = support;
  }
  bool inner() const { return innerSkin_ > 0; }
  // The inner list from the list at the positions of s now (after the build, or the halo exchange): a
  // pass of its own; syncs.
  void prune(ConstStateView s, const SphParams& p, cudaStream_t st);
  // The inner list made anew at the next interaction: the prefetch walk walks the list and prunes the
  // inner list as it goes (the other walks prune first, prune()).
  void requestPrune() { prunePending_ = inner(); }
  PairListStats stats() const;  // syncs where a pruning walk's count is unread
  // gpu.list_walk: "prefetch" (listedInteractionCell<false>, the default: every listed neighbour through
  // the pair terms), "fused" (listedInteractionCell<true>: the neighbours beyond the support passed
  // over first) or "plain" (interactionCell).
  void setWalk(const std::string& walk);
  std::string walk() const { return walk_ == Walk::Plain ? "plain" : walk_ == Walk::Prefetch ? "prefetch" : "fused"; }
  // gpu.list_build: "warp" (kernels/cuda/warp_candidates.cuh, the default) or "thread" (forEachListCandidate).
  void setBuild(const std::string& build);
  std::string buildKind() const { return threadBuild_ ? "thread" : "warp"; }
  // gpu.list_room: the one-pass build's room, a fraction of each group's last width (0 to 4).
  void setRoom(double room);
  std::vector<Vec4> reference(cudaStream_t st) const;  // each listed cell's position at the build; syncs
  std::size_t deviceBytes() const;

 private:
  PairListView view() const { return {first_, start_.get(), count_.get(), slots_.get()}; }
  // What the interaction walks: the inner list where there is one, else the list.
  PairListView walkView() const {
    return inner() ? PairListView{first_, start_.get(), innerCount_.get(), innerSlots_.get()} : view();
  }
  // The first build (and one after the groups changed): a count, the groups' starts, a fill.
  void buildCounted(ConstStateView s, std::size_t groups, const SearchEntry* entries, const std::uint32_t* binStart,
                    const ExactSearchSpec& listSpec, const SphParams& p, cudaStream_t st);
  // Throws where a fill found another number of candidates than the list holds for a cell (syncs).
  void requireFilledAsCounted(cudaStream_t st);
  // The fill alone into each group's last width and some room (the search once instead of twice);
  // groups where a cell found more candidates than its room move past the others and fill again.
  void buildOnePass(ConstStateView s, std::size_t groups, const SearchEntry* entries, const std::uint32_t* binStart,
                    const ExactSearchSpec& listSpec, const SphParams& p, cudaStream_t st);

  std::size_t first_ = 0, cells_ = 0;
  long long candidates_ = 0;
  long long relocations_ = 0;  // one-pass builds that moved overflowing groups and filled them again
  std::size_t widthsFor_ = 0, widthsFirst_ = 0;  // the groups (and first cell) widths_ holds a build's widths for
  enum class Walk { Fused, Prefetch, Plain };
  Walk walk_ = Walk::Prefetch;
  bool threadBuild_ = false;
  std::uint32_t nx_ = 1;  // the grid's cells per row (the warp search's rows)
  float room_ = 0.125f;
  void allocateInner();
  float innerSkin_ = 0, support_ = 0;
  bool prunePending_ = false;
  mutable bool innerTotalUnread_ = false;  // innerTotal_ holds a pruning walk's count, not yet read
  mutable long long innerCandidates_ = 0;
  cudaStream_t lastStream_ = nullptr;
  DeviceArray<std::uint32_t> innerCount_;  // per cell, the inner list's
  DeviceArray<std::uint32_t> innerSlots_;  // the inner list's candidates, in the list's slots
  DeviceArray<Vec4> innerRef_;             // per cell, its position at the prune
  DeviceArray<unsigned long long> innerTotal_;  // the last prune's candidates (its own: a build reuses total_)
  DeviceArray<std::uint64_t> start_;       // per group, the total at [groups]
  DeviceArray<std::uint64_t> widths_;      // per group, 32 times its longest list
  DeviceArray<std::uint64_t> caps_;        // per group, the one-pass build's slots
  DeviceArray<unsigned> overflow_;         // the one-pass build: a cell had more candidates than room
  DeviceArray<std::uint64_t> need_, at_;   // the one-pass build: overflowing groups' slots, and where they go
  DeviceArray<std::uint32_t> count_;       // per cell
  DeviceArray<std::uint32_t> slots_;       // the candidates
  DeviceArray<Vec4> ref_;                  // per cell, its position at the build
  DeviceArray<unsigned long long> total_;  // the build's candidates
  DeviceArray<unsigned> worst_;            // the displacement's maximum (float bits)
  DeviceArray<BadFlags> bad_;              // a cell whose fill found other candidates than its count
  DeviceArray<unsigned char> scanTemp_;
};

}  // namespace ngrid::cuda
