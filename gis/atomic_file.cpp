#include "atomic_file.hpp"

#include <cerrno>
#include <cstring>

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "core/error.hpp"

namespace rainflood::gis {

AtomicFile::AtomicFile(std::filesystem::path final_path) : m_final(std::move(final_path)) {
  const auto dir = m_final.has_parent_path() ? m_final.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(dir))
    throw IoError("gis: cannot write '" + m_final.string() + "': folder '" + dir.string() + "' does not exist");
  m_temp = dir / ("." + m_final.filename().string() + ".part-" + std::to_string(::getpid()));
}

AtomicFile::~AtomicFile() {
  if (!m_committed) {
    std::error_code ignored;
    std::filesystem::remove(m_temp, ignored);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  std::filesystem::rename(m_temp, m_final, ec);
  if (ec) throw IoError("gis: cannot rename '" + m_temp.string() + "' to '" + m_final.string() + "': " + ec.message());
  m_committed = true;
}

std::string system_reason() {
  return errno != 0 ? std::string(" (") + std::strerror(errno) + ")" : std::string();
}

void write_file_atomically(const std::filesystem::path& path, const std::string& bytes) {
  AtomicFile file(path);
  {
    errno = 0;
    std::ofstream o(file.temp_path(), std::ios::binary);
    o.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    o.close();  // the last buffer is written here: a full disk shows now, not after the rename
    if (!o) throw IoError("gis: cannot write '" + file.temp_path().string() + "'" + system_reason());
  }
  file.commit();
}

}  // namespace rainflood::gis
