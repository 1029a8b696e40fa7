#pragma once
// Parts of Parallax that pull in many shared libraries (Open3D for meshing, OpenCV's ximgproc for
// the stereo rig's disparity filter) are modules, opened with dlopen on first use: a linked
// library's dependencies are loaded at every start, and most commands never need these.
#include <string>

namespace parallax {

// Opens <file_name> (looked for in $PARALLAX_MODULE_DIR, then in ../lib/parallax beside the running
// executable: the build tree and the installed layout) and returns what its `entry_symbol`
// function returns (the module's table of functions). The module is never closed. Throws Error
// naming the file and the reason (not found, cannot be loaded, no entry point); `purpose` says in
// words what the module is ("the meshing module").
const void* openModule(const std::string& file_name, const char* entry_symbol, const std::string& purpose);

}  // namespace parallax
