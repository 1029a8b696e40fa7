#pragma once
// The incremental mapper's choice of the next image to register: per unregistered image, how many
// of its features match a triangulated feature of a registered image. Kept up to date instead of
// recounted: after each step only the images next (in the pair graph) to an image whose set of
// triangulated features changed are counted again, so a step costs what changed, not the whole
// collection (a full recount per registration grows with the square of the photo count).
#include <cstdint>
#include <functional>
#include <map>
#include <utility>
#include <vector>

#include "scene/reconstruction.h"
#include "sfm/correspondence_graph.h"

namespace parallax {

class NextBestView {
 public:
  explicit NextBestView(const CorrespondenceGraph& graph);

  // (visible features, image id) of every unregistered image with at least min_visible, that
  // `skip` does not exclude; best first, ties by the smaller id. One object per model being built.
  std::vector<std::pair<int, int>> candidates(const Reconstruction& rec, const std::function<bool(int)>& skip, int min_visible);

  // The count from scratch (what candidates keeps up to date).
  static int countVisible(const Reconstruction& rec, const CorrespondenceGraph& graph, int image_id);

  int recounted() const { return recounted_; }  // images counted again so far (for tests and timing)

 private:
  const CorrespondenceGraph& graph_;
  std::map<int, std::vector<int>> neighbours_;
  std::map<int, uint64_t> state_;  // per image: a hash of its triangulated features (0: unregistered)
  std::map<int, int> visible_;     // per unregistered image
  int recounted_ = 0;
};

}  // namespace parallax
