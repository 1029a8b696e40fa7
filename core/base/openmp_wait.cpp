#include "base/openmp_wait.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace parallax {

namespace {

bool g_set_before_libraries = false;

// Runs from the executable's .preinit_array: glibc calls these before the initialisers of any shared
// library, so libgomp's own initialiser already sees the variable. A user's own value is kept.
// (glibc then puts back the environment the program started with, before main: see below.)
void setPassiveWaitBeforeLibrariesStart(int, char**, char**) {
  if (std::getenv("OMP_WAIT_POLICY")) return;
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  g_set_before_libraries = true;
}

}  // namespace

// Only an executable's .preinit_array is run; this object is linked into each program through
// restartWithPassiveOpenMpWait() below, which main calls.
__attribute__((section(".preinit_array"), used)) void (*const kPassiveWaitPreinit)(int, char**, char**) =
    &setPassiveWaitBeforeLibrariesStart;

void restartWithPassiveOpenMpWait() {
  if (std::getenv("OMP_WAIT_POLICY")) return;  // the user's own
  if (g_set_before_libraries) {
    // libgomp started passive; __libc_start_main reset the environment to the one on the stack, so
    // set it again for the processes this one starts.
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    return;
  }
  // Fallback (the pre-initialiser did not run, e.g. this code inside a shared library): the same
  // program again, same pid and arguments, with the variable set.
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (all.empty()) return;
  std::vector<std::string> args;
  for (size_t at = 0; at < all.size();) {
    const size_t end = all.find('\0', at);
    args.push_back(all.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  execv("/proc/self/exe", argv.data());
  // Only returns on failure: run on with the runtime's defaults (the variable now set changes nothing).
}

}  // namespace parallax
