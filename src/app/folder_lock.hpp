#pragma once
// The output folder's lock: one live `rainflood run` writes into a folder at a time. The lock is a
// file, `.rainflood.lock`, holding the holder's process id, its start time (Linux /proc ticks, 0
// where unknown) and its host name, created whole (written under a temporary name, then hard-linked
// to the lock's name, which fails if the lock exists).
#include <filesystem>
#include <string>

namespace rainflood::app {

class FolderLock {
public:
  static constexpr const char* k_file_name = ".rainflood.lock";

  /// Takes the lock of `folder` (which exists) for this process. A ConfigError naming the folder and
  /// the holder when a live process holds it, or a process on another host (which cannot be checked);
  /// a lock whose process has ended is taken over, with a note on stderr.
  explicit FolderLock(const std::filesystem::path& folder);
  /// Removes the lock if it still names this process.
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  /// What this process writes into a lock file: "pid start_ticks host\n".
  static std::string own_record();

private:
  std::filesystem::path m_path;
  std::string m_record;
};

}  // namespace rainflood::app
