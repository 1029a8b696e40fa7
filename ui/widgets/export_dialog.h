#pragma once
// File > Export...: the export stage's formats as check boxes (generated from its schema, with
// their labels and help), and a preview of what will be written and where.
#include <QDialog>
#include <map>
#include <string>

#include "pipeline/pipeline.h"

class QCheckBox;
class QLabel;

namespace parallax::ui {

class ExportDialog : public QDialog {
  Q_OBJECT
 public:
  ExportDialog(const Pipeline& pipeline, const Project& project, QWidget* parent = nullptr);
  // The export stage's switches as chosen: {"obj": true, "stl": false, ...}.
  nlohmann::json choices() const;
  void setChoice(const std::string& param, bool on);
  QString preview() const;

 private:
  std::map<std::string, QCheckBox*> boxes_;
  QLabel* preview_;
};

// What the export will hold, in words: faces, vertices, texture images, the folder.
QString exportPreview(const Project& project);

}  // namespace parallax::ui
