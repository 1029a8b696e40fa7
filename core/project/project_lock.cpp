#include "project/project_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

#include "base/log.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {
constexpr const char* kLockName = ".parallax.lock";

int readPid(int fd) {
  char buf[32] = {0};
  const ssize_t n = ::pread(fd, buf, sizeof(buf) - 1, 0);
  return n > 0 ? std::atoi(buf) : 0;
}

std::mutex g_mutex;
std::map<std::string, std::weak_ptr<ProjectLock::Held>> g_held;  // this process's locks, by folder
}  // namespace

struct ProjectLock::Held {
  int fd = -1;
  std::string key;
  ~Held() {
    if (fd >= 0) {
      // Emptied (not removed: removing races with a process that has opened it and waits).
      if (::ftruncate(fd, 0) != 0) {}
      ::flock(fd, LOCK_UN);
      ::close(fd);
    }
    std::lock_guard<std::mutex> lock(g_mutex);
    auto it = g_held.find(key);
    if (it != g_held.end() && it->second.expired()) g_held.erase(it);
  }
};

ProjectLock ProjectLock::acquire(const fs::path& project_dir) {
  const std::string key = fs::absolute(project_dir).lexically_normal().string();
  std::lock_guard<std::mutex> guard(g_mutex);
  if (auto it = g_held.find(key); it != g_held.end())
    if (auto h = it->second.lock()) {
      ProjectLock l;
      l.held_ = h;
      return l;
    }
  const fs::path path = fs::path(key) / kLockName;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    // A read-only project can still be read; writing it fails later with its own message.
    if (errno == EACCES || errno == EROFS) throw Error(project_dir.string(), "folder is not writable");
    throw Error(path.string(), std::string("cannot create the project's lock file (") + std::strerror(errno) + ")");
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int pid = readPid(fd);
    ::close(fd);
    throw ProjectInUse(project_dir, pid);
  }
  const int stale = readPid(fd);
  if (stale > 0 && stale != ::getpid())
    logWarn(project_dir.string(), ": took over the lock left by process ", stale, ", which ended without releasing it");
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {}
  auto h = std::make_shared<Held>();
  h->fd = fd;
  h->key = key;
  g_held[key] = h;
  ProjectLock l;
  l.held_ = h;
  for (const auto& line : recoverInterruptedWrites(key)) logWarn(line);
  return l;
}

int ProjectLock::holder(const fs::path& project_dir) {
  const fs::path path = fs::absolute(project_dir).lexically_normal() / kLockName;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  int pid = 0;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0) pid = readPid(fd);
  else ::flock(fd, LOCK_UN);
  ::close(fd);
  return pid;
}

std::vector<std::string> recoverInterruptedWrites(const fs::path& project_dir, bool apply) {
  std::vector<std::string> done;
  std::vector<fs::path> temps, staged, moved_aside;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(project_dir, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code query;  // an entry that cannot be queried is not a leftover; the walk goes on
    const bool is_dir = it->is_directory(query);
    // A plan's folder whose tasks were submitted to a cluster (tasks/PLAN/slurm_job): its jobs may
    // still be running on the nodes and writing their temporary files there. Those are not this
    // program's leftovers; the folder goes as a whole once its stage has merged the outputs.
    if (is_dir && fs::exists(it->path() / "slurm_job", query)) {
      it.disable_recursion_pending();
      continue;
    }
    if (name.size() < 2 || name[0] != '.' || name == kLockName) continue;
    if (name.find(".tmp-") != std::string::npos) temps.push_back(it->path());
    else if (is_dir && name.size() > 8 && name.compare(name.size() - 7, 7, ".staged") == 0) staged.push_back(it->path());
    else if (is_dir && name.size() > 5 && name.compare(name.size() - 4, 4, ".old") == 0) moved_aside.push_back(it->path());
    else continue;
    if (is_dir) it.disable_recursion_pending();
  }
  const std::string remove = apply ? "removed " : "would remove ";
  for (const auto& p : temps) {
    if (apply) fs::remove_all(p, ec);
    done.push_back(remove + p.string() + ", left unfinished by an interrupted run");
  }
  for (const auto& p : staged) {
    if (apply) fs::remove_all(p, ec);
    done.push_back(remove + p.string() + ", a folder an interrupted run had not finished");
  }
  for (const auto& p : moved_aside) {
    const std::string name = p.filename().string();
    const fs::path target = p.parent_path() / name.substr(1, name.size() - 5);
    if (!fs::exists(target)) {
      if (apply) fs::rename(p, target, ec);
      done.push_back((apply ? "put back " : "would put back ") + target.string() + ", which an interrupted run had moved aside");
    } else {
      if (apply) fs::remove_all(p, ec);
      done.push_back(remove + p.string() + ", the old copy an interrupted run was replacing");
    }
  }
  return done;
}

}  // namespace parallax
