// The CUDA implementations of NgridBackend and UniformBackend: the CPU backend's semantics
// (kernels/cpu_backend.cpp), with the state resident on one device.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "cuda_backend.hpp"
#include "device_support.cuh"
#include "exact_search.cuh"
#include "pair_list.cuh"
#include "placement.cuh"
#include "gather.cuh"
#include "mdbc_steps.cuh"
#include "kernels/sort_keys.hpp"
#include "sort_lines.cuh"
#include "state_sums.cuh"
#include "uniform_search.cuh"
#include "wcsph_steps.cuh"

namespace ngrid::cuda {
namespace {

class Stream {
 public:
  Stream() { NGRID_CUDA_CHECK(cudaStreamCreateWithFlags(&s_, cudaStreamNonBlocking)); }
  ~Stream() {
    if (s_) cudaStreamDestroy(s_);
  }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;
  cudaStream_t get() const { return s_; }

 private:
  cudaStream_t s_ = nullptr;
};

std::size_t layerCells(GridDims d) { return std::size_t(d.nx) * std::size_t(d.ny); }

// The backend's queue for the halo transports (kernels/backend.hpp DeviceQueue): its work stream,
// and a copy stream of its own for host -> device copies into halo layers, which the work stream
// waits for (an event) only at joinCopies(), so that they overlap the interior layers' kernels.
class Queue final : public DeviceQueue {
 public:
  Queue(int device, cudaStream_t work) : device_(device), work_(work) {
    DeviceScope on(device_);
    NGRID_CUDA_CHECK(cudaEventCreateWithFlags(&copied_, cudaEventDisableTiming));
  }
  ~Queue() override {
    cudaSetDevice(device_);
    if (copied_) cudaEventDestroy(copied_);
  }
  Queue(const Queue&) = delete;
  Queue& operator=(const Queue&) = delete;

  int device() const override { return device_; }
  void* stream() const override { return work_; }
  void* allocHost(std::size_t bytes, const char* what) override {
    DeviceScope on(device_);
    void* p = nullptr;
    const cudaError_t e = cudaMallocHost(&p, bytes ? bytes : 1);
    if (e != cudaSuccess) {
      cudaGetLastError();
      throw CudaError(e, "CUDA backend: cudaMallocHost of " + std::to_string(bytes) + " bytes of page-locked host "
                             "memory for " + what + " failed: " + cudaGetErrorString(e));
    }
    return p;
  }
  void freeHost(void* p) noexcept override {
    if (p) cudaFreeHost(p);
  }
  void toHost(void* host, const void* device, std::size_t bytes) override {
    if (!bytes) return;
    DeviceScope on(device_);
    NGRID_CUDA_CHECK(cudaMemcpyAsync(host, device, bytes, cudaMemcpyDeviceToHost, work_));
  }
  void toDevice(void* device, const void* host, std::size_t bytes) override {
    if (!bytes) return;
    DeviceScope on(device_);
    NGRID_CUDA_CHECK(cudaMemcpyAsync(device, host, bytes, cudaMemcpyHostToDevice, copy_.get()));
    pending_ = true;
  }
  void joinCopies() override {
    if (!pending_) return;
    DeviceScope on(device_);
    NGRID_CUDA_CHECK(cudaEventRecord(copied_, copy_.get()));
    NGRID_CUDA_CHECK(cudaStreamWaitEvent(work_, copied_, 0));
    pending_ = false;
  }
  void synchronize() override {
    DeviceScope on(device_);
    NGRID_CUDA_CHECK(cudaStreamSynchronize(copy_.get()));
    NGRID_CUDA_CHECK(cudaStreamSynchronize(work_));
    pending_ = false;
  }

 private:
  int device_;
  cudaStream_t work_;
  Stream copy_;
  cudaEvent_t copied_ = nullptr;
  bool pending_ = false;
};

// Sets *flag where a pillar's cell of layer k + 1 (at lo + layer) precedes its cell of layer k.
__global__ void markLayersOutOfOrder(const Vec4* posp, const std::uint32_t* id, std::size_t lo, std::size_t layer,
                                     int* flag) {
  const std::size_t c = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c >= layer) return;
  const std::size_t a = lo + c, b = a + layer;
  if (keyLess(posp[b].z, id[b], posp[a].z, id[a])) *flag = 1;
}

// (low, high) z of the non-filler cells of layer k0 + blockIdx.x into out[2 blockIdx.x ..]: a block a
// layer, a fixed tree of min and max (exact, so the order does not matter).
__global__ void layerExtentsKernel(const Vec4* posp, std::size_t layer, int k0, float* out) {
  __shared__ float lo[256], hi[256];
  const float inf = __int_as_float(0x7f800000);
  float l = inf, h = -inf;
  const std::size_t base = layer * std::size_t(k0 + int(blockIdx.x));
  for (std::size_t c = threadIdx.x; c < layer; c += blockDim.x) {
    const float z = posp[base + c].z;
    if (z < inf) {
      l = fminf(l, z);
      h = fmaxf(h, z);
    }
  }
  lo[threadIdx.x] = l;
  hi[threadIdx.x] = h;
  __syncthreads();
  for (unsigned s = blockDim.x / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) {
      lo[threadIdx.x] = fminf(lo[threadIdx.x], lo[threadIdx.x + s]);
      hi[threadIdx.x] = fmaxf(hi[threadIdx.x], hi[threadIdx.x + s]);
    }
    __syncthreads();
  }
  if (threadIdx.x == 0) {
    out[2 * blockIdx.x] = lo[0];
    out[2 * blockIdx.x + 1] = hi[0];
  }
}

// What both backends hold on their device: a stream, the stage timer on it, the state in buffers A
// and B, the sticky bad-cell flag of the forces and the integration, the time step's maxima and the
// probes' sums, with the members of NgridBackend and UniformBackend that use only these. WCSPH's
// Verlet memory: in buffer B's veld where prevInB (the neighbourhood grid: no memory beyond the two
// buffers), else in arrays of its own beside each buffer (the comparator, whose build sorts A into B).
// Each backend's destructor makes its device current, so that its own arrays are freed there, and
// the base's after them.
template <class Interface>
class OnDevice : public Interface {
 public:
  OnDevice(int device, bool prevInB) : dev_(openDevice(device)), prevInB_(prevInB) {
    DeviceScope on(dev_.index);
    timer_.setStream(stream_.get());
    bad_.allocate(1, "bad-cell flag");
    resetBadFlags(bad_.get(), stream_.get());
    maxima_.allocate();
    maxima_.reset(stream_.get());
  }

  long long firstBadCell() override {
    DeviceScope on(dev_.index);
    return readBadCell(bad_.get(), stream_.get());
  }
  StepMaxima takeMaxima() override {
    DeviceScope on(dev_.index);
    return maxima_.take(stream_.get());
  }
  void stageBegin(Stage s) override {
    DeviceScope on(dev_.index);
    timer_.begin(s);
  }
  void stageEnd(Stage s) override {
    DeviceScope on(dev_.index);
    timer_.end(s);
  }
  StageTimes takeTimes() override {
    DeviceScope on(dev_.index);
    return timer_.take();
  }

 protected:
  // Buffers A and B for n particles (with prevArrays a Verlet memory each), reallocated only when
  // smaller or of the other kind. The out-of-memory message says `what` and perParticle (the bytes
  // per particle of all that is allocated with them); `name` names each buffer.
  void reserveBuffers(std::size_t n, bool prevArrays, const char* what, std::size_t perParticle,
                      const std::string& name) {
    if (a_.size() >= n && (prevArrays ? a_.prev.size() >= n : a_.prev.size() == 0)) return;
    a_.release();
    b_.release();
    ensureFits(dev_.index, what, n, perParticle, n * perParticle);
    a_.allocate(n, (name + " (buffer A)").c_str(), prevArrays);
    b_.allocate(n, (name + " (buffer B)").c_str(), prevArrays);
  }

  // Buffer A as the state of the step, the Verlet memory included when the state keeps one.
  StateView stateA() const {
    StateView v = a_.view();
    if (withPrev_ && prevInB_) v.prev = b_.veld.get();
    return v;
  }

  // The first n entries of s into both buffers (the Verlet memory where it is kept); no bad cell yet,
  // the bad-flag calls counted from 1 again, and no maxima.
  void loadBuffers(const HostState& s, std::size_t n) {
    nReal_ = s.nReal;
    nBound_ = s.nBound;
    withPrev_ = s.withPrev;
    upload(s, 0, b_.view(), 0, n, stream_.get());
    upload(s, 0, stateA(), 0, n, stream_.get());
    resetBadFlags(bad_.get(), stream_.get());
    maxima_.reset(stream_.get());
    call_ = 0;
  }

  // The first n entries of A (and the Verlet memory), as a state of grid dims.
  void fetchA(HostState& s, GridDims dims, std::size_t n) {
    DeviceScope on(dev_.index);
    s.dims = dims;
    s.nReal = nReal_;
    s.nBound = nBound_;
    s.withPrev = withPrev_;
    s.resize(n);
    download(constView(stateA()), 0, s, 0, n, stream_.get());
  }

  // The bytes of what this base holds beyond the two buffers.
  std::size_t baseBytes() const {
    return bad_.bytes() + maxima_.bytes() + probes_.deviceBytes() + sums_.deviceBytes();
  }

  DeviceInfo dev_;
  Stream stream_;
  StageTimer timer_;
  DeviceState a_, b_;
  std::uint32_t nReal_ = 0, nBound_ = 0;
  bool withPrev_ = false;
  bool prevInB_;
  DeviceArray<BadFlags> bad_;
  DeviceMaxima maxima_;
  ProbeSums probes_;
  StateSumsGpu sums_;  // an output's diagnostics
  int call_ = 0;
};

class CudaNgrid final : public OnDevice<NgridBackend> {
 public:
  CudaNgrid(int device, const GpuTuning& t) : OnDevice(device, true), queue_(dev_.index, stream_.get()) {
    DeviceScope on(dev_.index);
    sorter_.configure(dev_, t);
    gather_.configure(dev_, t);
    exact_.configure(dev_, t.gather, t.exactKernel);
    list_.setWalk(t.listWalk);
    list_.setBuild(t.listBuild);
    list_.setRoom(t.listRoom);
    placeOnDevice_ = t.placeOnDevice;
    order_.allocate(1, "the cross-rank check's flag");
  }
  ~CudaNgrid() override { cudaSetDevice(dev_.index); }

  std::string device() const override {
    std::string what = exactOn_ ? exact_.describe() : gather_.describe();
    if (exactOn_ && search_.listSkin > 0)
      what = "exact grid, pair list (skin " + std::to_string(search_.listSkin).substr(0, 4) +
             (search_.listInnerSkin > 0 ? ", inner " + std::to_string(search_.listInnerSkin).substr(0, 4) : "") + "), built a " +
             list_.buildKind() + " at a time, walked a thread per cell, " + list_.walk() + " walk";
    return dev_.describe(("ngrid: " + what).c_str());
  }

  using NgridBackend::setParams;
  void setParams(const SphParams& p, const GridSearch& search) override {
    DeviceScope on(dev_.index);
    p_ = p;
    exactOn_ = search.kind == NeighbourSearch::Grid;
    search_ = search;
    if (exactOn_) exact_.setSpec(search.exact);
    else gather_.setStencil(search.stencil);
  }

  void prepareSearch() override {
    if (!exactOn_) return;
    if (listBuilt_ && !mdbcNeedsSearch()) return;  // a built list stands for the search
    DeviceScope on(dev_.index);
    exact_.build(constView(stateA()), dims_, p_, stream_.get());
    // mDBC: every boundary particle held, from its ghost node (as the CPU's prepareSearch).
    if (mdbc_.on() && mdbc_.correction) mdbcDensities(stateA(), dims_.cells(), mdbc_.get(), p_, candidates(), stream_.get());
  }
  void setBoundaryGhosts(const std::vector<Vec4>& ghosts) override {
    if (!exactOn_) unsupportedFeature(device() + " with the paper's stencil", "mDBC walls (boundary.model = \"mdbc\")");
    DeviceScope on(dev_.index);
    mdbc_.set(ghosts, stream_.get());
  }
  void setMdbcCorrection(bool on) override { mdbc_.correction = on; }

  void buildPairList(int k0, int k1) override {
    if (!exactOn_ || !(search_.listSkin > 0)) throw std::logic_error("CUDA backend: a pair list without grid.list_skin");
    DeviceScope on(dev_.index);
    checkLayers("buildPairList", k0, k1);
    list_.build(constView(stateA()), dims_, exact_.sortedEntries(), exact_.binStarts(), search_.list, k0, k1, p_,
                stream_.get());
    list_.setInner(search_.listInnerSkin, p_.h);
    listBuilt_ = true;
    list_.requestPrune();  // at the interaction that follows
  }
  void prunePairList() override {
    if (!listBuilt_ || !list_.inner()) throw std::logic_error("CUDA backend: a prune without an inner pair list");
    list_.requestPrune();
  }
  bool pairListBuilt() const override { return listBuilt_; }
  ListDisplacement2 pairListDisplacement2() override {
    if (!listBuilt_) throw std::logic_error("CUDA backend: the displacement of a pair list not built");
    DeviceScope on(dev_.index);
    return list_.displacement2(constView(stateA()), p_, stream_.get());
  }
  PairListStats pairListStats() const override { return list_.stats(); }
  std::vector<Vec4> pairListReference() override {
    if (!listBuilt_) throw std::logic_error("CUDA backend: the reference of a pair list not built");
    DeviceScope on(dev_.index);
    return list_.reference(stream_.get());
  }

  void load(const HostState& s) override {
    DeviceScope on(dev_.index);
    const std::size_t n = s.size();
    if (n != s.dims.cells() || s.veld.size() != n || s.id.size() != n)
      throw std::logic_error("CUDA backend: load() needs one particle per cell of the grid " +
                             std::to_string(s.dims.nx) + " x " + std::to_string(s.dims.ny) + " x " +
                             std::to_string(s.dims.nz) + ", got " + std::to_string(n));
    reserveBuffers(n, false, "the neighbourhood grid state (buffers A and B)", ngridBytesPerCell(),
                   "the particle state");
    listBuilt_ = false;
    dims_ = s.dims;
    loadBuffers(s, n);
  }

  void fetch(HostState& s) override { fetchA(s, dims_, dims_.cells()); }

  bool placesInGrid() const override { return placeOnDevice_; }
  bool placeInGrid(GridDims to) override {
    // Declined where the new grid outgrows the buffers (their reallocation would drop the state) or
    // the placement's scratch (about 90 bytes a cell while it runs, beside everything else) does not
    // fit: the caller then re-lays on the host, which holds the state meanwhile.
    if (!placeOnDevice_ || to.cells() > a_.size()) return false;
    DeviceScope on(dev_.index);
    const cudaStream_t st = stream_.get();
    DevicePlacement place;
    try {
      place.gather(constView(stateA()), dims_.cells(), nReal_, to.cells(), withPrev_, st);
    } catch (const CudaError& e) {
      if (e.code() != cudaErrorMemoryAllocation) throw;
      return false;
    }
    // From here the state is the placement's copy: the buffers are kept (to fits them), A laid.
    listBuilt_ = false;
    dims_ = to;
    place.lay(to, stateA(), st);
    resetBadFlags(bad_.get(), st);
    maxima_.reset(st);
    call_ = 0;
    // placeByKeys' rounds of line sorts, until a round would move nothing. (The fast build's sorts
    // compare denormal keys as zero, the host's do not: there the two may order a denormal
    // coordinate beside a zero differently; the reproducible build compares as the host.)
    for (int rounds = 0; !linesSorted(constView(stateA()), dims_, order_.get(), st); ++rounds) {
      if (rounds >= 10000) throw std::runtime_error("grid: placement did not settle in 10000 rounds");
      for (int axis = 0; axis < 3; ++axis) sorter_.sort(stateA(), dims_, axis, 0, dims_.nz, st);
    }
    // B as loadBuffers leaves it (B loaded, then A with its Verlet memory in B's velocities).
    const std::size_t n = to.cells();
    NGRID_CUDA_CHECK(cudaMemcpyAsync(b_.posp.get(), a_.posp.get(), n * sizeof(Vec4), cudaMemcpyDeviceToDevice, st));
    NGRID_CUDA_CHECK(cudaMemcpyAsync(b_.id.get(), a_.id.get(), n * sizeof(std::uint32_t), cudaMemcpyDeviceToDevice, st));
    if (!withPrev_)
      NGRID_CUDA_CHECK(cudaMemcpyAsync(b_.veld.get(), a_.veld.get(), n * sizeof(Vec4), cudaMemcpyDeviceToDevice, st));
    NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
    return true;
  }
  std::size_t activeExtents(float lo[3], float hi[3]) override {
    DeviceScope on(dev_.index);
    return cuda::activeExtents(constView(stateA()), dims_.cells(), nReal_, lo, hi, stream_.get());
  }

  void sortLines(int axis, int k0, int k1) override {
    DeviceScope on(dev_.index);
    listBuilt_ = false;  // the cells the list names move
    sorter_.sort(stateA(), dims_, axis, k0, k1, stream_.get());
  }

  void density(int k0, int k1) override {
    DeviceScope on(dev_.index);
    checkLayers("density", k0, k1);
    if (exactOn_) return exact_.density(a_.cview(), b_.view(), dims_, k0, k1, p_, stream_.get());
    gather_.density(a_.cview(), b_.view(), dims_, k0, k1, p_, stream_.get());
  }

  void forces(int k0, int k1) override {
    DeviceScope on(dev_.index);
    checkLayers("forces", k0, k1);
    if (exactOn_) return exact_.forces(b_.cview(), a_.view(), dims_, k0, k1, p_, bad_.get(), ++call_, stream_.get());
    gather_.forces(b_.cview(), a_.view(), dims_, k0, k1, p_, bad_.get(), ++call_, stream_.get());
  }

  // WCSPH: the interaction reads A and writes its results into B's posp; the integration updates A and
  // the Verlet memory (B's veld) in place.
  void interact(int k0, int k1) override {
    DeviceScope on(dev_.index);
    checkLayers("interact", k0, k1);
    if (noPenetration()) {
      // mDBC keeps the exact search built at every interaction (prepareSearch), list or not.
      const std::size_t layer = layerCells(dims_);
      noPenetrationShifts(constView(stateA()), layer * std::size_t(k0), layer * std::size_t(k1), mdbc_.get(), p_,
                          candidates(), mdbc_.shifts(dims_.cells()), stream_.get());
    }
    if (listBuilt_) return list_.interact(a_.cview(), b_.posp.get(), dims_, k0, k1, p_, maxima_.get(), stream_.get());
    if (exactOn_) return exact_.interact(a_.cview(), b_.posp.get(), dims_, k0, k1, p_, maxima_.get(), stream_.get());
    gather_.interact(a_.cview(), b_.posp.get(), dims_, k0, k1, p_, maxima_.get(), stream_.get());
  }

  void integrate(int k0, int k1, const VerletStep& step) override {
    DeviceScope on(dev_.index);
    if (!withPrev_) throw std::logic_error("CUDA backend: integrate() needs the Verlet memory (a WCSPH state)");
    checkLayers("integrate", k0, k1);
    const std::size_t layer = layerCells(dims_);
    integrateCells(stateA(), b_.posp.get(), layer * std::size_t(k0), layer * std::size_t(k1), step, p_, bad_.get(),
                   ++call_, stream_.get(), noPenetration() ? mdbc_.shifts(dims_.cells()) : nullptr);
  }
  // The symplectic stages keep (v^n, rho^n) where the Verlet scheme keeps its memory.
  void integrateSymplectic(int k0, int k1, const SymplecticStage& stage) override {
    DeviceScope on(dev_.index);
    if (!withPrev_) throw std::logic_error("CUDA backend: integrateSymplectic() needs the particles' memory (a WCSPH state)");
    checkLayers("integrateSymplectic", k0, k1);
    const std::size_t layer = layerCells(dims_);
    integrateSymplecticCells(stateA(), b_.posp.get(), layer * std::size_t(k0), layer * std::size_t(k1), stage, p_,
                             bad_.get(), ++call_, stream_.get(), noPenetration() ? mdbc_.shifts(dims_.cells()) : nullptr);
  }

  std::vector<double> probeSums(const std::vector<ProbePoint>& probes, int k0, int k1) override {
    DeviceScope on(dev_.index);
    checkLayers("probeSums", k0, k1);
    const std::size_t layer = layerCells(dims_);
    return probes_.run(a_.cview(), layer * std::size_t(k0), layer * std::size_t(k1), probes, p_, stream_.get());
  }
  StateSums stateSums(const WallPlanes& walls, int k0, int k1) override {
    DeviceScope on(dev_.index);
    checkLayers("stateSums", k0, k1);
    const std::size_t layer = layerCells(dims_);
    return sums_.run(a_.cview(), layer * std::size_t(k0), layer * std::size_t(k1), walls, p_, stream_.get());
  }

  // Buffer A with the Verlet memory when out.withPrev (and the state keeps one), as on the CPU. For
  // WCSPH, buffer B holds the interaction's results in posp and the Verlet memory in veld.
  void getLayers(Buffer b, int k0, int nk, HostState& out) override {
    DeviceScope on(dev_.index);
    checkLayers("getLayers", k0, k0 + nk);
    const std::size_t layer = layerCells(dims_), n = layer * std::size_t(nk);
    out.resize(n);
    download(constView(b == Buffer::A ? stateA() : b_.view()), layer * std::size_t(k0), out, 0, n, stream_.get());
  }

  std::vector<Vec4> samplePositions(std::size_t stride) override {
    DeviceScope on(dev_.index);
    if (stride == 0) throw std::invalid_argument("samplePositions: stride must be >= 1");
    const std::size_t cells = dims_.cells(), count = (cells + stride - 1) / stride;
    std::vector<Vec4> out(count);
    if (count) {
      NGRID_CUDA_CHECK(cudaMemcpy2DAsync(out.data(), sizeof(Vec4), a_.posp.get(), stride * sizeof(Vec4), sizeof(Vec4),
                                         count, cudaMemcpyDeviceToHost, stream_.get()));
      NGRID_CUDA_CHECK(cudaStreamSynchronize(stream_.get()));
    }
    return out;
  }

  void setLayers(Buffer b, int k0, int nk, const HostState& in) override {
    DeviceScope on(dev_.index);
    checkLayers("setLayers", k0, k0 + nk);
    const std::size_t layer = layerCells(dims_), n = layer * std::size_t(nk);
    if (in.size() < n) throw std::logic_error("setLayers: short buffer");
    upload(in, 0, b == Buffer::A ? stateA() : b_.view(), layer * std::size_t(k0), n, stream_.get());
  }

  // Views straight into the state's arrays; A's Verlet memory is buffer B's veld (stateA()).
  LayerView layers(Buffer b, Field f, int k0, int nk) override {
    checkLayers("layers", k0, k0 + nk);
    const std::size_t layer = layerCells(dims_), off = layer * std::size_t(k0), n = layer * std::size_t(nk);
    const StateView v = b == Buffer::A ? stateA() : b_.view();
    switch (f) {
      case Field::Posp: return {v.posp + off, n * sizeof(Vec4)};
      case Field::Veld: return {v.veld + off, n * sizeof(Vec4)};
      case Field::Id: return {v.id + off, n * sizeof(std::uint32_t)};
      case Field::Prev:
        if (b != Buffer::A || !v.prev) throw std::logic_error("layers: no Verlet memory in this buffer");
        return {v.prev + off, n * sizeof(Vec4)};
    }
    throw std::logic_error("layers: unknown field");
  }

  DeviceQueue* deviceQueue() override { return &queue_; }

  bool layersInOrder(int k) override {
    DeviceScope on(dev_.index);
    if (k < 0 || k + 1 >= dims_.nz)
      throw std::invalid_argument("layersInOrder: layers " + std::to_string(k) + " and " + std::to_string(k + 1) +
                                  " are not both in the grid's " + std::to_string(dims_.nz));
    const std::size_t layer = layerCells(dims_);
    int flag = 0;
    NGRID_CUDA_CHECK(cudaMemsetAsync(order_.get(), 0, sizeof(int), stream_.get()));
    if (layer) {
      markLayersOutOfOrder<<<blocksFor(layer, 256), 256, 0, stream_.get()>>>(a_.posp.get(), a_.id.get(),
                                                                              layer * std::size_t(k), layer,
                                                                              order_.get());
      NGRID_CUDA_CHECK_LAUNCH("markLayersOutOfOrder");
    }
    NGRID_CUDA_CHECK(cudaMemcpyAsync(&flag, order_.get(), sizeof(int), cudaMemcpyDeviceToHost, stream_.get()));
    NGRID_CUDA_CHECK(cudaStreamSynchronize(stream_.get()));
    return flag == 0;
  }

  std::vector<float> layerExtents(int k0, int k1) override {
    DeviceScope on(dev_.index);
    checkLayers("layerExtents", k0, k1);
    std::vector<float> out(2 * std::size_t(std::max(0, k1 - k0)));
    if (out.empty()) return out;
    if (extents_.size() < out.size()) extents_.allocate(out.size(), "the layers' extents");
    layerExtentsKernel<<<unsigned(k1 - k0), 256, 0, stream_.get()>>>(a_.posp.get(), layerCells(dims_), k0,
                                                                       extents_.get());
    NGRID_CUDA_CHECK_LAUNCH("layerExtentsKernel");
    NGRID_CUDA_CHECK(cudaMemcpyAsync(out.data(), extents_.get(), out.size() * sizeof(float), cudaMemcpyDeviceToHost,
                                     stream_.get()));
    NGRID_CUDA_CHECK(cudaStreamSynchronize(stream_.get()));
    return out;
  }

  std::size_t deviceBytes() const override {
    return a_.bytes() + b_.bytes() + sorter_.scratchBytes() + (exactOn_ ? exact_.deviceBytes() + list_.deviceBytes() : gather_.deviceBytes()) +
           baseBytes() + order_.bytes() + mdbc_.deviceBytes();
  }

  void synchronize() override {
    DeviceScope on(dev_.index);
    NGRID_CUDA_CHECK(cudaStreamSynchronize(stream_.get()));
  }

 private:
  void checkLayers(const char* what, int k0, int k1) const {
    if (k0 < 0 || k1 > dims_.nz || k0 > k1)
      throw std::invalid_argument(std::string(what) + ": layers [" + std::to_string(k0) + ", " + std::to_string(k1) +
                                  ") outside the grid's " + std::to_string(dims_.nz));
  }

  ExactCandidates candidates() const { return {exact_.spec(), exact_.sortedEntries(), exact_.binStarts()}; }
  bool noPenetration() const { return p_.mdbcNoPenetration && mdbc_.on() && exactOn_; }
  // As the CPU's: whether this interaction's mDBC work searches around points.
  bool mdbcNeedsSearch() const { return mdbc_.on() && (mdbc_.correction || noPenetration()); }

  Queue queue_;
  LineSorter sorter_;
  DeviceGhosts mdbc_;
  bool placeOnDevice_ = true;  // GpuTuning::placeOnDevice
  GridGather gather_;
  ExactGather exact_;
  bool exactOn_ = false;
  GridSearch search_;
  PairListGpu list_;
  bool listBuilt_ = false;
  DeviceArray<float> extents_;
  SphParams p_{};
  GridDims dims_;
  DeviceArray<int> order_;
};

class CudaUniform final : public OnDevice<UniformBackend> {
 public:
  explicit CudaUniform(int device) : OnDevice(device, false) {}
  ~CudaUniform() override { cudaSetDevice(dev_.index); }

  std::string device() const override { return dev_.describe("uniform grid comparator"); }

  void setParams(const SphParams& p, const UniformGridSpec& u) override {
    DeviceScope on(dev_.index);
    p_ = p;
    search_.setGrid(u);
  }

  // As the CPU comparator: the real particles of s, in their order; WCSPH adds a Verlet memory to
  // each buffer and an array of interaction results.
  void load(const HostState& s) override {
    DeviceScope on(dev_.index);
    const HostState real = realParticles(s);
    const std::size_t n = real.size();
    const std::size_t perParticle = 2 * kBytesPerParticleBuffer + UniformSearch::bytesPerParticle() +
                                    (real.withPrev ? 3 * sizeof(Vec4) : 0);
    reserveBuffers(n, real.withPrev, "the comparator's state and sort arrays", perParticle, "the comparator state");
    search_.reserve(n);
    if (!real.withPrev) res_.release();
    else if (res_.size() < n) res_.allocate(n, "the comparator's interaction results");
    n_ = n;
    loadBuffers(real, n);
  }

  void fetch(HostState& s) override { fetchA(s, GridDims{}, n_); }

  // Mueller: build: A -> B (sorted); density: B -> A; forces: A -> B; then B becomes the current state.
  void build() override {
    DeviceScope on(dev_.index);
    search_.build(a_.cview(), b_.view(), n_, stream_.get());
  }
  void density() override {
    DeviceScope on(dev_.index);
    search_.density(b_.cview(), a_.view(), n_, p_, stream_.get());
  }
  void forces() override {
    DeviceScope on(dev_.index);
    search_.forces(a_.cview(), b_.view(), n_, p_, bad_.get(), ++call_, stream_.get());
    std::swap(a_, b_);
  }
  // WCSPH: build: A -> B (sorted, the Verlet memory with it); interact: B -> results; integrate: B in
  // place; then B becomes the current state.
  void interact() override {
    DeviceScope on(dev_.index);
    if (!withPrev_) throw std::logic_error("CUDA comparator: interact() needs a WCSPH state (one with the Verlet memory)");
    // mDBC: the boundary densities, then the penetration shifts, before the interaction (as the CPU's).
    if (mdbc_.on() && mdbc_.correction) mdbcDensities(b_.view(), n_, mdbc_.get(), p_, candidates(), stream_.get());
    if (noPenetration())
      noPenetrationShifts(b_.cview(), 0, n_, mdbc_.get(), p_, candidates(), mdbc_.shifts(n_), stream_.get());
    search_.interact(b_.cview(), res_.get(), n_, p_, maxima_.get(), stream_.get());
  }
  void integrate(const VerletStep& step) override {
    DeviceScope on(dev_.index);
    if (!withPrev_) throw std::logic_error("CUDA comparator: integrate() needs the Verlet memory (a WCSPH state)");
    integrateCells(b_.view(), res_.get(), 0, n_, step, p_, bad_.get(), ++call_, stream_.get(),
                   noPenetration() ? mdbc_.shifts(n_) : nullptr);
    std::swap(a_, b_);
  }
  void integrateSymplectic(const SymplecticStage& stage) override {
    DeviceScope on(dev_.index);
    if (!withPrev_) throw std::logic_error("CUDA comparator: integrateSymplectic() needs the particles' memory (a WCSPH state)");
    integrateSymplecticCells(b_.view(), res_.get(), 0, n_, stage, p_, bad_.get(), ++call_, stream_.get(),
                             noPenetration() ? mdbc_.shifts(n_) : nullptr);
    std::swap(a_, b_);
  }
  std::vector<double> probeSums(const std::vector<ProbePoint>& probes) override {
    DeviceScope on(dev_.index);
    return probes_.run(a_.cview(), 0, n_, probes, p_, stream_.get());
  }
  StateSums stateSums(const WallPlanes& walls) override {
    DeviceScope on(dev_.index);
    return sums_.run(a_.cview(), 0, n_, walls, p_, stream_.get());
  }

  void setBoundaryGhosts(const std::vector<Vec4>& ghosts) override {
    DeviceScope on(dev_.index);
    mdbc_.set(ghosts, stream_.get());
  }
  void setMdbcCorrection(bool on) override { mdbc_.correction = on; }

  std::size_t deviceBytes() const override {
    return a_.bytes() + b_.bytes() + res_.bytes() + search_.deviceBytes() + mdbc_.deviceBytes() + baseBytes();
  }

 private:
  UniformCandidates candidates() const { return {search_.grid(), search_.cellStarts()}; }
  bool noPenetration() const { return p_.mdbcNoPenetration && mdbc_.on(); }

  SphParams p_{};
  DeviceGhosts mdbc_;
  UniformSearch search_;
  DeviceArray<Vec4> res_;
  std::size_t n_ = 0;
};

__global__ void tooLargeBlock() {}

}  // namespace

int deviceCount() {
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();
    return 0;
  }
  return n;
}

std::string deviceError() {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) {
    cudaGetLastError();
    return std::string("cudaGetDeviceCount: ") + cudaGetErrorName(e) + ": " + cudaGetErrorString(e);
  }
  return n > 0 ? std::string() : std::string("cudaGetDeviceCount reports 0 devices");
}

bool reproducibleBuild() { return NGRID_CUDA_REPRODUCIBLE != 0; }

std::unique_ptr<NgridBackend> makeNgridBackend(int device, const GpuTuning& tuning) {
  return std::make_unique<CudaNgrid>(device, tuning);
}

std::unique_ptr<UniformBackend> makeUniformBackend(int device) { return std::make_unique<CudaUniform>(device); }

std::size_t ngridBytesPerCell() { return 2 * kBytesPerParticleBuffer; }

void probeNgridAllocation(int device, std::size_t cells) {
  const DeviceInfo dev = openDevice(device);
  DeviceScope on(dev.index);
  ensureFits(dev.index, "the neighbourhood grid state (buffers A and B)", cells, ngridBytesPerCell(),
             cells * ngridBytesPerCell());
  DeviceState a, b;
  a.allocate(cells, "the particle state (buffer A)");
  b.allocate(cells, "the particle state (buffer B)");
}

void triggerErrorForTest(int device) {
  const DeviceInfo dev = openDevice(device);
  DeviceScope on(dev.index);
  // 4096 threads exceed every device's block limit: the launch fails with cudaErrorInvalidConfiguration.
  tooLargeBlock<<<1, 4096>>>();
  NGRID_CUDA_CHECK_LAUNCH("tooLargeBlock");
}

}  // namespace ngrid::cuda
