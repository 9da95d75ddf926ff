#include "relayout.hpp"

#include "grid_layout.hpp"
#include "recall.hpp"

namespace ngrid {

RelayoutChoice bestRelayout(const HostState& s, GridDims d, const std::vector<CellOffset>& stencil, float h,
                            int samples) {
  struct Candidate {
    const char* name;
    bool gridKeys;
    int order[3];
  };
  // Axis orders are listed slab axis first. World keys re-sort by position; grid keys keep the
  // particles' places in the old grid and let the passes finish the job.
  static const Candidate candidates[] = {
      {"world z,y,x", false, {2, 1, 0}}, {"world x,y,z", false, {0, 1, 2}}, {"world y,x,z", false, {1, 0, 2}},
      {"grid x,y,z", true, {0, 1, 2}},   {"grid x,z,y", true, {0, 2, 1}},   {"grid z,y,x", true, {2, 1, 0}}};
  RelayoutChoice best;
  best.recall = -1;
  for (const Candidate& c : candidates) {
    HostState t = s;
    placeByKeys(t, d, c.gridKeys, c.order);
    const double r = measureRecall(t, stencil, h, samples).recall;
    if (r > best.recall) {
      best.state = std::move(t);
      best.method = c.name;
      best.recall = r;
    }
  }
  return best;
}

}  // namespace ngrid
