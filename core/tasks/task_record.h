#pragma once
// A finished task's fingerprint, kept beside its outputs: a later run (after a cancel, a kill or a
// change elsewhere) reuses the task's files when the fingerprint still matches, and redoes it when not.
// The record is written last, after the task's own files were renamed into place.
#include <filesystem>
#include <string>

namespace parallax {

bool taskDone(const std::filesystem::path& record, const std::string& fingerprint);
void markTaskDone(const std::filesystem::path& record, const std::string& fingerprint);
// Size and modification time of a file, "SIZE:MTIME" ("missing" when it is not there): the one cheap
// fingerprint of an input file, for task plans, caches and the photo listing import checks.
std::string fileStamp(const std::filesystem::path& path);

}  // namespace parallax
