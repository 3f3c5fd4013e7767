#pragma once
// The ranks of a run and what they say to each other (issue 22). One interface, two implementations:
// the single rank of a plain run (local_comm(), every operation the identity) and MPI's world
// (mpi_comm.cpp, built when MPI is found). The shallow-water solver and the run talk only to this, so
// that no file but mpi_comm.cpp includes <mpi.h>.
//
// Every call is collective: all ranks make it, in the same order, or the run hangs.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "physics/volume_units.hpp"

namespace rainflood::parallel {

using Bytes = std::vector<unsigned char>;

class Comm {
public:
  virtual ~Comm() = default;
  [[nodiscard]] virtual int rank() const = 0;
  [[nodiscard]] virtual int size() const = 0;
  /// "MPI (4 ranks)" or "one rank (built without MPI)".
  [[nodiscard]] virtual std::string describe() const = 0;

  [[nodiscard]] virtual double min(double v) = 0;
  [[nodiscard]] virtual float max(float v) = 0;
  [[nodiscard]] virtual bool any(bool v) = 0;
  /// Element-wise sums over the ranks, in place; exact (integers).
  virtual void sum(std::vector<std::int64_t>& v) = 0;
  /// Element-wise maxima over the ranks, in place.
  virtual void max(std::vector<std::uint8_t>& v) = 0;
  /// Exact sums of 128-bit volume totals (as 32-bit limbs in 64-bit integers, so no rank count overflows).
  void sum(std::vector<physics::VolumeTotal>& v);
  /// send[q] goes to rank q; returns what each rank sent here, by rank.
  [[nodiscard]] virtual std::vector<Bytes> all_to_all(const std::vector<Bytes>& send) = 0;
  /// Every rank's block, concatenated in rank order, on every rank.
  [[nodiscard]] virtual Bytes all_gather(const Bytes& mine) = 0;
  /// Stops every rank at once with exit code `code` after `message` (MPI_Abort); a single rank throws.
  [[noreturn]] virtual void abort_all(const std::string& message, int code) = 0;
};

/// The one rank of a plain run.
std::shared_ptr<Comm> local_comm();

/// The world of this process: MPI's when the program was started by mpirun (or srun) with MPI built in
/// and mpi_start() was called, else the local rank.
std::shared_ptr<Comm> world();

/// Starts MPI when the build has it and the process runs under a launcher; false otherwise. Call once,
/// first thing in main (MPI_Init takes argc, argv). mpi_stop() ends it (MPI_Finalize).
bool mpi_start(int* argc, char*** argv);
void mpi_stop();
/// True when the build has MPI.
bool mpi_built();
/// The MPI library's name and version ("Open MPI v4.1.4"), or "" without MPI.
std::string mpi_library();
/// The number of ranks the launcher asked for, read from its environment (OMPI_COMM_WORLD_SIZE,
/// PMI_SIZE, SLURM_NTASKS), or 1: so that a build without MPI can say it runs one rank of several.
int launcher_ranks();
/// This process's rank as the launcher numbered it (OMPI_COMM_WORLD_RANK, PMI_RANK, PMIX_RANK), or -1
/// when no launcher started it.
int launcher_rank();
/// This process's rank among those of its node (OMPI_COMM_WORLD_LOCAL_RANK, MPI_LOCALRANKID,
/// SLURM_LOCALID, PMI_LOCAL_RANK), or -1: the GPU it takes, a rank per GPU.
int launcher_local_rank();

/// Appends and reads plain values and arrays (the halo and migration messages, gathered states).
class Writer {
public:
  template <class T>
  void put(const T& v) {
    const auto* b = reinterpret_cast<const unsigned char*>(&v);
    m_bytes.insert(m_bytes.end(), b, b + sizeof(T));
  }
  template <class T>
  void put_array(const std::vector<T>& a) {
    put<std::uint64_t>(a.size());
    const auto* b = reinterpret_cast<const unsigned char*>(a.data());
    m_bytes.insert(m_bytes.end(), b, b + a.size() * sizeof(T));
  }
  [[nodiscard]] Bytes take() { return std::move(m_bytes); }

private:
  Bytes m_bytes;
};

class Reader {
public:
  explicit Reader(const Bytes& b, std::size_t offset = 0) : m_b(b), m_at(offset) {}
  template <class T>
  T get() {
    T v{};
    copy_out(&v, sizeof(T));
    return v;
  }
  template <class T>
  void get_array_append(std::vector<T>& a) {
    const auto n = static_cast<std::size_t>(get<std::uint64_t>());
    const std::size_t old = a.size();
    a.resize(old + n);
    copy_out(a.data() + old, n * sizeof(T));
  }
  [[nodiscard]] bool done() const { return m_at >= m_b.size(); }

private:
  void copy_out(void* to, std::size_t n);
  const Bytes& m_b;
  std::size_t m_at;
};

}  // namespace rainflood::parallel
