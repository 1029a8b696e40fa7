#include "widgets/hole_commands.h"

#include <QObject>

#include "pipeline/hole_edits.h"

namespace parallax::ui {

FillHolesCommand::FillHolesCommand(std::filesystem::path dir, std::vector<int> ids, std::function<void()> changed,
                                   bool already_applied)
    : dir_(std::move(dir)), ids_(std::move(ids)), changed_(std::move(changed)), skip_redo_(already_applied) {
  QStringList names;
  for (int id : ids_) names << QString::number(id);
  setText(ids_.size() == 1 ? QObject::tr("fill hole %1").arg(names.first())
                           : QObject::tr("fill %1 holes").arg(ids_.size()));
}

void FillHolesCommand::redo() {
  if (skip_redo_) {
    skip_redo_ = false;
    return;
  }
  const Project project = Project::open(dir_);
  std::vector<HoleEdit> edits = readHoleEdits(project);
  for (int id : ids_) edits.push_back({id});
  writeHoleEdits(project, edits);
  if (changed_) changed_();
}

void FillHolesCommand::undo() {
  const Project project = Project::open(dir_);
  std::vector<HoleEdit> edits = readHoleEdits(project);
  // The stack undoes in order, so this command's fills are the last ones in the list.
  for (size_t k = ids_.size(); k-- > 0;) {
    if (edits.empty() || edits.back().hole != ids_[k]) break;
    edits.pop_back();
  }
  writeHoleEdits(project, edits);
  if (changed_) changed_();
}

}  // namespace parallax::ui
