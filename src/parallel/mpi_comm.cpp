// MPI's world as a Comm (built when CMake finds MPI: RAINFLOOD_WITH_MPI). The only file that includes
// <mpi.h>. Messages are bytes (MPI_BYTE): every rank runs the same binary on the same kind of host.
#include <mpi.h>

#include <cstdio>
#include <cstdlib>

#include "core/error.hpp"
#include "parallel/comm.hpp"

namespace rainflood::parallel {

namespace {

bool g_started = false;

void check(int rc, const char* what) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(rc, text, &len);
  throw Error(std::string("MPI: ") + what + " failed: " + std::string(text, static_cast<std::size_t>(len)));
}

class MpiComm final : public Comm {
public:
  MpiComm() {
    MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &m_size);
  }
  [[nodiscard]] int rank() const override { return m_rank; }
  [[nodiscard]] int size() const override { return m_size; }
  [[nodiscard]] std::string describe() const override {
    return "MPI, " + std::to_string(m_size) + (m_size == 1 ? " rank" : " ranks");
  }
  [[nodiscard]] double min(double v) override {
    double out = v;
    check(MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce(min)");
    return out;
  }
  [[nodiscard]] float max(float v) override {
    float out = v;
    check(MPI_Allreduce(&v, &out, 1, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce(max)");
    return out;
  }
  [[nodiscard]] bool any(bool v) override {
    int in = v ? 1 : 0, out = 0;
    check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD), "MPI_Allreduce(or)");
    return out != 0;
  }
  void sum(std::vector<std::int64_t>& v) override {
    if (v.empty()) return;
    check(MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce(sum)");
  }
  void max(std::vector<std::uint8_t>& v) override {
    if (v.empty()) return;
    check(MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_UINT8_T, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce(max)");
  }
  [[nodiscard]] std::vector<Bytes> all_to_all(const std::vector<Bytes>& send) override {
    const auto p = static_cast<std::size_t>(m_size);
    std::vector<long long> send_n(p), recv_n(p);
    for (std::size_t q = 0; q < p; ++q) send_n[q] = static_cast<long long>(send[q].size());
    check(MPI_Alltoall(send_n.data(), 1, MPI_LONG_LONG, recv_n.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD), "MPI_Alltoall");
    std::vector<Bytes> recv(p);
    std::vector<MPI_Request> requests;
    requests.reserve(2 * p);
    for (std::size_t q = 0; q < p; ++q) {
      recv[q].resize(static_cast<std::size_t>(recv_n[q]));
      if (recv_n[q] == 0) continue;
      requests.emplace_back();
      check(MPI_Irecv(recv[q].data(), static_cast<int>(recv_n[q]), MPI_BYTE, static_cast<int>(q), 7, MPI_COMM_WORLD, &requests.back()), "MPI_Irecv");
    }
    for (std::size_t q = 0; q < p; ++q) {
      if (send[q].empty()) continue;
      requests.emplace_back();
      check(MPI_Isend(send[q].data(), static_cast<int>(send[q].size()), MPI_BYTE, static_cast<int>(q), 7, MPI_COMM_WORLD, &requests.back()),
            "MPI_Isend");
    }
    check(MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
    return recv;
  }
  [[nodiscard]] Bytes all_gather(const Bytes& mine) override {
    const auto p = static_cast<std::size_t>(m_size);
    const int n = static_cast<int>(mine.size());
    std::vector<int> counts(p), offsets(p);
    check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    std::size_t total = 0;
    for (std::size_t q = 0; q < p; ++q) {
      offsets[q] = static_cast<int>(total);
      total += static_cast<std::size_t>(counts[q]);
    }
    Bytes all(total);
    check(MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, MPI_COMM_WORLD), "MPI_Allgatherv");
    return all;
  }
  [[noreturn]] void abort_all(const std::string& message, int code) override {
    if (!message.empty()) std::fprintf(stderr, "%s\n", message.c_str());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }

private:
  int m_rank = 0, m_size = 1;
};

}  // namespace

bool mpi_built() { return true; }

std::string mpi_library() {
  char text[MPI_MAX_LIBRARY_VERSION_STRING];
  int len = 0;
  MPI_Get_library_version(text, &len);  // allowed before MPI_Init
  const std::string all(text, static_cast<std::size_t>(len));
  return all.substr(0, all.find(','));
}

bool mpi_start(int* argc, char*** argv) {
  if (g_started) return true;
  if (launcher_ranks() <= 1 && launcher_rank() < 0) return false;
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) return false;
  g_started = true;
  return true;
}

void mpi_stop() {
  if (!g_started) return;
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
  g_started = false;
}

std::shared_ptr<Comm> world() {
  static std::shared_ptr<Comm> mpi;
  static const std::shared_ptr<Comm> one = local_comm();
  if (!g_started) return one;
  if (!mpi) mpi = std::make_shared<MpiComm>();
  return mpi;
}

}  // namespace rainflood::parallel
