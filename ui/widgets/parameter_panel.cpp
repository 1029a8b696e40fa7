#include "widgets/parameter_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>
#include <QToolButton>
#include <QVBoxLayout>
#include <cmath>

#include "base/error.h"
#include "base/subprocess.h"
#include "pipeline/executor.h"

namespace parallax::ui {

ParameterPanel::ParameterPanel(const Pipeline& pipeline, QWidget* parent) : QWidget(parent), pipeline_(pipeline) {
  auto* layout = new QVBoxLayout(this);
  title_ = new QLabel(tr("Select a stage in the project tree"), this);
  title_->setWordWrap(true);
  QFont f = title_->font();
  f.setBold(true);
  title_->setFont(f);
  layout->addWidget(title_);
  preset_row_ = new QWidget(this);
  auto* presetRow = new QHBoxLayout(preset_row_);
  presetRow->setContentsMargins(0, 0, 0, 0);
  presetRow->addWidget(new QLabel(tr("Preset:"), preset_row_));
  preset_ = new QComboBox(preset_row_);
  // In words; the value project.json and the command line use is the item's data.
  preset_->addItem(tr("Fast"), "fast");
  preset_->addItem(tr("Balanced"), "balanced");
  preset_->addItem(tr("High quality"), "high");
  preset_->setToolTip(tr("Fast / Balanced / High quality, for every stage of the project"));
  presetRow->addWidget(preset_, 1);
  layout->addWidget(preset_row_);
  form_ = new QFormLayout;
  layout->addLayout(form_);
  note_ = new QLabel(this);
  note_->setObjectName("panelNote");
  note_->setWordWrap(true);
  note_->setVisible(false);
  layout->addWidget(note_);
  // Parameters most people never need, folded away.
  more_ = new QToolButton(this);
  more_->setObjectName("moreParameters");
  more_->setText(tr("More"));
  more_->setCheckable(true);
  more_->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  more_->setArrowType(Qt::RightArrow);
  more_->setAutoRaise(true);
  layout->addWidget(more_);
  more_box_ = new QWidget(this);
  more_form_ = new QFormLayout(more_box_);
  more_form_->setContentsMargins(0, 0, 0, 0);
  more_box_->setVisible(false);
  layout->addWidget(more_box_);
  connect(more_, &QToolButton::toggled, this, &ParameterPanel::setMoreShown);
  error_ = new QLabel(this);
  error_->setStyleSheet("color: #d04040;");
  error_->setWordWrap(true);
  layout->addWidget(error_);
  auto* reset = new QPushButton(tr("Reset to defaults"), this);
  reset->setObjectName("resetDefaults");
  layout->addWidget(reset);
  layout->addStretch(1);
  connect(preset_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int i) {
    if (building_ || !project_ || i < 0) return;
    project_->preset = preset_->itemData(i).toString().toStdString();
    project_->save();
    rebuild();
    emit parametersChanged(QString::fromStdString(stage_));
  });
  connect(reset, &QPushButton::clicked, this, [this] {
    if (!project_ || (stage_.empty() && !executor_)) return;
    if (executor_) project_->executor.erase("slurm");
    else project_->stage(stage_).params = nlohmann::json::object();
    project_->save();
    rebuild();
    emit parametersChanged(QString::fromStdString(stage_));
  });
}

void ParameterPanel::showStage(Project* project, const std::string& stage) {
  project_ = project;
  executor_ = false;
  stage_ = pipeline_.find(stage) ? stage : "";
  rebuild();
}

void ParameterPanel::showExecutor(Project* project) {
  project_ = project;
  executor_ = project != nullptr;
  stage_.clear();
  rebuild();
}

const StageSchema* ParameterPanel::schema() const {
  if (executor_) return &executorSchema();
  const Stage* s = pipeline_.find(stage_);
  return s ? &s->schema() : nullptr;
}

QString ParameterPanel::setExecutorType(const std::string& type) {
  auto* box = qobject_cast<QComboBox*>(editorFor("type"));
  if (!executor_ || !box) return tr("not showing where the work runs");
  const int i = box->findData(QString::fromStdString(type));
  if (i < 0) return tr("unknown: use local or slurm");
  box->setCurrentIndex(i);
  return {};
}

QString ParameterPanel::executorNote() const { return note_->isVisible() ? note_->text() : QString(); }

// The first row of the executor's settings: this computer or the cluster. The cluster's settings
// below it are editable only when the cluster is chosen.
void ParameterPanel::addExecutorChoice() {
  const std::string type = project_->executor.value("type", "local");
  auto* box = new QComboBox(this);
  box->addItem(tr("This computer"), "local");
  box->addItem(tr("A Slurm cluster"), "slurm");
  box->setCurrentIndex(std::max(0, box->findData(QString::fromStdString(type))));
  const QString tip = tr("This computer: every task on this computer's cores.\nA Slurm cluster: each stage's tasks (photos, photo pairs, "
                         "depth maps) go to the cluster as one job array, and this window follows them. The project folder must be on a "
                         "disk the cluster's nodes share.\nOn the command line: --executor local | slurm");
  box->setToolTip(tip);
  box->setObjectName("param_type");
  auto* label = new QLabel(tr("Run the work on"), this);
  label->setToolTip(tip);
  form_->addRow(label, box);
  editors_["type"] = box;
  labels_["type"] = label->text();
  connect(box, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this, box](int i) {
    if (building_ || i < 0 || !project_) return;
    const std::string t = box->itemData(i).toString().toStdString();
    if (t == "local") project_->executor.erase("type");
    else project_->executor["type"] = t;
    project_->save();
    updateExecutorRows();  // not rebuild(): that would delete this list inside its own signal
    emit parametersChanged("executor");
  });
}

void ParameterPanel::updateExecutorRows() {
  const bool slurm = project_->executor.value("type", "local") == "slurm";
  for (const auto& [name, editor] : editors_)
    if (name != "type") editor->setEnabled(slurm);
  if (slurm && findOnPath("sbatch").empty())
    note_->setText(tr("Slurm's sbatch was not found on this computer: install Slurm's client tools (Debian: slurm-client) on a "
                      "machine of the cluster and open the project there, or run on this computer."));
  else if (slurm)
    note_->setText(tr("Each stage's tasks go to the cluster as job arrays; progress shows tasks done, running and pending. "
                      "Closing the window leaves queued jobs running: reopening the project follows them."));
  note_->setVisible(slurm);
}

QWidget* ParameterPanel::editorFor(const std::string& param) const {
  auto it = editors_.find(param);
  return it == editors_.end() ? nullptr : it->second;
}

QString ParameterPanel::labelFor(const std::string& param) const {
  auto it = labels_.find(param);
  return it == labels_.end() ? QString() : it->second;
}

bool ParameterPanel::isFolded(const std::string& param) const {
  const QWidget* e = editorFor(param);
  return e && e->parentWidget() == more_box_;
}

void ParameterPanel::setMoreShown(bool on) {
  if (more_->isChecked() != on) more_->setChecked(on);
  more_->setArrowType(on ? Qt::DownArrow : Qt::RightArrow);
  more_box_->setVisible(on);
}

QString ParameterPanel::apply(const ParamSpec& spec, const nlohmann::json& value) {
  const std::string why = spec.validate(value);
  if (!why.empty()) {
    const QString msg = QString::fromStdString(spec.name + ": " + why);
    error_->setText(msg);
    return msg;
  }
  error_->clear();
  if (!project_) return {};
  // The executor's settings do not follow the quality preset.
  const nlohmann::json def = spec.presetValue(executor_ ? Preset::Balanced : presetFromName(project_->preset));
  if (executor_ && !project_->executor.contains("slurm")) project_->executor["slurm"] = nlohmann::json::object();
  auto& params = executor_ ? project_->executor["slurm"] : project_->stage(stage_).params;
  if (value == def) params.erase(spec.name);
  else params[spec.name] = value;
  project_->save();
  emit parametersChanged(executor_ ? QString("executor") : QString::fromStdString(stage_));
  return {};
}

QString ParameterPanel::setValueText(const std::string& param, const QString& text) {
  if (executor_ && param == "type") return setExecutorType(text.toStdString());
  const StageSchema* sc = schema();
  const ParamSpec* spec = sc ? sc->find(param) : nullptr;
  if (!spec) return tr("unknown parameter");
  nlohmann::json v;
  try {
    v = spec->parse(text.toStdString());
  } catch (const Error& e) {
    error_->setText(QString::fromStdString(e.what()));
    return QString::fromStdString(e.what());
  }
  const QString r = apply(*spec, v);
  if (r.isEmpty()) rebuild();
  return r;
}

void ParameterPanel::rebuild() {
  building_ = true;
  while (form_->rowCount() > 0) form_->removeRow(0);
  while (more_form_->rowCount() > 0) more_form_->removeRow(0);
  editors_.clear();
  labels_.clear();
  error_->clear();
  note_->setVisible(false);
  const StageSchema* sc = schema();
  preset_row_->setVisible(!executor_);
  if (!project_ || !sc) {
    title_->setText(tr("Select a stage in the project tree"));
    building_ = false;
    return;
  }
  preset_->setCurrentIndex(std::max(0, preset_->findData(QString::fromStdString(project_->preset))));
  title_->setText(QString::fromStdString(sc->title) + (executor_ ? tr(" — settings") : tr(" — parameters")));
  nlohmann::json values;
  try {
    values = executor_ ? sc->resolve(Preset::Balanced, project_->executor.value("slurm", nlohmann::json::object()))
                       : pipeline_.resolveParams(*project_, stage_);
  } catch (const Error& e) {
    error_->setText(QString::fromStdString(e.what()));
    values = sc->resolve(executor_ ? Preset::Balanced : presetFromName(project_->preset), {});
  }
  if (executor_) addExecutorChoice();
  for (const auto& spec : sc->params) {
    QWidget* editor = nullptr;
    const nlohmann::json v = values[spec.name];
    const QString tip = QString::fromStdString(spec.helpSentence() + (spec.unit.empty() ? "" : " (" + spec.unit + ")") +
                                               ".\nDefault: " + valueToText(spec.def) + ". In project.json and the command line: " +
                                               sc->stage + "." + spec.name);
    QWidget* parent = spec.level == ParamLevel::More ? more_box_ : static_cast<QWidget*>(this);
    const ParamSpec* sp = &spec;
    switch (spec.type) {
      case ParamType::Int: {
        auto* box = new QSpinBox(parent);
        box->setRange(static_cast<int>(std::max(-1e9, spec.min)), static_cast<int>(std::min(1e9, spec.max)));
        box->setValue(v.get<int>());
        if (!spec.unit.empty()) box->setSuffix(" " + QString::fromStdString(spec.unit));
        connect(box, &QSpinBox::editingFinished, this, [this, box, sp] { if (!building_) apply(*sp, box->value()); });
        editor = box;
        break;
      }
      case ParamType::Float: {
        auto* box = new QDoubleSpinBox(parent);
        box->setDecimals(4);
        box->setRange(std::max(-1e9, spec.min), std::min(1e9, spec.max));
        box->setSingleStep(std::abs(v.get<double>()) > 1 ? 0.5 : 0.01);
        box->setValue(v.get<double>());
        if (!spec.unit.empty()) box->setSuffix(" " + QString::fromStdString(spec.unit));
        connect(box, &QDoubleSpinBox::editingFinished, this, [this, box, sp] { if (!building_) apply(*sp, box->value()); });
        editor = box;
        break;
      }
      case ParamType::Bool: {
        auto* box = new QCheckBox(parent);
        box->setChecked(v.get<bool>());
        connect(box, &QCheckBox::toggled, this, [this, sp](bool on) { if (!building_) apply(*sp, on); });
        editor = box;
        break;
      }
      case ParamType::Choice: {
        // Each choice in words, its value (what the CLI and project.json say) as the item's data.
        auto* box = new QComboBox(parent);
        for (size_t c = 0; c < spec.choices.size(); ++c)
          box->addItem(QString::fromStdString(c < spec.choice_labels.size() ? spec.choice_labels[c] : spec.choices[c]),
                       QString::fromStdString(spec.choices[c]));
        box->setCurrentIndex(std::max(0, box->findData(QString::fromStdString(v.get<std::string>()))));
        // Long choices must not push the label out of a narrow panel.
        box->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
        box->setMinimumContentsLength(10);
        connect(box, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this, sp, box](int i) {
          if (!building_ && i >= 0) apply(*sp, box->itemData(i).toString().toStdString());
        });
        editor = box;
        break;
      }
      case ParamType::Text: {
        auto* line = new QLineEdit(QString::fromStdString(v.get<std::string>()), parent);
        connect(line, &QLineEdit::editingFinished, this, [this, line, sp] { if (!building_) apply(*sp, line->text().toStdString()); });
        editor = line;
        break;
      }
    }
    editor->setToolTip(tip);
    editor->setObjectName(QString::fromStdString("param_" + spec.name));
    const QString text = QString::fromStdString(spec.label.empty() ? spec.name : spec.label);
    auto* label = new QLabel(text, parent);
    label->setToolTip(tip);
    label->setWordWrap(true);
    // One width for every label: a wrapped label left to its own size hint was laid out narrower
    // than the width its height was found for ("Largest descriptor distance" lost its third line).
    label->setFixedWidth(label->fontMetrics().averageCharWidth() * 18);
    (spec.level == ParamLevel::More ? more_form_ : form_)->addRow(label, editor);
    editors_[spec.name] = editor;
    labels_[spec.name] = text;
  }
  more_->setVisible(more_form_->rowCount() > 0);
  if (executor_) updateExecutorRows();
  building_ = false;
}

}  // namespace parallax::ui
