// The NCCL halo transport: device buffers, ncclSend / ncclRecv grouped on the transport's own
// stream, the communicator bootstrapped over MPI (the unique id broadcast from rank 0). Compiled
// only with NGRID_HAVE_NCCL.
//
// Tested at the transport level on one GPU (a rank exchanging with itself, tests/test_mpi_nccl.cpp).
// Not usable by a simulation yet: NgridBackend exposes no device views of its layers (the MPI
// transport stages halos through getLayers / setLayers), so HaloExchange refuses a transport with
// device buffers, and no machine with several GPUs has been lent to run it between ranks.
#include <cuda_runtime.h>
#include <nccl.h>

#include <stdexcept>
#include <string>

#include "transport.hpp"

namespace ngrid {
namespace {

void ncclCheck(ncclResult_t r, const char* call) {
  if (r != ncclSuccess) throw std::runtime_error(std::string("NCCL: ") + call + ": " + ncclGetErrorString(r));
}
void cudaCheck(cudaError_t e, const char* call) {
  if (e != cudaSuccess) throw std::runtime_error(std::string("CUDA: ") + call + ": " + cudaGetErrorString(e));
}

class NcclTransport final : public HaloTransport {
 public:
  explicit NcclTransport(const Comm& comm) {
    cudaCheck(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking), "cudaStreamCreateWithFlags");
    ncclUniqueId id;
    if (comm.root()) ncclCheck(ncclGetUniqueId(&id), "ncclGetUniqueId");
    MPI_Bcast(&id, int(sizeof id), MPI_BYTE, 0, comm.comm);
    ncclCheck(ncclCommInitRank(&nccl_, comm.size, id, comm.rank), "ncclCommInitRank");
  }
  ~NcclTransport() override {
    if (nccl_) ncclCommDestroy(nccl_);
    if (stream_) cudaStreamDestroy(stream_);
  }
  std::string name() const override { return "nccl"; }
  bool deviceBuffers() const override { return true; }
  int addChannel(const std::vector<HaloMessage>& sends, const std::vector<HaloMessage>& recvs) override {
    channels_.push_back({sends, recvs, false});
    return int(channels_.size()) - 1;
  }
  void start(int ch) override {
    Channel& c = channels_.at(std::size_t(ch));
    ncclCheck(ncclGroupStart(), "ncclGroupStart");
    for (const HaloMessage& m : c.recvs) ncclCheck(ncclRecv(m.data, m.bytes, ncclUint8, m.peer, nccl_, stream_), "ncclRecv");
    for (const HaloMessage& m : c.sends) ncclCheck(ncclSend(m.data, m.bytes, ncclUint8, m.peer, nccl_, stream_), "ncclSend");
    ncclCheck(ncclGroupEnd(), "ncclGroupEnd");
    c.active = true;
  }
  bool test(int ch) override {
    Channel& c = channels_.at(std::size_t(ch));
    if (!c.active) return true;
    const cudaError_t e = cudaStreamQuery(stream_);
    if (e == cudaErrorNotReady) return false;
    cudaCheck(e, "cudaStreamQuery");
    c.active = false;
    return true;
  }
  void wait(int ch) override {
    Channel& c = channels_.at(std::size_t(ch));
    if (!c.active) return;
    cudaCheck(cudaStreamSynchronize(stream_), "cudaStreamSynchronize");
    c.active = false;
  }
  void reset() override { channels_.clear(); }

 private:
  struct Channel {
    std::vector<HaloMessage> sends, recvs;
    bool active;
  };
  ncclComm_t nccl_ = nullptr;
  cudaStream_t stream_ = nullptr;
  std::vector<Channel> channels_;
};

}  // namespace

std::unique_ptr<HaloTransport> makeNcclTransport(const Comm& comm, int gpusOnNode) {
  const int local = comm.localSize();
  if (gpusOnNode < 1)
    throw std::runtime_error("--transport nccl needs the CUDA backend and a GPU per rank; no GPU is visible here; "
                             "use --transport mpi");
  if (local > gpusOnNode)
    throw std::runtime_error("--transport nccl: " + std::to_string(local) + " ranks on this node but only " +
                             std::to_string(gpusOnNode) + " GPU" + (gpusOnNode == 1 ? "" : "s") +
                             "; NCCL needs one GPU per rank. Run at most " + std::to_string(gpusOnNode) +
                             " ranks per node, or use --transport mpi (ranks may then share a GPU)");
  return std::make_unique<NcclTransport>(comm);
}

}  // namespace ngrid
