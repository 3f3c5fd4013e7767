#include "app/checkpoint.hpp"

#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "gis/atomic_file.hpp"

namespace rainflood::app {
namespace {

constexpr char k_magic[8] = {'R', 'F', 'C', 'K', '0', '0', '0', '4'};

class Out {
public:
  explicit Out(std::ofstream& f) : m_f(f) {}
  template <class T>
  void pod(const T& v) { m_f.write(reinterpret_cast<const char*>(&v), sizeof(T)); }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) m_f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  void str(const std::string& s) { vec(std::vector<char>(s.begin(), s.end())); }
  template <class T>
  void grid(const core::Grid<T>& g) {
    pod(g.nx);
    pod(g.ny);
    vec(g.data);
  }

private:
  std::ofstream& m_f;
};

class In {
public:
  In(std::ifstream& f, std::string where) : m_f(f), m_where(std::move(where)) {}
  template <class T>
  void pod(T& v) {
    m_f.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!m_f) throw ConfigError(m_where + ": checkpoint is truncated");
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > (std::uint64_t{1} << 36)) throw ConfigError(m_where + ": checkpoint is damaged (array of " + std::to_string(n) + ")");
    v.resize(n);
    if (n) m_f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!m_f) throw ConfigError(m_where + ": checkpoint is truncated");
  }
  void str(std::string& s) {
    std::vector<char> c;
    vec(c);
    s.assign(c.begin(), c.end());
  }
  template <class T>
  void grid(core::Grid<T>& g) {
    pod(g.nx);
    pod(g.ny);
    vec(g.data);
  }

private:
  std::ifstream& m_f;
  std::string m_where;
};

template <class IO, class Batch>
void batch(IO& io, Batch& b) {
  io.vec(b.x);
  io.vec(b.y);
  io.vec(b.z);
  io.vec(b.vx);
  io.vec(b.vy);
  io.vec(b.vz);
}

template <class IO, class C>
void fields(IO& io, C& c) {
  auto& e = c.engine;
  io.str(e.engine);
  batch(io, e.rain.drops);
  io.vec(e.rain.drops.carried);
  io.grid(e.rain.matrix.hits);
  io.grid(e.rain.matrix.volume);
  io.pod(e.rain.outside);
  io.pod(e.rain.drained);
  io.pod(e.rain.hits);
  io.pod(e.rain.time);
  io.pod(e.rain.step);
  batch(io, e.sph.particles);
  io.pod(e.sph.outflow);
  io.pod(e.sph.time);
  io.pod(e.sph.max_speed);
  io.pod(e.sph.max_acceleration);
  io.vec(e.inflow.remainder);
  io.vec(e.inflow.booked);
  io.vec(e.inflow.births);
  io.pod(e.inflow.delivered);
  io.pod(e.inflow.time);
  io.pod(e.coupling.time);
  io.pod(e.coupling.births_step);
  io.pod(e.coupling.born);
  io.pod(e.coupling.initial);
  io.grid(e.coupling.surface);
  io.vec(e.carpet);
  auto& sw = e.shallow;
  for (auto* a : {&sw.particles.x, &sw.particles.y, &sw.particles.u, &sw.particles.v, &sw.particles.d, &sw.particles.h}) io.vec(*a);
  io.vec(sw.particles.volume);
  io.vec(sw.ax);
  io.vec(sw.ay);
  io.pod(sw.outflow);
  io.pod(sw.time);
  io.pod(sw.steps);
  io.pod(sw.splits);
  io.pod(sw.merges);
  io.pod(e.shallow_time);
  io.pod(e.shallow_births);
  io.vec(e.shallow_inflow_booked);
  io.grid(e.shallow_surface);
  io.vec(e.soil.infiltrated);
  io.vec(e.soil.credit);
  io.vec(c.maps);
  io.pod(c.next_output_s);
  io.pod(c.last_sample_s);
  io.pod(c.slices);
  io.pod(c.last_slice_s);
  io.pod(c.wall_s);
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  gis::AtomicFile file(path);
  {
    std::ofstream f(file.temp_path(), std::ios::binary);
    f.write(k_magic, sizeof(k_magic));
    Out out(f);
    fields(out, const_cast<Checkpoint&>(c));
    out.pod(static_cast<std::uint64_t>(c.balance_rows.size()));
    for (const auto& r : c.balance_rows) out.str(r);
    if (!f) throw IoError("run: cannot write the checkpoint '" + path.string() + "'");
  }
  file.commit();
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError("--resume: '" + path.string() + "': no checkpoint (was the run interrupted?)");
  char magic[8];
  f.read(magic, sizeof(magic));
  if (!f || std::memcmp(magic, k_magic, sizeof(magic)) != 0)
    throw ConfigError("--resume: '" + path.string() + "' is not a rainflood checkpoint of this version");
  Checkpoint c;
  In in(f, "--resume: '" + path.string() + "'");
  fields(in, c);
  std::uint64_t rows = 0;
  in.pod(rows);
  c.balance_rows.resize(rows);
  for (auto& r : c.balance_rows) in.str(r);
  return c;
}

}  // namespace rainflood::app
