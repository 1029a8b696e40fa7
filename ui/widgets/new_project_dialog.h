#pragma once
// The new-project flow for non-experts: pick (or drop) a folder of photos, pick a preset, Run.
#include <QDialog>

class QLineEdit;
class QComboBox;
class QLabel;

namespace parallax::ui {

class NewProjectDialog : public QDialog {
  Q_OBJECT
 public:
  explicit NewProjectDialog(QWidget* parent = nullptr);
  QString imagesDir() const;
  QString projectDir() const;
  QString preset() const;
  void setImagesDir(const QString& dir);

 protected:
  void dragEnterEvent(class QDragEnterEvent* e) override;
  void dropEvent(class QDropEvent* e) override;

 private:
  void updateCount();
  QLineEdit* images_;
  QLineEdit* project_;
  QComboBox* preset_;
  QLabel* count_;
};

}  // namespace parallax::ui
