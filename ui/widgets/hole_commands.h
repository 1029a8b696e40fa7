#pragma once
// A fill by hand as an undoable command. The command only edits the project's list of manual fills
// (mesh/hole_edits.json, "edits are data"); `changed` then reruns the holes stage, which applies the
// list to mesh/mesh.ply. The undo stack is thereby a view of that list, and reopening the project
// rebuilds it from the file.
#include <QUndoCommand>
#include <filesystem>
#include <functional>
#include <vector>

namespace parallax::ui {

class FillHolesCommand : public QUndoCommand {
 public:
  // already_applied: the edits are in the file already (a stack rebuilt on open); the first redo()
  // that QUndoStack::push calls then does nothing.
  FillHolesCommand(std::filesystem::path project_dir, std::vector<int> ids, std::function<void()> changed,
                   bool already_applied = false);
  void redo() override;
  void undo() override;
  const std::vector<int>& ids() const { return ids_; }

 private:
  std::filesystem::path dir_;
  std::vector<int> ids_;
  std::function<void()> changed_;
  bool skip_redo_;
};

}  // namespace parallax::ui
