#include "widgets/region_panel.h"

#include <Eigen/Geometry>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>
#include <cmath>

namespace parallax::ui {

namespace {

QDoubleSpinBox* numberField(QWidget* parent, const QString& tip, double low) {
  auto* s = new QDoubleSpinBox(parent);
  s->setDecimals(4);
  s->setRange(low, 1e6);
  s->setSingleStep(0.05);
  s->setToolTip(tip);
  return s;
}

}  // namespace

RegionPanel::RegionPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  mode_ = new QComboBox(this);
  mode_->addItem(tr("Keep everything"), "off");
  mode_->addItem(tr("The photographed object (automatic)"), "auto");
  mode_->addItem(tr("A box set by hand"), "box");
  mode_->setToolTip(tr("Dense points outside the region are not matched or kept: the desk, the shelf and the room around an "
                       "object are left out, and the dense stage takes less time"));
  layout->addWidget(mode_);
  auto* form = new QFormLayout;
  const char* axis[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    auto* row = new QHBoxLayout;
    centre_[k] = numberField(this, tr("Where the box's centre lies along the model's %1 axis (model units)").arg(axis[k]), -1e6);
    size_[k] = numberField(this, tr("The box's length along its own axis %1 (model units)").arg(k + 1), 1e-4);
    row->addWidget(centre_[k]);
    row->addWidget(size_[k]);
    form->addRow(tr("Centre %1 / size %2").arg(axis[k]).arg(k + 1), row);
  }
  turn_ = new QDoubleSpinBox(this);
  turn_->setRange(-180, 180);
  turn_->setSuffix(tr(" deg"));
  turn_->setToolTip(tr("Turns the box about its up axis (its third), to line it up with the object"));
  form->addRow(tr("Turn about up"), turn_);
  layout->addLayout(form);
  auto* buttons = new QHBoxLayout;
  apply_ = new QPushButton(tr("Use this box"), this);
  apply_->setToolTip(tr("Keep only what lies in the box above; the dense stage and those after it run again"));
  reset_ = new QPushButton(tr("Reset to automatic"), this);
  reset_->setToolTip(tr("Go back to the box found from where the cameras look"));
  buttons->addWidget(apply_);
  buttons->addWidget(reset_);
  layout->addLayout(buttons);
  drag_ = new QPushButton(tr("Drag the box in the 3D view"), this);
  drag_->setCheckable(true);
  drag_->setToolTip(tr("Shows handles on the box: drag a side's handle to move that side, the middle one (with the middle "
                       "mouse button) to move the box, a side itself to turn it. Each drag is a change you can undo. "
                       "Turn it off to turn the view by clicking on the model again"));
  layout->addWidget(drag_);
  summary_ = new QLabel(this);
  summary_->setWordWrap(true);
  layout->addWidget(summary_);
  layout->addStretch(1);
  connect(mode_, qOverload<int>(&QComboBox::activated), this, [this] {
    const QString mode = mode_->currentData().toString();
    if (mode != "box") emit regionRequested(mode, shown_);
    updateEnabled();
  });
  connect(apply_, &QPushButton::clicked, this, [this] { emit regionRequested("box", fieldsBox()); });
  connect(reset_, &QPushButton::clicked, this, [this] { emit regionRequested("auto", shown_); });
  connect(drag_, &QPushButton::toggled, this, &RegionPanel::handlesToggled);
  showRegion("off", std::nullopt);
}

OrientedBox RegionPanel::fieldsBox() const {
  OrientedBox b = shown_;
  for (int k = 0; k < 3; ++k) {
    b.centre(k) = centre_[k]->value();
    b.size(k) = size_[k]->value();
  }
  const Eigen::Vector3d up = shown_.axes.row(2).transpose();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(turn_->value() * M_PI / 180.0, up).toRotationMatrix();
  b.axes = shown_.axes * turn.transpose();  // each row (an axis) turned about up
  return b;
}

void RegionPanel::showRegion(const QString& mode, const std::optional<OrientedBox>& box) {
  mode_->setCurrentIndex(std::max(0, mode_->findData(mode)));
  shown_ = box ? *box : OrientedBox();
  has_box_ = box.has_value();
  if (!has_box_ && drag_->isChecked()) drag_->setChecked(false);
  for (int k = 0; k < 3; ++k) {
    centre_[k]->setValue(shown_.centre(k));
    size_[k]->setValue(shown_.size(k));
  }
  turn_->setValue(0);
  if (mode == "off") summary_->setText(tr("Every dense point is kept."));
  else if (!box) summary_->setText(tr("The box is found when the dense stage runs."));
  else
    summary_->setText(tr("%1 box of %2 x %3 x %4 (model units).")
                          .arg(mode == "auto" ? tr("Automatic:") : tr("Set by hand:"))
                          .arg(shown_.size.x(), 0, 'g', 3)
                          .arg(shown_.size.y(), 0, 'g', 3)
                          .arg(shown_.size.z(), 0, 'g', 3));
  updateEnabled();
}

void RegionPanel::setBusy(bool busy) {
  busy_ = busy;
  updateEnabled();
}

void RegionPanel::updateEnabled() {
  const bool box = mode_->currentData().toString() == "box";
  mode_->setEnabled(!busy_);
  for (int k = 0; k < 3; ++k) centre_[k]->setEnabled(box && !busy_), size_[k]->setEnabled(box && !busy_);
  turn_->setEnabled(box && !busy_);
  apply_->setEnabled(box && !busy_);
  reset_->setEnabled(!busy_);
  drag_->setEnabled(has_box_ && !busy_);
}

}  // namespace parallax::ui
