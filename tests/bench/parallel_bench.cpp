// The shallow-water engine over MPI ranks (issue 22): strong and weak scaling, and the cost of the
// halo exchange per step. Run it under mpirun: `mpirun -np 2 parallel_bench`. Rank 0 first runs the
// same problem alone (the baseline, in this process); every figure is printed by rank 0.
//
// The scene: a lake 1 m deep over a bumpy bed of 1 m cells in a closed basin, sloshing from a tilted
// start, so that particles cross the strips' edges. Strong scaling: the same basin on every rank count;
// weak: the basin's rows grow with the ranks.
//
// --gpu-passes (a build with CUDA, on a GPU machine): every rank hands its depth, force and kick-drift
// passes to its GPU (a rank per GPU, shallow/particle_passes.hpp); rank 0 then also times one rank
// with its passes on the GPU against the same rank on its CPU threads.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "backends/backend.hpp"
#include "parallel/comm.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif
#include "shallow/shallow_scenes.hpp"
#include "shallow/shallow_solver.hpp"

namespace {

using namespace rainflood;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// A Comm that times what passes through it: the halo and migration messages, the reductions.
class TimedComm final : public parallel::Comm {
  /// f(), its wall time added to `into`.
  template <class F>
  static auto timed(double& into, const F& f) -> decltype(f()) {
    const auto t0 = Clock::now();
    auto r = f();
    into += seconds_since(t0);
    return r;
  }

public:
  explicit TimedComm(std::shared_ptr<parallel::Comm> inner) : m_inner(std::move(inner)) {}
  [[nodiscard]] int rank() const override { return m_inner->rank(); }
  [[nodiscard]] int size() const override { return m_inner->size(); }
  [[nodiscard]] std::string describe() const override { return m_inner->describe(); }
  [[nodiscard]] double min(double v) override { return timed(m_reduce_s, [&] { return m_inner->min(v); }); }
  [[nodiscard]] float max(float v) override { return timed(m_reduce_s, [&] { return m_inner->max(v); }); }
  [[nodiscard]] bool any(bool v) override { return timed(m_reduce_s, [&] { return m_inner->any(v); }); }
  void sum(std::vector<std::int64_t>& v) override {
    timed(m_reduce_s, [&] { m_inner->sum(v); return 0; });
  }
  void max(std::vector<std::uint8_t>& v) override {
    timed(m_reduce_s, [&] { m_inner->max(v); return 0; });
  }
  [[nodiscard]] std::vector<parallel::Bytes> all_to_all(const std::vector<parallel::Bytes>& send) override {
    for (const auto& b : send) m_sent_bytes += static_cast<double>(b.size());
    return timed(m_exchange_s, [&] { return m_inner->all_to_all(send); });
  }
  [[nodiscard]] parallel::Bytes all_gather(const parallel::Bytes& mine) override {
    m_sent_bytes += static_cast<double>(mine.size());
    return timed(m_exchange_s, [&] { return m_inner->all_gather(mine); });
  }
  [[noreturn]] void abort_all(const std::string& message, int code) override {
    m_inner->abort_all(message, code);
    std::abort();  // not reached: abort_all does not return
  }

  double m_exchange_s = 0, m_reduce_s = 0, m_sent_bytes = 0;

private:
  std::shared_ptr<parallel::Comm> m_inner;
};

struct Result {
  double wall_s = 0, exchange_s = 0, reduce_s = 0, sent_bytes = 0;
  std::int64_t particles = 0;
  long steps = 0;
  int rows = 0;
  [[nodiscard]] double particle_steps_per_s() const { return static_cast<double>(particles) * static_cast<double>(steps) / wall_s; }
};

/// `steps` steps of the basin `rows` x `cols` cells on `comm`; the times are this rank's, the slowest
/// rank's wall (a step ends when the last rank ends it).
Result run_basin(int cols, int rows, long steps, const std::shared_ptr<parallel::Comm>& comm, bool gpu_passes) {
  auto bed = [](double x, double y) { return 0.15 * std::sin(0.21 * x) * std::cos(0.17 * y); };
  const terrain::Terrain t = test_support::shaped_terrain(cols, rows, 1.0, bed);
  const double tilt = 0.3 / rows;
  shallow::Particles water = test_support::fill_to_surface(t, 1.0, [&](double, double y) { return 1.0 + tilt * (y - 0.5 * rows); });
  auto timed = std::make_shared<TimedComm>(comm);
  std::unique_ptr<shallow::ParticlePasses> passes;
#if RAINFLOOD_HAS_CUDA
  if (gpu_passes) passes = cuda::make_cuda_particle_passes();
#endif
  auto s = shallow::make_cpu_solver(t, test_support::closed_config(), timed, std::move(passes));
  s->add_particles(water);
  for (int k = 0; k < 5; ++k) (void)s->step(s->stable_dt());  // warm up
  timed->m_exchange_s = timed->m_reduce_s = timed->m_sent_bytes = 0;
  const auto t0 = Clock::now();
  for (long k = 0; k < steps; ++k) (void)s->step(s->stable_dt());
  Result r;
  r.wall_s = comm->min(-seconds_since(t0)) * -1.0;  // the slowest rank's
  r.exchange_s = timed->m_exchange_s;
  r.reduce_s = timed->m_reduce_s;
  r.sent_bytes = timed->m_sent_bytes;
  r.particles = s->particle_count();
  r.steps = steps;
  r.rows = rows;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  parallel::mpi_start(&argc, &argv);
  const auto world = parallel::world();
  int cols = 256, rows = 256;
  long steps = 40;
  bool gpu_passes = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--gpu-passes") gpu_passes = true;
    else if (a == "--cols" && i + 1 < argc) cols = std::atoi(argv[++i]);
    else if (a == "--rows" && i + 1 < argc) rows = std::atoi(argv[++i]);
    else if (a == "--steps" && i + 1 < argc) steps = std::atol(argv[++i]);
    else {
      if (world->rank() == 0)
        std::fprintf(stderr, "parallel_bench: unknown argument '%s'; usage: mpirun -np N parallel_bench [--cols C] [--rows R] [--steps S] "
                     "[--gpu-passes]\n",
                     argv[i]);
      parallel::mpi_stop();
      return 2;
    }
  }
  backends::use_gpu_of_this_rank();
  if (gpu_passes && !backends::gpu_status().device_present) {
    if (world->rank() == 0) std::fprintf(stderr, "parallel_bench: --gpu-passes: no GPU (%s)\n", backends::gpu_status().detail.c_str());
    parallel::mpi_stop();
    return 2;
  }
  const bool root = world->rank() == 0;
  const char* threads = std::getenv("OMP_NUM_THREADS");
  if (root)
    std::printf("parallel_bench: a lake 1 m deep sloshing in a closed basin of 1 m cells, %ld steps; %s, OpenMP threads per rank %s\n", steps,
                world->describe().c_str(), threads ? threads : "(default)");
  // The baseline: rank 0 alone, the same process, before the others join (they wait in the first collective).
  Result alone, alone_gpu;
  if (root) alone = run_basin(cols, rows, steps, parallel::local_comm(), false);
  if (root && gpu_passes) alone_gpu = run_basin(cols, rows, steps, parallel::local_comm(), true);
  const Result strong = run_basin(cols, rows, steps, world, gpu_passes);
  const Result weak = run_basin(cols, rows * world->size(), steps, world, gpu_passes);
  if (root) {
    auto line = [&](const char* what, const Result& r, const Result& base, double ideal) {
      const double per_step_ms = 1e3 * r.wall_s / static_cast<double>(r.steps);
      std::printf("%-8s %6d x %-6d %9lld %10.3g %10.2f %9.2f %9.2f | %7.3f %7.3f %10.3g | %7.2f (ideal %.0f)\n", what, cols, r.rows,
                  static_cast<long long>(r.particles), r.particle_steps_per_s(), per_step_ms, 1e3 * r.exchange_s / static_cast<double>(r.steps),
                  1e3 * r.reduce_s / static_cast<double>(r.steps), r.exchange_s / r.wall_s, r.reduce_s / r.wall_s,
                  r.sent_bytes / static_cast<double>(r.steps), r.particle_steps_per_s() / base.particle_steps_per_s(), ideal);
    };
    std::printf("%-8s %15s %9s %10s %10s %9s %9s | %7s %7s %10s | %s\n", "run", "cells", "particles", "part-st/s", "ms/step", "halo ms",
                "reduce ms", "halo %", "reduce%", "B sent/st", "speed-up against 1 rank (rank 0's share)");
    line("1 rank", alone, alone, 1);
    if (gpu_passes) line("1 r, gpu", alone_gpu, alone, 0);
    line("strong", strong, alone, world->size());
    line("weak", weak, alone, world->size());
    if (gpu_passes)
      std::printf("(with --gpu-passes the ranks' passes ran on the GPU; \"1 r, gpu\" is rank 0 alone with them, against its CPU threads)\n");
  }
  parallel::mpi_stop();
  return 0;
}
