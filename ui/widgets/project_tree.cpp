#include "widgets/project_tree.h"

#include <QHeaderView>
#include <set>

namespace parallax::ui {

namespace {
const char* kKeys[][3] = {
    // key, label, stage whose parameters the item shows
    {"images", "Images", "import"},     {"cameras", "Cameras", "import"}, {"features", "Features", "features"},
    {"match", "Matches", "match"},      {"sfm", "Sparse cloud", "sfm"},   {"stereo", "Stereo rig cloud", "stereo-rig"},
    {"dense", "Dense cloud", "dense"},
    {"mesh", "Mesh", "mesh"},           {"holes", "Holes", "holes"},      {"texture", "Texture", "texture"},
    {"export", "Exported model", "export"},
};
}

ProjectTree::ProjectTree(QWidget* parent) : QTreeWidget(parent) {
  setColumnCount(2);
  setHeaderLabels({tr("Item"), tr("Status")});
  header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  header()->setStretchLastSection(true);
  // Wide enough for "12 / 12 registered, 4521 points" beside the item names at the default size.
  setMinimumWidth(360);
  setRootIsDecorated(true);
  for (const auto& k : kKeys) {
    auto* it = new QTreeWidgetItem(this, {tr(k[1]), tr("—")});
    it->setData(0, Qt::UserRole, QString(k[0]));
    it->setData(0, Qt::UserRole + 1, QString(k[2]));
  }
  connect(this, &QTreeWidget::currentItemChanged, this, [this](QTreeWidgetItem* cur, QTreeWidgetItem*) {
    if (!cur) return;
    emit stageSelected(stageOf(cur));
    emit itemSelected(cur->data(0, Qt::UserRole).toString());
  });
}

QTreeWidgetItem* ProjectTree::item(const QString& key) const {
  for (int i = 0; i < topLevelItemCount(); ++i)
    if (topLevelItem(i)->data(0, Qt::UserRole).toString() == key) return topLevelItem(i);
  return nullptr;
}

QString ProjectTree::stageOf(QTreeWidgetItem* item) { return item ? item->data(0, Qt::UserRole + 1).toString() : QString(); }

void ProjectTree::refresh(const Project* p) {
  auto set = [this](const char* key, const QString& text) {
    item(key)->setText(1, text);
    item(key)->setToolTip(1, text);
  };
  for (const auto& k : kKeys) item(k[0])->setText(1, tr("—"));
  // A stereo-rig project makes its dense cloud with stereo-rig; the others with dense.
  const bool stereo = p && p->isStereo();
  item("stereo")->setHidden(!stereo);
  item("dense")->setHidden(stereo);
  qDeleteAll(item("stereo")->takeChildren());
  if (!p) return;
  auto status = [&](const std::string& stage) -> const StageRecord* {
    auto it = p->stages.find(stage);
    return it == p->stages.end() ? nullptr : &it->second;
  };
  const int usable = p->usableImages();
  if (p->images.empty()) set("images", tr("not imported"));
  else set("images", tr("%1 usable / %2").arg(usable).arg(p->images.size()));
  std::set<int> cams;
  for (const auto& im : p->images)
    if (im.usable()) cams.insert(im.camera_id);
  set("cameras", p->images.empty() ? tr("—") : tr("%1 camera(s)").arg(cams.size()));
  auto stale = [](const StageRecord* r) { return r && r->status == "stale" ? QObject::tr(" (out of date)") : QString(); };
  if (const auto* r = status("features"); r && r->status != "never")
    set("features", tr("%1 per image").arg(r->summary.value("features_per_image", 0.0), 0, 'f', 0) + stale(r));
  else set("features", tr("not run"));
  if (const auto* r = status("match"); r && r->status != "never")
    set("match", tr("%1 verified pairs").arg(r->summary.value("verified_pairs", 0)) + stale(r));
  else set("match", tr("not run"));
  if (const auto* r = status("sfm"); r && r->status != "never")
    set("sfm", tr("%1 / %2 registered, %3 points")
                   .arg(r->summary.value("registered", 0))
                   .arg(r->summary.value("images", 0))
                   .arg(r->summary.value("points", 0)) + stale(r));
  else set("sfm", tr("not run"));
  if (const auto* r = status("dense"); r && r->status != "never")
    set("dense", tr("%1 points from %2 / %3 views")
                     .arg(r->summary.value("points", 0))
                     .arg(r->summary.value("depth_maps", 0))
                     .arg(r->summary.value("views", 0)) + stale(r));
  else set("dense", tr("not run"));
  if (const auto* r = status("stereo-rig"); r && r->status != "never") {
    set("stereo", tr("%1 points from %2 keyframes").arg(r->summary.value("points", 0)).arg(r->summary.value("keyframes", 0)) + stale(r));
    addStereoTable(r->summary);
  } else set("stereo", tr("not run"));
  if (const auto* r = status("mesh"); r && r->status != "never")
    set("mesh", tr("%1 vertices, %2 faces, %3 pieces")
                    .arg(r->summary.value("vertices", 0))
                    .arg(r->summary.value("faces", 0))
                    .arg(r->summary.value("components", 0)) + stale(r));
  else set("mesh", tr("not run"));
  if (const auto* r = status("holes"); r && r->status != "never")
    set("holes", tr("%1 filled, %2 open").arg(r->summary.value("filled", 0)).arg(r->summary.value("open_after", 0)) + stale(r));
  else set("holes", tr("not run"));
  if (const auto* r = status("texture"); r && r->status != "never")
    set("texture", tr("%1 image(s) of %2 px").arg(r->summary.value("pages", 0)).arg(r->summary.value("page_width", 0)) + stale(r));
  else set("texture", tr("not run"));
  if (const auto* r = status("export"); r && r->status != "never")
    set("export", tr("%1 files in export/").arg(r->summary.contains("files") ? int(r->summary["files"].size()) : 0) + stale(r));
  else set("export", tr("not run"));
  // Known cameras: the sparse stages were given, not computed.
  if (const auto* r = status("sfm"); r && r->status == "provided") {
    set("sfm", tr("%1 known cameras (given)").arg(r->summary.value("registered", 0)));
    set("features", tr("not needed (cameras given)"));
    set("match", tr("not needed (cameras given)"));
  }
}

void ProjectTree::addStereoTable(const nlohmann::json& summary) {
  // The per-step table of the stereo fusion, per keyframe (mean): points kept and time spent.
  QTreeWidgetItem* parent = item("stereo");
  const nlohmann::json m = summary.value("per_keyframe_mean", nlohmann::json::object());
  if (!m.contains("points") || !m.contains("ms")) return;
  const auto& pts = m["points"];
  const auto& pct = m["percent_accepted"];
  const auto& ms = m["ms"];
  auto row = [&](const QString& label, const QString& value, const QString& why) {
    auto* it = new QTreeWidgetItem(parent, {label, value});
    it->setData(0, Qt::UserRole, QString("stereo"));
    it->setData(0, Qt::UserRole + 1, QString("stereo-rig"));
    it->setToolTip(0, why);
    it->setToolTip(1, why);
  };
  auto count = [&](const char* key, const char* share) {
    QString v = QString::number(pts.value(key, 0L));
    if (share) v += tr(" (%1 %)").arg(pct.value(share, 0.0), 0, 'f', 2);
    return v;
  };
  row(tr("Points per keyframe: stereo"), count("disparity", nullptr), tr("Pixels with a disparity (a 3D point) per keyframe, on average"));
  row(tr("… agree in 3D"), count("geometric", "geometric"), tr("Points that the neighbouring keyframes' own stereo puts at the same place"));
  row(tr("… look alike"), count("photometric", "photometric"), tr("Points whose neighbourhood looks the same in the neighbouring keyframes (moving cars drop out here)"));
  row(tr("… kept"), count("fused", "fused"), tr("Points left after the stray-point filter and the voxel grid"));
  row(tr("Time per keyframe"), tr("%1 ms").arg(ms.value("total", 0.0), 0, 'f', 0),
      tr("Stereo matching %1 ms, multi-view checks %2 ms, outliers %3 ms, voxel grid %4 ms")
          .arg(ms.value("stereo", 0.0), 0, 'f', 1)
          .arg(ms.value("multiview", 0.0), 0, 'f', 1)
          .arg(ms.value("outliers", 0.0), 0, 'f', 1)
          .arg(ms.value("voxel", 0.0), 0, 'f', 1));
  parent->setExpanded(true);
}

}  // namespace parallax::ui
