#pragma once
// The project tree: mirrors the project document (Images, Cameras, Features, Matches, Sparse cloud,
// and the stages still to come), each item with its status and counts.
#include <QTreeWidget>

#include <nlohmann/json.hpp>

#include "project/project.h"

namespace parallax::ui {

class ProjectTree : public QTreeWidget {
  Q_OBJECT
 public:
  explicit ProjectTree(QWidget* parent = nullptr);
  void refresh(const Project* project);
  // Item for a key: "images", "cameras", "features", "match", "sfm", "stereo", "dense", "mesh", "texture".
  QTreeWidgetItem* item(const QString& key) const;
  static QString stageOf(QTreeWidgetItem* item);  // pipeline stage shown by the item ("" for none)

 private:
  void addStereoTable(const nlohmann::json& summary);

 signals:
  void stageSelected(QString stage);
  void itemSelected(QString key);  // the item's key, as item() takes it
};

}  // namespace parallax::ui
