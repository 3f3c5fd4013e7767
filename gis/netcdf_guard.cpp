#include "netcdf_guard.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <vector>

#include "core/error.hpp"

namespace rainflood::gis {
namespace {

/// Walks the header as the classic format defines it: big-endian counts; CDF-5 widens every count
/// (records, lists, names, values, dimension lengths and ids, variable sizes) to 8 bytes, CDF-2 and
/// CDF-5 the offsets; type tags stay 4 bytes.
/// Reads the file as far as the walk needs (the header, a few KB as a rule): the raster readers call
/// the check at every open, once a frame of a storm.
class HeaderWalk {
public:
  HeaderWalk(std::ifstream& f, std::uint64_t file_bytes, int version) : m_f(f), m_file_bytes(file_bytes), m_version(version) {}

  /// Empty when the header fits, else what does not.
  std::string problem() {
    try {
      m_at = 4;
      const std::uint64_t records = count();
      const bool streaming = records == (m_version == 5 ? ~std::uint64_t{0} : 0xFFFFFFFFu);
      const std::uint64_t dims = list(0x0A);
      std::vector<std::uint64_t> length;  // 0: the record dimension
      for (std::uint64_t k = 0; k < dims; ++k) {
        name();
        length.push_back(count());
      }
      attributes();
      const std::uint64_t vars = list(0x0B);
      for (std::uint64_t k = 0; k < vars; ++k) {
        name();
        const std::uint64_t rank = bounded(count(), m_version == 5 ? 8 : 4, "a variable's dimension list");
        // Its values, saturated: GDAL makes a band of every index past the two spatial dimensions, so
        // a dimension that claims more than the file holds has it make billions.
        std::uint64_t values = 1;
        bool record = false;
        for (std::uint64_t d = 0; d < rank; ++d) {
          const std::uint64_t id = m_version == 5 ? u64() : u32();
          if (id >= dims) throw Bad{"a variable of a dimension the header does not have"};
          record = record || length[id] == 0;
          const std::uint64_t n = length[id] == 0 ? records : length[id];
          values = n == 0 ? 0 : (values > m_file_bytes / n ? m_file_bytes + 1 : values * n);
        }
        attributes();
        const std::uint64_t bytes = type_size(u32());
        count();                         // vsize
        m_version == 1 ? u32() : u64();  // begin
        if (!(record && streaming) && values > m_file_bytes / bytes)
          throw Bad{"a variable of more values than the file's " + std::to_string(m_file_bytes) + " bytes hold"};
      }
    } catch (const Bad& b) {
      return b.what;
    } catch (const PastBuffer&) {
      return "";
    }
    return "";
  }

private:
  struct Bad {
    std::string what;
  };
  struct PastBuffer {};  ///< the header goes on past the bytes read: what was read fits

  /// A big-endian number of `width` bytes.
  std::uint64_t big_endian(int width) {
    need(static_cast<std::uint64_t>(width));
    std::uint64_t v = 0;
    for (int k = 0; k < width; ++k) v = v << 8 | m_b[m_at++];
    return v;
  }
  std::uint64_t u32() { return big_endian(4); }
  std::uint64_t u64() { return big_endian(8); }
  std::uint64_t count() { return big_endian(m_version == 5 ? 8 : 4); }
  /// The file's bytes after this point.
  [[nodiscard]] std::uint64_t left() const { return m_file_bytes - std::min(m_at, m_file_bytes); }
  /// `n` more bytes in the buffer: read from the file in chunks of at least 64 KiB, up to 64 MiB in all
  /// (a header that goes on past that is checked as far as that).
  void need(std::uint64_t n) {
    constexpr std::uint64_t k_chunk = std::uint64_t{64} << 10, k_most = std::uint64_t{64} << 20;
    if (m_at + n <= m_b.size()) return;
    if (n > left()) throw Bad{"the header ends before the file does"};
    const std::uint64_t want = std::min({m_file_bytes, k_most, std::max(m_at + n, m_b.size() + k_chunk)});
    if (m_at + n > want) throw PastBuffer{};
    const std::size_t had = m_b.size();
    m_b.resize(want);
    if (!m_f.read(reinterpret_cast<char*>(m_b.data() + had), static_cast<std::streamsize>(want - had))) throw PastBuffer{};
  }
  /// `n` elements of at least `bytes` each must fit in the file's bytes after this point.
  std::uint64_t bounded(std::uint64_t n, std::uint64_t bytes, const char* what) {
    if (n > left() / bytes)
      throw Bad{std::string(what) + " of " + std::to_string(n) + " entries, more than the file's " + std::to_string(m_file_bytes) + " bytes hold"};
    return n;
  }
  /// A tagged list: ABSENT (two zeros) or the tag and its count.
  std::uint64_t list(std::uint64_t tag) {
    const std::uint64_t t = u32();
    const std::uint64_t n = count();
    if (t == 0 && n == 0) return 0;
    if (t != tag) throw Bad{"a list tag " + std::to_string(t) + " where " + std::to_string(tag) + " belongs"};
    return bounded(n, 8, "a list");
  }
  void skip(std::uint64_t n) {
    const std::uint64_t padded = (n + 3) / 4 * 4;
    if (padded > left()) throw Bad{"a name or value of " + std::to_string(n) + " bytes, past the file's end"};
    need(padded);
    m_at += padded;
  }
  void name() { skip(count()); }
  std::uint64_t type_size(std::uint64_t type) {
    static constexpr std::uint64_t size[] = {0, 1, 1, 2, 4, 4, 8, 1, 2, 4, 8, 8};
    if (type < 1 || type > (m_version == 5 ? 11u : 6u)) throw Bad{"a value of unknown type " + std::to_string(type)};
    return size[type];
  }
  void attributes() {
    const std::uint64_t n = list(0x0C);
    for (std::uint64_t k = 0; k < n; ++k) {
      name();
      const std::uint64_t bytes = type_size(u32());
      const std::uint64_t values = bounded(count(), bytes, "an attribute");
      skip(values * bytes);
    }
  }

  std::ifstream& m_f;
  std::vector<unsigned char> m_b;  ///< the file's first bytes
  std::uint64_t m_file_bytes;
  int m_version;
  std::uint64_t m_at = 0;
};

}  // namespace

void refuse_damaged_netcdf(const std::string& path, const std::string& what) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return;  // the reader that follows says what is wrong
  unsigned char magic[4] = {};
  if (!f.read(reinterpret_cast<char*>(magic), 4) || magic[0] != 'C' || magic[1] != 'D' || magic[2] != 'F') return;
  const int version = magic[3];
  if (version != 1 && version != 2 && version != 5) return;  // netCDF refuses it in one line itself
  f.seekg(0, std::ios::end);
  const auto file_bytes = static_cast<std::uint64_t>(f.tellg());
  f.seekg(0);
  if (!f) return;
  const std::string problem = HeaderWalk(f, file_bytes, version).problem();
  if (!problem.empty()) throw InputError(what + ": '" + path + "': damaged NetCDF header (" + problem + ")");
}

std::string netcdf_file_of(const std::string& subdataset) {
  std::string rest = subdataset.substr(subdataset.find(':') + 1);
  if (!rest.empty() && rest[0] == '"') {
    const auto end = rest.find('"', 1);
    return end == std::string::npos ? rest.substr(1) : rest.substr(1, end - 1);
  }
  return rest.substr(0, rest.rfind(':'));
}

}  // namespace rainflood::gis
