#include <climits>
#include <stdexcept>

#include "transport.hpp"

namespace ngrid {
namespace {

class MpiTransport final : public HaloTransport {
 public:
  explicit MpiTransport(const Comm& comm) : comm_(comm) {}
  ~MpiTransport() override { reset(); }
  void reset() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (finalized) return;
    // Never waits (this may run while an error unwinds the stack): an active request is freed
    // once it completes, as MPI allows.
    for (auto& c : channels_)
      for (MPI_Request& r : c.requests)
        if (r != MPI_REQUEST_NULL) MPI_Request_free(&r);
    channels_.clear();
  }
  std::string name() const override { return "mpi"; }
  bool deviceBuffers() const override { return false; }

  int addChannel(const std::vector<HaloMessage>& sends, const std::vector<HaloMessage>& recvs) override {
    Channel c;
    for (const HaloMessage& m : recvs) {
      c.requests.push_back(MPI_REQUEST_NULL);
      MPI_Recv_init(m.data, count(m), MPI_BYTE, m.peer, m.tag, comm_.comm, &c.requests.back());
    }
    for (const HaloMessage& m : sends) {
      c.requests.push_back(MPI_REQUEST_NULL);
      MPI_Send_init(m.data, count(m), MPI_BYTE, m.peer, m.tag, comm_.comm, &c.requests.back());
    }
    channels_.push_back(std::move(c));
    return int(channels_.size()) - 1;
  }
  void start(int ch) override {
    Channel& c = channels_.at(std::size_t(ch));
    if (c.active) throw std::logic_error("halo transport: channel started twice");
    if (!c.requests.empty()) MPI_Startall(int(c.requests.size()), c.requests.data());
    c.active = true;
  }
  bool test(int ch) override {
    Channel& c = channels_.at(std::size_t(ch));
    if (!c.active) return true;
    int done = 1;
    if (!c.requests.empty()) MPI_Testall(int(c.requests.size()), c.requests.data(), &done, MPI_STATUSES_IGNORE);
    if (done) c.active = false;
    return done != 0;
  }
  void wait(int ch) override {
    Channel& c = channels_.at(std::size_t(ch));
    if (!c.active) return;
    if (!c.requests.empty()) MPI_Waitall(int(c.requests.size()), c.requests.data(), MPI_STATUSES_IGNORE);
    c.active = false;
  }

 private:
  struct Channel {
    std::vector<MPI_Request> requests;  // persistent: receives first, then sends
    bool active = false;
  };
  static int count(const HaloMessage& m) {
    if (m.bytes > std::size_t(INT_MAX))
      throw std::runtime_error("halo transport: a message of " + std::to_string(m.bytes) +
                               " bytes exceeds MPI's int count");
    return int(m.bytes);
  }
  Comm comm_;
  std::vector<Channel> channels_;
};

}  // namespace

std::unique_ptr<HaloTransport> makeMpiTransport(const Comm& comm) { return std::make_unique<MpiTransport>(comm); }

std::unique_ptr<HaloTransport> makeHaloTransport(const std::string& name, const Comm& comm, int gpusOnNode) {
  if (name == "mpi") return makeMpiTransport(comm);
  if (name == "nccl") {
#if NGRID_HAVE_NCCL
    return makeNcclTransport(comm, gpusOnNode);
#else
    (void)gpusOnNode;
    throw std::runtime_error(
        "--transport nccl: NCCL transport not built: this ngrid was configured without CUDA and NCCL "
        "(NGRID_HAVE_NCCL off); use --transport mpi");
#endif
  }
  throw std::runtime_error("--transport must be mpi or nccl, got \"" + name + "\"");
}

}  // namespace ngrid
