#pragma once
// Image browser: thumbnails of the project's photos; the selected photo with its keypoints; the
// verified matches between two photos side by side; or the photo's depth map or normal map from the
// dense stage.
#include <QWidget>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/database.h"
#include "project/project.h"

class QListWidget;
class QLabel;
class QPainter;
class QComboBox;

namespace parallax::ui {

class ImageBrowser : public QWidget {
  Q_OBJECT
 public:
  explicit ImageBrowser(QWidget* parent = nullptr);
  void setProject(const Project* project);
  // Shows one image with its keypoints; with other_image_id >= 0 the verified matches of the pair.
  void showImage(int image_id, int other_image_id = -1);
  int keypointsShown() const { return keypoints_shown_; }
  int matchesShown() const { return matches_shown_; }
  QImage currentPicture() const;
  // "photo" (keypoints / matches), "depth", "normal" or "why" (why pixels have no depth): what
  // showImage draws.
  void setMapMode(const QString& mode);
  QString mapMode() const { return map_mode_; }
  double mapCoverage() const { return map_coverage_; }  // share of the shown map's pixels with an estimate
  double maskedShare() const { return masked_share_; }  // share of the shown photo its mask leaves out
  QString caption() const;

 private:
  void loadGeometries();
  const Project* project_ = nullptr;
  std::vector<std::string> shown_names_;  // thumbnails on screen, to skip re-decoding them
  std::map<std::pair<int, int>, TwoViewGeometry> geometries_;  // verified pairs, read once per refresh
  QListWidget* thumbs_;
  QComboBox* partner_;
  QComboBox* show_;
  QString map_mode_ = "photo";
  double map_coverage_ = 0, masked_share_ = 0;
  void drawMask(QPainter& painter, const ProjectImage& image, QSize size);
  bool showMap(const ProjectImage& image);
  bool showVerdicts(const ProjectImage& image, const std::filesystem::path& file);
  QLabel* view_;
  QLabel* caption_;
  int keypoints_shown_ = 0, matches_shown_ = 0;
  int current_ = -1;
};

}  // namespace parallax::ui
