#pragma once
// Manual hole repairs are data (docs/ARCHITECTURE.md, "Edits are data"): mesh/hole_edits.json lists the
// fills asked for by hand, by hole id of mesh/mesh.ply. The holes stage applies them after the
// automatic fills; undo drops the last one. The GUI's undo stack is a view of this list.
#include <vector>

#include "project/project.h"

namespace parallax {

struct HoleEdit {
  int hole = -1;
};

std::filesystem::path holeEditsPath(const Project& project);
std::vector<HoleEdit> readHoleEdits(const Project& project);  // empty when there is no file
void writeHoleEdits(const Project& project, const std::vector<HoleEdit>& edits);  // atomic
// The list as text, for the holes stage's fingerprint (a changed list makes it stale).
std::string holeEditsFingerprint(const Project& project);

}  // namespace parallax
