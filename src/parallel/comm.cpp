// The single rank, the parts of Comm shared by both implementations, and (without MPI) the stubs.
#include "parallel/comm.hpp"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "core/error.hpp"

namespace rainflood::parallel {

namespace {

class LocalComm final : public Comm {
public:
  [[nodiscard]] int rank() const override { return 0; }
  [[nodiscard]] int size() const override { return 1; }
  [[nodiscard]] std::string describe() const override { return mpi_built() ? "one rank" : "one rank (built without MPI)"; }
  [[nodiscard]] double min(double v) override { return v; }
  [[nodiscard]] float max(float v) override { return v; }
  [[nodiscard]] bool any(bool v) override { return v; }
  void sum(std::vector<std::int64_t>&) override {}
  void max(std::vector<std::uint8_t>&) override {}
  [[nodiscard]] std::vector<Bytes> all_to_all(const std::vector<Bytes>& send) override { return send; }
  [[nodiscard]] Bytes all_gather(const Bytes& mine) override { return mine; }
  [[noreturn]] void abort_all(const std::string& message, int) override { throw Error(message); }
};

}  // namespace

void Comm::sum(std::vector<physics::VolumeTotal>& v) {
  using physics::VolumeTotal;
  std::vector<std::int64_t> limbs(4 * v.size());
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int l = 0; l < 4; ++l) limbs[4 * k + l] = static_cast<std::int64_t>((v[k] >> (32 * l)) & 0xffffffffu);
  sum(limbs);
  for (std::size_t k = 0; k < v.size(); ++k) {
    VolumeTotal t = 0;
    for (int l = 3; l >= 0; --l) t = (t << 32) + static_cast<VolumeTotal>(limbs[4 * k + l]);
    v[k] = t;
  }
}

void Reader::copy_out(void* to, std::size_t n) {
  if (m_at + n > m_b.size()) throw Error("internal: a message between ranks ended early");
  if (n) std::memcpy(to, m_b.data() + m_at, n);
  m_at += n;
}

std::shared_ptr<Comm> local_comm() { return std::make_shared<LocalComm>(); }

int launcher_ranks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "SLURM_NTASKS"})
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  return 1;
}

int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* v = std::getenv(name)) return std::atoi(v);
  return -1;
}

int launcher_local_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "SLURM_LOCALID", "PMI_LOCAL_RANK"})
    if (const char* v = std::getenv(name)) return std::atoi(v);
  return -1;
}

#if !RAINFLOOD_HAS_MPI
bool mpi_built() { return false; }
std::string mpi_library() { return ""; }
bool mpi_start(int*, char***) { return false; }
void mpi_stop() {}
std::shared_ptr<Comm> world() {
  static const std::shared_ptr<Comm> one = local_comm();
  return one;
}
#endif

}  // namespace rainflood::parallel
