#include "widgets/export_dialog.h"

#include <QCheckBox>
#include <QDialogButtonBox>
#include <QLabel>
#include <QVBoxLayout>

namespace parallax::ui {

QString exportPreview(const Project& project) {
  auto summary = [&](const char* stage) -> const nlohmann::json* {
    auto it = project.stages.find(stage);
    return it == project.stages.end() || it->second.status == "never" ? nullptr : &it->second.summary;
  };
  QString text;
  // The model exported is the textured one, made from the repaired mesh.
  const nlohmann::json* holes = summary("holes");
  const nlohmann::json* mesh = holes ? holes : summary("mesh");
  if (mesh)
    text += QObject::tr("The model: %L1 triangles, %L2 vertices%3.\n")
                .arg(mesh->value("faces", 0))
                .arg(mesh->value("vertices", 0))
                .arg(holes ? QObject::tr(", %1 hole(s) left open").arg(holes->value("open_after", 0)) : QString());
  else
    text += QObject::tr("There is no mesh yet: the run goes through the dense cloud, mesh, holes and texture first.\n");
  if (const nlohmann::json* t = summary("texture"))
    text += QObject::tr("Texture: %1 image(s) of %2 x %2 pixels.\n").arg(t->value("pages", 0)).arg(t->value("page_width", 0));
  text += QObject::tr("Files go to %1").arg(QString::fromStdString(project.exportDir().string()));
  return text;
}

ExportDialog::ExportDialog(const Pipeline& pipeline, const Project& project, QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("Export the model"));
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(new QLabel(tr("Formats to write:"), this));
  const Stage* stage = pipeline.find("export");
  nlohmann::json values;
  try {
    values = pipeline.resolveParams(project, "export");
  } catch (const std::exception&) {
    values = stage->schema().resolve(presetFromName(project.preset), {});
  }
  for (const auto& spec : stage->schema().params) {
    if (spec.type != ParamType::Bool) continue;
    auto* box = new QCheckBox(QString::fromStdString(spec.label), this);
    box->setObjectName(QString::fromStdString("export_" + spec.name));
    box->setChecked(values.value(spec.name, false));
    box->setToolTip(QString::fromStdString(spec.helpSentence()));
    layout->addWidget(box);
    boxes_[spec.name] = box;
  }
  preview_ = new QLabel(exportPreview(project), this);
  preview_->setObjectName("exportPreview");
  preview_->setWordWrap(true);
  preview_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(preview_);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Cancel, this);
  buttons->addButton(tr("Export"), QDialogButtonBox::AcceptRole);
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  layout->addWidget(buttons);
}

nlohmann::json ExportDialog::choices() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, box] : boxes_) j[name] = box->isChecked();
  return j;
}

void ExportDialog::setChoice(const std::string& param, bool on) {
  if (auto it = boxes_.find(param); it != boxes_.end()) it->second->setChecked(on);
}

QString ExportDialog::preview() const { return preview_->text(); }

}  // namespace parallax::ui
