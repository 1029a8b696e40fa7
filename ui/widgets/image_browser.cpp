#include "widgets/image_browser.h"

#include <algorithm>

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPainter>
#include <QVBoxLayout>

#include <opencv2/imgproc.hpp>

#include "io/database.h"
#include "io/image_codec.h"
#include "io/image_metadata.h"
#include "io/photo_masks.h"
#include "mvs/map_pictures.h"

namespace parallax::ui {

namespace {
QImage toQImage(const cv::Mat& bgr) {
  QImage img(bgr.data, bgr.cols, bgr.rows, static_cast<int>(bgr.step), QImage::Format_BGR888);
  return img.copy();
}
}  // namespace

ImageBrowser::ImageBrowser(QWidget* parent) : QWidget(parent) {
  auto* layout = new QHBoxLayout(this);
  thumbs_ = new QListWidget(this);
  thumbs_->setViewMode(QListView::IconMode);
  thumbs_->setIconSize(QSize(96, 72));
  thumbs_->setResizeMode(QListView::Adjust);
  thumbs_->setMaximumWidth(260);
  layout->addWidget(thumbs_);
  auto* right = new QVBoxLayout;
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel(tr("Show:"), this));
  show_ = new QComboBox(this);
  show_->setObjectName("imageShows");
  show_->addItem(tr("Photo"), "photo");
  show_->addItem(tr("Depth map"), "depth");
  show_->addItem(tr("Normal map"), "normal");
  show_->addItem(tr("Why no depth"), "why");
  show_->setItemData(3, tr("Which parts of the photo could not be matched, and why: too flat, too dark, too noisy, or no other photo agreed"),
                     Qt::ToolTipRole);
  show_->setToolTip(tr("The photo with its features and matches, or what the dense stage measured in it: the distance "
                       "to the surface (near red, far blue) or the surface's direction; black where nothing was measured"));
  row->addWidget(show_);
  row->addWidget(new QLabel(tr("  Matches with:"), this));
  partner_ = new QComboBox(this);
  row->addWidget(partner_, 1);
  right->addLayout(row);
  view_ = new QLabel(this);
  view_->setAlignment(Qt::AlignCenter);
  view_->setMinimumSize(320, 200);
  right->addWidget(view_, 1);
  caption_ = new QLabel(this);
  right->addWidget(caption_);
  layout->addLayout(right, 1);
  connect(thumbs_, &QListWidget::currentRowChanged, this, [this](int row) {
    if (row < 0 || !project_) return;
    showImage(thumbs_->item(row)->data(Qt::UserRole).toInt(), -1);
  });
  connect(show_, QOverload<int>::of(&QComboBox::activated), this, [this](int idx) { setMapMode(show_->itemData(idx).toString()); });
  connect(partner_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int idx) {
    if (idx < 0 || current_ < 0) return;
    showImage(current_, partner_->itemData(idx).toInt());
  });
}

void ImageBrowser::loadGeometries() {
  geometries_.clear();
  if (!project_) return;
  try {
    Database db(project_->databasePath());
    geometries_ = db.readAllTwoViewGeometries();
  } catch (const std::exception&) {
  }
}

void ImageBrowser::setProject(const Project* project) {
  project_ = project;
  current_ = -1;
  loadGeometries();
  std::vector<std::string> names;
  if (project_)
    for (const auto& im : project_->images)
      if (im.usable()) names.push_back(im.name);
  // Decoding every photo for its thumbnail is slow: only when the set of photos changed.
  if (names == shown_names_ && thumbs_->count() == static_cast<int>(names.size())) return;
  shown_names_ = names;
  thumbs_->clear();
  if (!project_) return;
  for (const auto& im : project_->images) {
    if (!im.usable()) continue;
    auto* item = new QListWidgetItem(QString::fromStdString(im.name), thumbs_);
    item->setData(Qt::UserRole, im.image_id);
    try {
      cv::Mat m = loadImageColor(project_->imageDir() / im.name);
      cv::Mat small;
      const double s = 96.0 / std::max(m.cols, m.rows);
      cv::resize(m, small, cv::Size(), s, s, cv::INTER_AREA);
      item->setIcon(QIcon(QPixmap::fromImage(toQImage(small))));
    } catch (const std::exception&) {
    }
  }
}

QString ImageBrowser::caption() const { return caption_->text(); }

// The photo's mask (import.masks), where it has one: what it leaves out drawn darkened.
void ImageBrowser::drawMask(QPainter& painter, const ProjectImage& image, QSize size) {
  masked_share_ = 0;
  if (image.mask.empty()) return;
  cv::Mat mask;
  try {
    mask = readPhotoMask(image.mask, size.width(), size.height());
  } catch (const std::exception& e) {
    caption_->setText(QString::fromStdString(e.what()));
    return;
  }
  QImage shade(mask.cols, mask.rows, QImage::Format_ARGB32);
  for (int y = 0; y < mask.rows; ++y) {
    auto* row = reinterpret_cast<QRgb*>(shade.scanLine(y));
    for (int x = 0; x < mask.cols; ++x) row[x] = mask.at<uint8_t>(y, x) ? qRgba(0, 0, 0, 0) : qRgba(30, 10, 40, 190);
  }
  painter.drawImage(0, 0, shade);
  masked_share_ = 1.0 - static_cast<double>(cv::countNonZero(mask)) / std::max<size_t>(1, mask.total());
}

void ImageBrowser::setMapMode(const QString& mode) {
  map_mode_ = mode;
  const int i = show_->findData(mode);
  if (i >= 0 && show_->currentIndex() != i) show_->setCurrentIndex(i);
  partner_->setEnabled(mode == "photo");
  if (current_ >= 0) showImage(current_, mode == "photo" ? partner_->currentData().toInt() : -1);
}

bool ImageBrowser::showMap(const ProjectImage& im) {
  map_coverage_ = 0;
  const bool depth = map_mode_ == "depth";
  // PMVS grows patches, not a depth map per photo: maps left by an earlier PatchMatch run would
  // not belong to the cloud on show.
  if (project_->isStereo()) {
    view_->clear();
    caption_->setText(tr("%1: a stereo-rig project makes a disparity per keyframe, not a %2 per photo (see the stereo rig cloud)")
                          .arg(QString::fromStdString(im.name), depth ? tr("depth map") : tr("normal map")));
    return false;
  }
  const auto rec = project_->stages.find("dense");
  if (rec != project_->stages.end() && rec->second.status == "done" && rec->second.summary.value("method", std::string()) == "pmvs") {
    view_->clear();
    caption_->setText(tr("%1: the dense cloud was made by PMVS, which makes no %2 per photo (its patches are the dense cloud)")
                          .arg(QString::fromStdString(im.name), depth ? tr("depth map") : tr("normal map")));
    return false;
  }
  const DenseMapFiles files = denseMapFiles(project_->denseDir(), im.name);
  if (map_mode_ == "why") return showVerdicts(im, files.verdicts);
  const std::filesystem::path& file = depth ? files.depth : files.normal;
  if (file.empty()) {
    view_->clear();
    caption_->setText(tr("%1: no %2 yet (run the dense stage)").arg(QString::fromStdString(im.name), depth ? tr("depth map") : tr("normal map")));
    return false;
  }
  MapPictureStats st;
  cv::Mat picture;
  try {
    picture = depth ? depthPicture(readDepthMap(file), &st) : normalPicture(readNormalMap(file), &st);
  } catch (const std::exception& e) {
    caption_->setText(QString::fromStdString(e.what()));
    return false;
  }
  map_coverage_ = st.covered;
  const QImage img = toQImage(picture);
  view_->setPixmap(QPixmap::fromImage(img).scaled(view_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
  caption_->setText(depth ? tr("%1: depth map, %2 x %3 px, %4 % measured, from %5 (red) to %6 (blue) scene units")
                                .arg(QString::fromStdString(im.name)).arg(picture.cols).arg(picture.rows)
                                .arg(100 * st.covered, 0, 'f', 0).arg(st.near, 0, 'g', 3).arg(st.far, 0, 'g', 3)
                          : tr("%1: normal map, %2 x %3 px, %4 % measured (facing the camera: blue)")
                                .arg(QString::fromStdString(im.name)).arg(picture.cols).arg(picture.rows)
                                .arg(100 * st.covered, 0, 'f', 0));
  return true;
}

bool ImageBrowser::showVerdicts(const ProjectImage& im, const std::filesystem::path& file) {
  const QString name = QString::fromStdString(im.name);
  if (file.empty()) {
    view_->clear();
    caption_->setText(tr("%1: nothing to say yet (run the dense stage; PMVS and older projects make no such picture)").arg(name));
    return false;
  }
  double shares[kVerdictKinds];
  cv::Mat picture;
  try {
    picture = verdictPicture(readImage(file, ImageMode::Grey), shares);
  } catch (const std::exception& e) {
    caption_->setText(QString::fromStdString(e.what()));
    return false;
  }
  map_coverage_ = shares[0];
  view_->setPixmap(QPixmap::fromImage(toQImage(picture)).scaled(view_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
  const auto pct = [&](int k) { return QString::number(100 * shares[k], 'f', 0); };
  caption_->setText(tr("%1: matched %2 % (green); flat %3 % (grey), too dark %4 % (blue), too noisy %5 % (orange), "
                       "no other photo agreed %6 % (red), outside the region or mask %7 % (purple)")
                        .arg(name, pct(0), pct(1), pct(2), pct(3), pct(4), pct(6)));
  return true;
}

QImage ImageBrowser::currentPicture() const { return view_->pixmap(Qt::ReturnByValue).toImage(); }

void ImageBrowser::showImage(int image_id, int other) {
  if (!project_) return;
  keypoints_shown_ = matches_shown_ = 0;
  const ProjectImage* a = nullptr;
  const ProjectImage* b = nullptr;
  for (const auto& im : project_->images) {
    if (im.image_id == image_id) a = &im;
    if (im.image_id == other) b = &im;
  }
  if (!a) return;
  if (current_ != image_id) {
    // The images this one matched with, most verified matches first.
    current_ = image_id;
    const QSignalBlocker block(partner_);
    partner_->clear();
    partner_->addItem(tr("(keypoints only)"), -1);
    std::vector<std::pair<int, int>> partners;  // (matches, image id)
    for (const auto& [key, g] : geometries_) {
      if (key.first == image_id) partners.push_back({static_cast<int>(g.inliers.size()), key.second});
      if (key.second == image_id) partners.push_back({static_cast<int>(g.inliers.size()), key.first});
    }
    std::sort(partners.rbegin(), partners.rend());
    for (const auto& [n, id] : partners)
      for (const auto& im : project_->images)
        if (im.image_id == id) partner_->addItem(tr("%1 (%2 matches)").arg(QString::fromStdString(im.name)).arg(n), id);
  }
  {
    const QSignalBlocker block(partner_);
    partner_->setCurrentIndex(std::max(0, partner_->findData(other)));
  }
  if (map_mode_ != "photo") {
    showMap(*a);
    return;
  }
  std::vector<Keypoint> ka, kb;
  std::vector<FeatureMatch> inliers;
  try {
    Database db(project_->databasePath());
    ka = db.readKeypoints(a->image_id);
    if (b) {
      kb = db.readKeypoints(b->image_id);
      auto it = geometries_.find({std::min(a->image_id, b->image_id), std::max(a->image_id, b->image_id)});
      if (it != geometries_.end()) {
        inliers = it->second.inliers;
        if (a->image_id > b->image_id)
          for (auto& m : inliers) std::swap(m.first, m.second);
      }
    }
  } catch (const std::exception&) {
  }
  QImage ia, ib;
  try {
    ia = toQImage(loadImageColor(project_->imageDir() / a->name));
    if (b) ib = toQImage(loadImageColor(project_->imageDir() / b->name));
  } catch (const std::exception& e) {
    caption_->setText(QString::fromStdString(e.what()));
    return;
  }
  QImage canvas(ia.width() + (b ? ib.width() : 0), std::max(ia.height(), b ? ib.height() : 0), QImage::Format_RGB888);
  canvas.fill(Qt::black);
  QPainter p(&canvas);
  p.drawImage(0, 0, ia);
  if (b) p.drawImage(ia.width(), 0, ib);
  p.setRenderHint(QPainter::Antialiasing);
  const double pen = std::max(1.0, ia.width() / 600.0);
  if (!b) {
    p.setPen(QPen(QColor(80, 255, 80), pen));
    for (const auto& k : ka) p.drawEllipse(QPointF(k.x, k.y), std::max(2.0, 2.0 * k.scale), std::max(2.0, 2.0 * k.scale));
    keypoints_shown_ = static_cast<int>(ka.size());
    drawMask(p, *a, ia.size());
    caption_->setText(masked_share_ > 0 ? tr("%1: %2 keypoints; its mask leaves %3 % out (darkened)")
                                              .arg(QString::fromStdString(a->name)).arg(ka.size()).arg(100 * masked_share_, 0, 'f', 0)
                                        : tr("%1: %2 keypoints").arg(QString::fromStdString(a->name)).arg(ka.size()));
  } else {
    p.setPen(QPen(QColor(255, 210, 60), pen));
    for (const auto& m : inliers) {
      if (m.first >= ka.size() || m.second >= kb.size()) continue;
      p.drawLine(QPointF(ka[m.first].x, ka[m.first].y), QPointF(kb[m.second].x + ia.width(), kb[m.second].y));
      ++matches_shown_;
    }
    caption_->setText(tr("%1 - %2: %3 verified matches").arg(QString::fromStdString(a->name), QString::fromStdString(b->name)).arg(matches_shown_));
  }
  p.end();
  view_->setPixmap(QPixmap::fromImage(canvas).scaled(view_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
}

}  // namespace parallax::ui
