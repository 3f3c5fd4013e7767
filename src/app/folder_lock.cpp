#include "app/folder_lock.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "core/error.hpp"
#include "gis/atomic_file.hpp"

namespace rainflood::app {
namespace {

namespace fs = std::filesystem;

struct Holder {
  long pid = 0;
  unsigned long long start_ticks = 0;
  std::string host;
  bool parsed = false;
};

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "unknown-host";
  return name;
}

/// Of /proc/PID/stat: the state (field 3: R, S, ..., Z for a zombie; '?' if unknown) and the start
/// time in clock ticks since boot (field 22; 0 if unknown).
struct ProcessStat {
  char state = '?';
  unsigned long long start_ticks = 0;
};
ProcessStat stat_of(long pid) {
  ProcessStat out;
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(f)), {});
  const auto close = stat.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return out;
  std::istringstream rest(stat.substr(close + 1));
  std::string field;
  for (int k = 3; k <= 22 && rest >> field; ++k) {
    if (k == 3) out.state = field.empty() ? '?' : field[0];
    if (k == 22) out.start_ticks = std::strtoull(field.c_str(), nullptr, 10);
  }
  return out;
}
unsigned long long start_ticks_of(long pid) { return stat_of(pid).start_ticks; }

Holder read_holder(const fs::path& lock) {
  Holder h;
  std::ifstream f(lock);
  h.parsed = static_cast<bool>(f >> h.pid >> h.start_ticks >> h.host) && h.pid > 0;
  return h;
}

/// Whether the holder's process still runs: kill(pid, 0) finds it, it is not a zombie (a killed
/// process that no one has reaped, as a container's first process may leave them), and, where both
/// are known, it started when the lock says (a process id reused by another process does not hold it).
bool still_runs(const Holder& h) {
  if (::kill(static_cast<pid_t>(h.pid), 0) != 0 && errno == ESRCH) return false;
  const ProcessStat now = stat_of(h.pid);
  if (now.state == 'Z' || now.state == 'X') return false;
  return h.start_ticks == 0 || now.start_ticks == 0 || now.start_ticks == h.start_ticks;
}

}  // namespace

std::string FolderLock::own_record() {
  const long pid = static_cast<long>(::getpid());
  return fmt::format("{} {} {}\n", pid, start_ticks_of(pid), host_name());
}

FolderLock::FolderLock(const fs::path& folder) : m_path(folder / k_file_name), m_record(own_record()) {
  const fs::path tmp = folder / fmt::format("{}.{}.tmp", k_file_name, static_cast<long>(::getpid()));
  struct RemovedOnExit {  // the temporary record goes on every way out of this constructor
    const fs::path& path;
    ~RemovedOnExit() {
      std::error_code ec;
      fs::remove(path, ec);
    }
  } removed_on_exit{tmp};
  {
    errno = 0;
    std::ofstream f(tmp, std::ios::trunc);
    f << m_record;
    if (!f.flush()) throw IoError(fmt::format("--out '{}': cannot write its lock file {}{}", folder.string(), tmp.string(), gis::system_reason()));
  }
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (::link(tmp.c_str(), m_path.c_str()) == 0) return;
    int err = errno;
    if (err == EPERM || err == EOPNOTSUPP || err == ENOSYS) {
      // A file system without hard links (FAT, some network shares): create the lock's name exclusively
      // and write the record into it (a reader may then see it empty for a moment, and take it for stale).
      const int fd = ::open(m_path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
      if (fd >= 0) {
        const bool whole = ::write(fd, m_record.data(), m_record.size()) == static_cast<ssize_t>(m_record.size());
        ::close(fd);
        if (!whole) throw IoError(fmt::format("--out '{}': cannot write its lock file {}", folder.string(), m_path.string()));
        return;
      }
      err = errno;
    }
    if (err != EEXIST)
      throw IoError(fmt::format("--out '{}': cannot create its lock file {} ({})", folder.string(), m_path.string(), std::strerror(err)));
    const Holder h = read_holder(m_path);
    const bool here = h.parsed && h.host == host_name();
    if (h.parsed && !here)
      throw ConfigError(fmt::format("--out '{}': process {} on host {} holds it ({}); expected a folder no live run writes into: "
                                    "choose another --out, or delete the lock if that run has ended",
                                    folder.string(), h.pid, h.host, m_path.string()));
    if (here && still_runs(h))
      throw ConfigError(fmt::format("--out '{}': a live rainflood run (process {}) writes into it; expected a folder no other run "
                                    "writes into: wait for it to end, or choose another --out",
                                    folder.string(), h.pid));
    // The holder has ended (or its lock is unreadable): take it over.
    std::cerr << fmt::format("rainflood: note: {} was left by process {}, which no longer runs; taking it over\n", m_path.string(),
                             h.parsed ? std::to_string(h.pid) : std::string("(unreadable)"));
    std::error_code ec;
    fs::remove(m_path, ec);
  }
  throw IoError(fmt::format("--out '{}': cannot take its lock file {}: another process keeps creating it", folder.string(), m_path.string()));
}

FolderLock::~FolderLock() {
  std::ifstream f(m_path);
  const std::string now((std::istreambuf_iterator<char>(f)), {});
  f.close();
  if (now != m_record) return;  // taken over by another process since
  std::error_code ec;
  fs::remove(m_path, ec);
}

}  // namespace rainflood::app
