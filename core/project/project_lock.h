#pragma once
// One writer per project: a lock file (.parallax.lock) holding the writer's process id, locked
// with flock so that the kernel drops it when the holder dies. A second writer is refused with
// the holder's id; a lock left by a killed process is taken over, and what that process was
// writing (temporary files, staged folders, a folder swap half done) is cleaned up first.
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/error.h"

namespace parallax {

class ProjectInUse : public Error {
 public:
  ProjectInUse(const std::filesystem::path& dir, int pid)
      : Error(dir.string(), "project is in use by process " + std::to_string(pid) +
                                " (another parallax-cli or Parallax window); wait for it to finish or close it"),
        pid_(pid) {}
  int pid() const { return pid_; }

 private:
  int pid_;
};

class ProjectLock {
 public:
  ProjectLock() = default;
  // Throws ProjectInUse when another process holds it. Within one process the lock is shared:
  // taking it again (the GUI reopening its project) succeeds.
  static ProjectLock acquire(const std::filesystem::path& project_dir);
  // The live holder's process id, or 0 when the project is free.
  static int holder(const std::filesystem::path& project_dir);
  bool held() const { return static_cast<bool>(held_); }
  void release() { held_.reset(); }

  struct Held;

 private:
  std::shared_ptr<Held> held_;
};

// Removes what an interrupted writer left in a project folder: temporary files (.NAME.tmp-*),
// staged folders (.NAME.staged), and puts back a folder moved aside (.NAME.old) whose replacement
// never arrived; not inside a plan's folder whose tasks went to a cluster (their jobs may still be
// writing). Returns a line per thing done. Call only while holding the project's lock;
// apply=false only lists what it would do (parallax-cli check).
std::vector<std::string> recoverInterruptedWrites(const std::filesystem::path& project_dir, bool apply = true);

}  // namespace parallax
