#include "widgets/stage_runner.h"

#include <QThread>

#include "base/error.h"

namespace parallax::ui {

StageRunner::StageRunner(const Pipeline& pipeline, QObject* parent) : QObject(parent), pipeline_(pipeline) {
  qRegisterMetaType<std::shared_ptr<parallax::Project>>("std::shared_ptr<parallax::Project>");
}

StageRunner::~StageRunner() {
  cancel();
  wait();
}

void StageRunner::start(const Project& project, const QStringList& stages, bool force) {
  if (busy_) return;
  wait();
  busy_ = true;
  token_ = CancelToken();
  auto work = std::make_shared<Project>(project);
  const CancelToken token = token_;
  thread_.reset(QThread::create([this, work, stages, force, token] {
    QString message;
    bool ok = true, cancelled = false;
    try {
      for (const QString& s : stages) {
        const std::string name = s.toStdString();
        Progress p([this, s](double f, const std::string& m) { emit progress(s, f, QString::fromStdString(m)); }, token);
        const auto r = pipeline_.runStage(*work, name, nlohmann::json::object(), p, force);
        emit stageDone(s, r.seconds, r.skipped);
        emit projectUpdated(std::make_shared<Project>(*work));
      }
      message = "done";
    } catch (const Cancelled&) {
      ok = false;
      cancelled = true;
      message = "cancelled: the project is as it was before the stage";
    } catch (const std::exception& e) {
      ok = false;
      message = QString::fromStdString(e.what());
    }
    busy_ = false;
    emit finished(ok, cancelled, message);
  }));
  thread_->start();
}

void StageRunner::cancel() { token_.cancel(); }

void StageRunner::wait() {
  if (thread_) thread_->wait();
}

}  // namespace parallax::ui
