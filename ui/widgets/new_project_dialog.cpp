#include "widgets/new_project_dialog.h"

#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMimeData>
#include <QPushButton>

#include "io/image_metadata.h"

namespace parallax::ui {

NewProjectDialog::NewProjectDialog(QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("New project"));
  setAcceptDrops(true);
  auto* form = new QFormLayout(this);
  auto* intro = new QLabel(tr("Choose the folder with your photos (or drop it here). Take 10 or more photos "
                              "around the object, each overlapping the next by more than half."), this);
  intro->setWordWrap(true);
  form->addRow(intro);
  images_ = new QLineEdit(this);
  images_->setObjectName("imagesDir");
  auto* browse = new QPushButton(tr("Browse..."), this);
  auto* row = new QHBoxLayout;
  row->addWidget(images_, 1);
  row->addWidget(browse);
  form->addRow(tr("Photos:"), row);
  count_ = new QLabel(this);
  form->addRow(QString(), count_);
  project_ = new QLineEdit(this);
  project_->setObjectName("projectDir");
  form->addRow(tr("Project folder:"), project_);
  preset_ = new QComboBox(this);
  preset_->setObjectName("preset");
  preset_->addItem(tr("Fast"), "fast");
  preset_->addItem(tr("Balanced"), "balanced");
  preset_->addItem(tr("High quality"), "high");
  preset_->setCurrentIndex(1);
  preset_->setToolTip(tr("Fast: a quick preview; Balanced: good for most photos; High quality: most detail, slowest"));
  form->addRow(tr("Quality:"), preset_);
  auto* buttons = new QDialogButtonBox(this);
  buttons->addButton(tr("Create and run"), QDialogButtonBox::AcceptRole);
  buttons->addButton(QDialogButtonBox::Cancel);
  form->addRow(buttons);
  connect(buttons, &QDialogButtonBox::accepted, this, [this] {
    const QString problem = problemWithChoice();
    if (problem.isEmpty()) accept();
    else count_->setText(problem);
  });
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Folder of photos"), images_->text());
    if (!d.isEmpty()) setImagesDir(d);
  });
  connect(images_, &QLineEdit::textChanged, this, [this] { updateCount(); });
}

QString NewProjectDialog::imagesDir() const { return images_->text(); }
QString NewProjectDialog::projectDir() const { return project_->text(); }
QString NewProjectDialog::message() const { return count_->text(); }
QString NewProjectDialog::preset() const { return preset_->currentData().toString(); }

void NewProjectDialog::setImagesDir(const QString& dir) { images_->setText(dir); }

// Browsed, dropped or typed alike: the photo folder proposes a project folder beside it, unless
// the user wrote one of their own.
void NewProjectDialog::updateCount() {
  const QDir d(images_->text());
  int n = 0;
  for (const QFileInfo& f : d.entryInfoList(QDir::Files))
    if (isImageExtension(f.fileName().toStdString())) ++n;
  const bool found = !images_->text().trimmed().isEmpty() && d.exists();
  count_->setText(found ? tr("%1 photos found").arg(n) : tr("folder not found"));
  if (found && (project_->text().isEmpty() || project_->text() == proposed_)) {
    proposed_ = QDir::cleanPath(images_->text().trimmed()) + "-parallax";
    project_->setText(proposed_);
  }
}

QString NewProjectDialog::problemWithChoice() const {
  if (images_->text().trimmed().isEmpty() || !QDir(images_->text().trimmed()).exists())
    return tr("Choose the folder that holds your photos (Browse..., or drop it here).");
  if (project_->text().trimmed().isEmpty())
    return tr("Choose a project folder: where Parallax keeps what it makes from the photos.");
  return QString();
}

void NewProjectDialog::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void NewProjectDialog::dropEvent(QDropEvent* e) {
  for (const QUrl& u : e->mimeData()->urls()) {
    QFileInfo fi(u.toLocalFile());
    setImagesDir(fi.isDir() ? fi.absoluteFilePath() : fi.absolutePath());
    break;
  }
}

}  // namespace parallax::ui
