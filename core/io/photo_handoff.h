#pragma once
// Photos the import stage decoded, handed to the features stage of the same run, so that a batch
// run decodes each photo once instead of twice (the temple's 16 PNGs: 0.1 CPU-s of 3.2). Off
// unless enabled (the CLI enables it; the GUI and the tests keep no photos between stages), bounded
// in bytes, keyed by the file's path, size and modification time (a photo changed in between is
// decoded again), and emptied when any stage other than import ends.
#include <cstddef>
#include <filesystem>

#include <opencv2/core.hpp>

namespace parallax::photo_handoff {

void enable(size_t budget_bytes);
bool enabled();
// Keeps the decoded photo (colour, as loadImageColor gives it) while the budget allows.
void put(const std::filesystem::path& file, const cv::Mat& colour);
// The photo kept for this file, removed from the handoff; empty when none is kept or the file changed.
cv::Mat take(const std::filesystem::path& file);
void clear();
size_t bytesHeld();

}  // namespace parallax::photo_handoff
