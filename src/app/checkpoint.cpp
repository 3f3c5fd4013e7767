#include "app/checkpoint.hpp"

#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "core/error.hpp"
#include "gis/atomic_file.hpp"

namespace rainflood::app {
namespace {

constexpr const char* k_magic = k_checkpoint_format_tag.data();
constexpr std::size_t k_magic_bytes = k_checkpoint_format_tag.size();
static_assert(k_magic_bytes == 8);

/// Writes the fields and keeps the CRC-32 of every byte written.
class Out {
public:
  explicit Out(std::ostream& f) : m_f(f) {}
  template <class T>
  void pod(const T& v) { bytes(&v, sizeof(T)); }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  void str(const std::string& s) { vec(std::vector<char>(s.begin(), s.end())); }
  template <class T>
  void grid(const core::Grid<T>& g) {
    pod(g.nx);
    pod(g.ny);
    vec(g.data);
  }
  [[nodiscard]] std::uint32_t crc() const { return m_crc; }

private:
  void bytes(const void* data, std::size_t n) {
    m_f.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
    m_crc = crc32_of(data, n, m_crc);
  }
  std::ostream& m_f;
  std::uint32_t m_crc = 0;
};

/// Reads the fields of a body of `bytes` bytes; an array longer than what is left of them is damage.
class In {
public:
  In(std::istream& f, std::size_t bytes, std::string where) : m_f(f), m_left(bytes), m_where(std::move(where)) {}
  template <class T>
  void pod(T& v) {
    take(sizeof(T));
    m_f.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!m_f) throw ConfigError(m_where + ": checkpoint is truncated");
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > m_left / sizeof(T))
      throw ConfigError(m_where + ": checkpoint is damaged (an array of " + std::to_string(n) + " values where " + std::to_string(m_left) +
                        " bytes are left)");
    take(n * sizeof(T));
    v.resize(n);
    if (n) m_f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!m_f) throw ConfigError(m_where + ": checkpoint is truncated");
  }
  /// The count of a list of arrays, each at least 8 bytes (its length) in the file.
  std::uint64_t count() {
    std::uint64_t n = 0;
    pod(n);
    if (n > m_left / sizeof(std::uint64_t))
      throw ConfigError(m_where + ": checkpoint is damaged (a list of " + std::to_string(n) + " where " + std::to_string(m_left) + " bytes are left)");
    return n;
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
  void take(std::size_t n) {
    if (n > m_left) throw ConfigError(m_where + ": checkpoint is truncated");
    m_left -= n;
  }
  std::istream& m_f;
  std::size_t m_left;
  std::string m_where;
};

template <class T>
void check_grid(const core::Grid<T>& g, const char* name, const std::string& where) {
  if (g.nx < 0 || g.ny < 0 || g.data.size() != std::size_t(g.nx) * std::size_t(g.ny))
    throw ConfigError(fmt::format("{}: checkpoint is damaged (the {} grid is {} x {} but holds {} cells)", where, name, g.nx, g.ny, g.data.size()));
}

template <class... V>
void check_lengths(const char* name, const std::string& where, std::size_t n, const V&... arrays) {
  if (((arrays.size() != n) || ...))
    throw ConfigError(fmt::format("{}: checkpoint is damaged (the {}' arrays differ in length)", where, name));
}

/// Arrays that belong together are of one length, and grids hold their cells: a body that passed its
/// CRC but was written wrongly is refused here, not in the engine that restores it.
void check_shapes(const Checkpoint& c, const std::string& where) {
  const auto& e = c.engine;
  const auto& d = e.rain.drops;
  check_lengths("drops", where, d.x.size(), d.y, d.z, d.vx, d.vy, d.vz, d.carried);
  const auto& q = e.sph.particles;
  check_lengths("3D particles", where, q.x.size(), q.y, q.z, q.vx, q.vy, q.vz);
  const auto& p = e.shallow.particles;
  check_lengths("shallow particles", where, p.x.size(), p.y, p.u, p.v, p.d, p.h, p.volume);
  if (!e.shallow.ax.empty() || !e.shallow.ay.empty()) check_lengths("shallow particles", where, p.x.size(), e.shallow.ax, e.shallow.ay);
  check_lengths("inflows", where, e.inflow.remainder.size(), e.inflow.booked, e.inflow.births);
  check_grid(e.rain.matrix.hits, "rain hits", where);
  check_grid(e.rain.matrix.volume, "rain volume", where);
  check_grid(e.coupling.surface, "coupling surface", where);
  check_grid(e.shallow_surface, "shallow surface", where);
}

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
  io.pod(c.owner.dem_crc);
  io.pod(c.owner.scenario_crc);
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

std::uint32_t crc32_of(const void* data, std::size_t bytes, std::uint32_t crc) {
  auto* p = static_cast<const Bytef*>(data);
  uLong c = crc;
  while (bytes > 0) {  // zlib takes at most a uInt at a time
    const auto chunk = static_cast<uInt>(std::min<std::size_t>(bytes, std::numeric_limits<uInt>::max()));
    c = crc32(c, p, chunk);
    p += chunk;
    bytes -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

std::uint32_t terrain_crc(const terrain::Terrain& t) {
  const std::int64_t size[2] = {t.nx(), t.ny()};
  const double cell[2] = {t.dx, t.dy};
  std::uint32_t c = crc32_of(size, sizeof(size));
  c = crc32_of(cell, sizeof(cell), c);
  c = crc32_of(t.elevation.data.data(), t.elevation.data.size() * sizeof(float), c);
  return crc32_of(t.valid.data.data(), t.valid.data.size(), c);
}

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  gis::AtomicFile file(path);
  {
    errno = 0;
    std::ofstream f(file.temp_path(), std::ios::binary);
    f.write(k_magic, k_magic_bytes);
    Out out(f);
    fields(out, const_cast<Checkpoint&>(c));
    out.pod(static_cast<std::uint64_t>(c.balance_rows.size()));
    for (const auto& r : c.balance_rows) out.str(r);
    const std::uint32_t crc = out.crc();
    f.write(reinterpret_cast<const char*>(&crc), sizeof(crc));
    f.close();
    if (!f) throw IoError("run: cannot write the checkpoint '" + path.string() + "'" + gis::system_reason());
  }
  file.commit();
}

Checkpoint read_checkpoint(const std::filesystem::path& path, const CheckpointOwner& expected) {
  const std::string where = "--resume: '" + path.string() + "'";
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(where + ": no checkpoint (was the run interrupted?)");
  std::string file((std::istreambuf_iterator<char>(f)), {});
  if (file.size() < k_magic_bytes || std::memcmp(file.data(), k_magic, 4) != 0)
    throw ConfigError(where + " is not a rainflood checkpoint");
  if (std::memcmp(file.data(), k_magic, k_magic_bytes) != 0)
    throw ConfigError(where + " is a checkpoint of another rainflood version (format " + file.substr(4, 4) + ", this one reads " +
                      std::string(k_magic + 4, 4) + "): run it again from the start");
  if (file.size() < k_magic_bytes + 2 * sizeof(std::uint32_t) + sizeof(std::uint32_t))
    throw ConfigError(where + ": checkpoint is truncated");
  const std::size_t body_bytes = file.size() - k_magic_bytes - sizeof(std::uint32_t);
  std::uint32_t stored = 0;
  std::memcpy(&stored, file.data() + k_magic_bytes + body_bytes, sizeof(stored));
  const std::uint32_t actual = crc32_of(file.data() + k_magic_bytes, body_bytes);
  if (actual != stored)
    throw ConfigError(fmt::format("{}: checkpoint is damaged or truncated (CRC-32 {:08x} of its bytes, {:08x} recorded): run it again from the start",
                                  where, actual, stored));
  file.resize(k_magic_bytes + body_bytes);
  file.erase(0, k_magic_bytes);
  std::istringstream body(std::move(file), std::ios::binary);
  Checkpoint c;
  In in(body, body_bytes, where);
  fields(in, c);
  c.balance_rows.resize(in.count());
  for (auto& r : c.balance_rows) in.str(r);
  if (body.peek() != std::char_traits<char>::eof())
    throw ConfigError(where + ": checkpoint is damaged (bytes after its last field)");
  check_shapes(c, where);
  if (c.owner.dem_crc != expected.dem_crc)
    throw ConfigError(fmt::format("{}: checkpoint was written for another DEM (CRC-32 {:08x}; the scenario's DEM now reads {:08x})", where,
                                  c.owner.dem_crc, expected.dem_crc));
  if (c.owner.scenario_crc != expected.scenario_crc)
    throw ConfigError(fmt::format("{}: checkpoint was written for another scenario (CRC-32 {:08x}; scenario_as_run.toml beside it is {:08x}: was it edited?)",
                                  where, c.owner.scenario_crc, expected.scenario_crc));
  return c;
}

}  // namespace rainflood::app
