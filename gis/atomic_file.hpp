#pragma once
// Write-then-rename: a product appears under its final name only when it is complete.
#include <filesystem>
#include <string>

namespace rainflood::gis {

class AtomicFile {
public:
  /// Reserves "<dir>/.<name>.part-<pid>" beside `final_path` (same file system, so rename is atomic).
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();  ///< removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  [[nodiscard]] const std::filesystem::path& temp_path() const { return m_temp; }
  [[nodiscard]] const std::filesystem::path& final_path() const { return m_final; }
  /// Renames the temporary file to the final name. Throws IoError on failure.
  void commit();

private:
  std::filesystem::path m_final;
  std::filesystem::path m_temp;
  bool m_committed = false;
};

/// " (the system's reason)" from errno after a failed write, e.g. " (File too large)"; empty if errno is 0.
std::string system_reason();

/// Writes `bytes` to `path` through an AtomicFile. Throws IoError if the write or the rename fails.
void write_file_atomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace rainflood::gis
