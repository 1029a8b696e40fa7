#pragma once
// Runs pipeline stages off the UI thread. Progress and completion arrive as queued signals, so the
// window stays responsive; cancel() sets the token the stages poll (well within a second).
#include <QObject>
#include <QString>
#include <QStringList>
#include <atomic>
#include <memory>

#include "base/progress.h"
#include "pipeline/pipeline.h"

namespace parallax::ui {

class StageRunner : public QObject {
  Q_OBJECT
 public:
  explicit StageRunner(const Pipeline& pipeline, QObject* parent = nullptr);
  ~StageRunner() override;
  bool busy() const { return busy_; }

  // Runs the stages in order on a copy of the project; on success the copy is handed back through
  // finished(), on failure or cancel the project on disk is as it was (the stages guarantee that).
  void start(const Project& project, const QStringList& stages, bool force = false);
  void cancel();
  void wait();  // blocks until the worker is done (for shutdown and tests)

 signals:
  void progress(QString stage, double fraction, QString message);
  void stageDone(QString stage, double seconds, bool skipped);
  void finished(bool ok, bool cancelled, QString message);
  void projectUpdated(std::shared_ptr<parallax::Project> project);

 private:
  const Pipeline& pipeline_;
  std::atomic<bool> busy_{false};
  CancelToken token_;
  std::unique_ptr<class QThread> thread_;
};

}  // namespace parallax::ui
