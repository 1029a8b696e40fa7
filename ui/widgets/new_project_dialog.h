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
  // What keeps Create from going ahead, in words (empty: nothing). Create shows it instead of closing.
  QString problemWithChoice() const;
  QString message() const;

 protected:
  void dragEnterEvent(class QDragEnterEvent* e) override;
  void dropEvent(class QDropEvent* e) override;

 private:
  void updateCount();
  QLineEdit* images_;
  QLineEdit* project_;
  QComboBox* preset_;
  QLabel* count_;
  QString proposed_;  // the project folder last proposed from the photo folder
};

}  // namespace parallax::ui
