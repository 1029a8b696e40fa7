#pragma once
// Texture mapping (after Waechter, Moehrle & Goesele 2014, simplified): each face takes its colour
// from one photo, chosen by the face's size in that photo (resolution, viewing angle and distance in
// one number) against seams (iterated conditional modes on a Potts term); visibility by z-buffer.
// Faces that share a photo and an edge form charts, each copied with its surrounding pixels as padding
// into atlas pages; colours are levelled across seams by per-vertex offsets that fade into each
// chart. Faces no photo sees take the colour of their neighbours (never black).
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "base/progress.h"
#include "mesh/triangle_mesh.h"
#include "mvs/dense_view.h"
#include "texture/texture_page.h"

namespace parallax {

struct TextureOptions {
  double smoothness = 1.0;    // weight of a seam against the share of quality lost (0: best photo per face)
  int smoothing_rounds = 8;   // ICM rounds
  int page_size = 4096;       // atlas pages are at most this many pixels square
  int padding = 2;            // pixels of photo kept around each chart
  bool level_seams = true;
  int level_rounds = 30;      // offset diffusion rounds into each chart
  double min_cos = 0.1;       // faces seen at grazing angles (cosine under this) do not take that photo
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct TextureReport {
  size_t faces = 0, unseen_faces = 0, charts = 0, pages = 0, views = 0;
  int page_width = 0, page_height = 0;
  double atlas_fill = 0;     // share of atlas pixels used by charts
  double seam_edges_share = 0;
  nlohmann::json toJson() const;
};

struct TextureInput {
  DenseView view;
  cv::Mat image;  // BGR, view.width x view.height
};

// The data term of one photo: the faces it sees (in front in its z-buffer, inside the frame, not
// edge-on: cosine at least min_cos) and each face's area in its pixels (resolution, distance and
// viewing angle in one number). Needs the camera only, not the photo: a task of its own.
using FacesSeen = std::vector<std::pair<int, float>>;
// With a mask (CV_8U, the view's size), a face whose centre falls where it is 0 is not seen.
FacesSeen facesSeenBy(const TriangleMesh& mesh, const DenseView& view, double min_cos, const cv::Mat* mask = nullptr);

// Everything but the pixels: a photo per face, the charts, their places on the pages, the colour
// offsets along seams. Fills mesh.uvs, face_page, pages (names texture_0.png ...) and vertex colours;
// returns what each page holds (drawTexturePage draws it). `seen`: each view's facesSeenBy. Each
// photo a chart uses is read once, through `photos` (for the colours at its charts' corners), and
// must have its camera's size.
std::vector<TexturePage> layoutTexture(TriangleMesh& mesh, const std::vector<DenseView>& views, const std::vector<FacesSeen>& seen,
                                       const TextureOptions& options, const PhotoSource& photos, const Progress& progress,
                                       TextureReport& report);

// All of it in one process, the photos in memory: layoutTexture, then every page drawn; returns the
// pages (BGR). `seen`: each view's facesSeenBy, computed elsewhere (tasks); null: computed here.
std::vector<cv::Mat> textureMesh(TriangleMesh& mesh, const std::vector<TextureInput>& views, const TextureOptions& options,
                                 const Progress& progress, TextureReport& report, const std::vector<FacesSeen>* seen = nullptr);

}  // namespace parallax
