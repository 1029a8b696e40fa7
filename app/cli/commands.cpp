#include "commands.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "base/timer.h"
#include "eval/cloud_eval.h"
#include "eval/pose_eval.h"
#include "geometry/pose_estimation.h"
#include "io/ply_cloud.h"
#include "pipeline/executor.h"
#include "pipeline/known_cameras_project.h"
#include "pipeline/stereo_project.h"
#include "eval/synthetic_scene.h"
#include "io/model_io.h"
#include "progress_printer.h"

namespace parallax::cli {

namespace fs = std::filesystem;

namespace {
Progress progressFor(ProgressPrinter& printer) {
  return Progress([&printer](double f, const std::string& m) { printer.update(f, m); }, interruptToken());
}

void printSparseSummary(const Project& project) {
  const auto& s = project.stages.at("sfm").summary;
  std::printf("Registered %d / %d images, %zu points, mean track length %.2f, mean reprojection error %.3f px\n",
              s.value("registered", 0), s.value("images", 0), s.value("points", size_t(0)),
              s.value("mean_track_length", 0.0), s.value("mean_reprojection_error_px", 0.0));
  if (s.contains("unregistered") && !s["unregistered"].empty()) {
    std::printf("Not registered:");
    for (const auto& n : s["unregistered"]) std::printf(" %s", n.get<std::string>().c_str());
    std::printf("\n  (usually too little overlap with the others, blur, or a missing focal length)\n");
  }
  if (s.value("models", 1) > 1) std::printf("%d models (the largest is in sparse/, the others in sparse/models/)\n", s.value("models", 1));
  std::printf("Sparse model: %s\n", project.sparseDir().string().c_str());
}
void printStereoSummary(const Project& project) {
  if (!project.stages.count("stereo-rig")) return;
  const auto& s = project.stages.at("stereo-rig").summary;
  const nlohmann::json m = s.value("per_keyframe_mean", nlohmann::json::object());
  std::printf("Stereo-rig cloud: %zu points from %zu keyframes of %zu frames\n", s.value("points", size_t(0)), s.value("keyframes", size_t(0)),
              s.value("frames", size_t(0)));
  if (m.contains("points") && m.contains("ms")) {
    const auto& p = m["points"];
    const auto& a = m["percent_accepted"];
    const auto& t = m["ms"];
    std::printf("  per keyframe: %ld valid disparities, %ld geometric (%.2f %%), %ld photometric (%.2f %%), %ld fused (%.2f %%)\n",
                p.value("disparity", 0L), p.value("geometric", 0L), a.value("geometric", 0.0), p.value("photometric", 0L),
                a.value("photometric", 0.0), p.value("fused", 0L), a.value("fused", 0.0));
    std::printf("  ms per keyframe: stereo %.1f, normalisation %.1f, multi-view %.1f, outliers %.1f, voxel %.1f, total %.1f\n",
                t.value("stereo", 0.0), t.value("normalisation", 0.0), t.value("multiview", 0.0), t.value("outliers", 0.0),
                t.value("voxel", 0.0), t.value("total", 0.0));
  }
  std::printf("Per-keyframe table: %s\nDense cloud file: %s  (open in MeshLab or Blender)\n", (project.denseDir() / "summary.json").string().c_str(),
              (project.denseDir() / "fused.ply").string().c_str());
}

void printDenseSummary(const Project& project) {
  if (project.isStereo()) return printStereoSummary(project);
  if (!project.stages.count("dense")) return;
  const auto& s = project.stages.at("dense").summary;
  const bool pmvs = s.value("method", std::string()) == "pmvs";
  std::printf("Dense cloud (%s): %zu points from %d of %d views (%d %s reused), peak memory %.0f MB\n", pmvs ? "PMVS" : "PatchMatch",
              s.value("points", size_t(0)), s.value("depth_maps", 0), s.value("views", 0), s.value("depth_maps_reused", 0),
              pmvs ? "view clusters" : "depth maps", s.value("peak_memory_mb", 0.0));
  if (s.contains("skipped_views"))
    for (const auto& v : s["skipped_views"])
      std::printf("  skipped %s: %s\n", v.value("view", std::string()).c_str(), v.value("problem", std::string()).c_str());
  std::printf("Dense cloud file: %s  (open in MeshLab or Blender)\n", (project.denseDir() / "fused.ply").string().c_str());
}
void printSurfaceSummary(const Project& project, const std::vector<std::string>& stages) {
  auto ran = [&](const char* s) {
    return std::find(stages.begin(), stages.end(), s) != stages.end() && project.stages.count(s);
  };
  if (ran("mesh")) {
    const auto& s = project.stages.at("mesh").summary;
    std::printf("Mesh: %zu vertices, %zu faces, %zu pieces, %zu holes\n", s.value("vertices", size_t(0)), s.value("faces", size_t(0)),
                s.value("components", size_t(0)), s.value("holes", size_t(0)));
  }
  if (ran("holes")) {
    const auto& s = project.stages.at("holes").summary;
    std::printf("Holes: %zu found, %zu filled, %zu left open (list: %s)\n", s.value("holes", size_t(0)), s.value("filled", size_t(0)),
                s.value("open_after", size_t(0)), (project.meshDir() / "holes.json").string().c_str());
  }
  if (ran("texture")) {
    const auto& s = project.stages.at("texture").summary;
    std::printf("Texture: %zu patches on %zu image(s) of %d px; %zu faces no photo saw\n", s.value("charts", size_t(0)),
                s.value("pages", size_t(0)), s.value("page_width", 0), s.value("unseen_faces", size_t(0)));
  }
  if (ran("export")) {
    std::printf("Model: %s  (model.ply in MeshLab; model.glb or model.obj in Blender)\n",
                project.exportDir().string().c_str());
  }
}
}  // namespace

ProjectLock lockProject(const std::string& dir) {
  ensureWritableDir(dir);
  return ProjectLock::acquire(dir);
}

int cmdNew(const Pipeline& pipeline, const RunRequest& req) {
  if (Project::exists(req.project_dir)) {
    logError(req.project_dir, ": a project already exists here");
    return kFailed;
  }
  const ProjectLock lock = lockProject(req.project_dir);
  Project p = Project::create(req.project_dir, req.images_dir);
  if (!req.preset.empty()) {
    presetFromName(req.preset);
    p.preset = req.preset;
  }
  p.save();
  std::printf("Created project %s (images from %s)\n", p.dir().string().c_str(), p.imageDir().string().c_str());
  return kOk;
}

int cmdRunStages(const Pipeline& pipeline, const RunRequest& req_in, const std::vector<std::string>& stages_in) {
  RunRequest req = req_in;  // the executor's settings are taken out of the stage overrides
  if (!Project::exists(req.project_dir) && req.images_dir.empty())
    throw Error(req.project_dir, "no project here; give --images to create one");
  const ProjectLock lock = lockProject(req.project_dir);
  Project project = [&] {
    if (Project::exists(req.project_dir)) {
      Project p = Project::open(req.project_dir);
      if (!req.images_dir.empty() && fs::absolute(req.images_dir).lexically_normal() != p.imageDir()) {
        logInfo("image folder changed to ", req.images_dir);
        p.setImageDir(req.images_dir);
      }
      return p;
    }
    if (req.images_dir.empty()) throw Error(req.project_dir, "no project here; give --images to create one");
    return Project::create(req.project_dir, req.images_dir);
  }();
  if (!req.preset.empty()) {
    presetFromName(req.preset);
    project.preset = req.preset;
  }
  // Where the tasks run: saved in the project, so the next run (and the GUI) uses the same.
  if (!req.executor.empty()) {
    if (req.executor != "local" && req.executor != "slurm") throw Error("--executor " + req.executor, "unknown (use local or slurm)");
    project.executor["type"] = req.executor;
  }
  if (auto it = req.overrides.find(executorSchema().stage); it != req.overrides.end()) {
    for (auto o = it->second.begin(); o != it->second.end(); ++o) project.executor["slurm"][o.key()] = o.value();
    req.overrides.erase(it);
  }
  makeExecutor(project);  // checks the settings before any work starts
  // Check every override before any work starts.
  for (const auto& [stage, o] : req.overrides) pipeline.resolveParams(project, stage, o);
  std::vector<std::string> stages = stages_in;
  if (stages.empty())
    for (const auto& name : pipeline.stageNames()) {
      stages.push_back(name);
      if (name == req.until) break;
    }
  if (!req.until.empty() && stages.back() != req.until) throw Error("--until " + req.until, "unknown stage");
  for (const auto& name : stages) {
    ProgressPrinter printer(name);
    auto it = req.overrides.find(name);
    const nlohmann::json o = it == req.overrides.end() ? nlohmann::json::object() : it->second;
    const auto r = pipeline.runStage(project, name, o, progressFor(printer), req.force);
    printer.finish();
    if (r.not_used) std::printf("%-9s not used by this project\n", name.c_str());
    else if (r.skipped) std::printf("%-9s up to date (skipped)\n", name.c_str());
    else std::printf("%-9s done in %.1f s\n", name.c_str(), r.seconds);
    std::fflush(stdout);
  }
  if (std::find(stages.begin(), stages.end(), "sfm") != stages.end()) printSparseSummary(project);
  if (std::find(stages.begin(), stages.end(), "dense") != stages.end() || std::find(stages.begin(), stages.end(), "stereo-rig") != stages.end())
    printDenseSummary(project);
  printSurfaceSummary(project, stages);
  return kOk;
}

int cmdExport(const std::string& src, const std::string& format, const std::string& out) {
  fs::path model = src;
  if (Project::exists(src)) model = Project::open(src).sparseDir();
  if (!fs::exists(model / "images.txt")) throw Error(model.string(), "no sparse model here (run sfm first)");
  const Reconstruction rec = readColmapText(model);
  if (format == "colmap") writeColmapText(rec, out);
  else if (format == "ply") writePointsPly(rec, out);
  else if (format == "bundler") writeBundler(rec, out, fs::path(out).parent_path() / "list.txt");
  else if (format == "nvm") writeNvm(rec, out);
  else throw Error("format '" + format + "'", "unknown (use colmap, ply, bundler or nvm)");
  std::printf("Wrote %s (%s)\n", out.c_str(), format.c_str());
  return kOk;
}

int cmdEvalPoses(const std::string& model_in, const std::string& gt, const std::string& gt_format, const std::string& json_out) {
  fs::path model = model_in;
  if (Project::exists(model_in)) model = Project::open(model_in).sparseDir();
  const Reconstruction rec = readColmapText(model);
  const GroundTruth truth = readGroundTruth(gt, gt_format);
  const PoseEvaluation ev = evaluatePoses(rec, truth);
  std::printf("%-28s %10s %14s\n", "image", "rot (deg)", "centre error");
  for (const auto& r : ev.rows) {
    if (r.registered) std::printf("%-28s %10.4f %14.6g\n", r.name.c_str(), r.rotation_deg, r.centre_error);
    else std::printf("%-28s %10s %14s\n", r.name.c_str(), "-", "not registered");
  }
  std::printf("registered %d / %d\nrotation error mean %.4f deg, median %.4f, max %.4f\n"
              "centre RMS %.6g (%.4f %% of scene extent %.6g), max %.6g\n",
              ev.registered, ev.gt_images, ev.rotation_mean_deg, ev.rotation_median_deg, ev.rotation_max_deg,
              ev.centre_rms, ev.centre_rms_percent, ev.extent, ev.centre_max);
  if (!json_out.empty()) writeTextAtomic(json_out, ev.toJson().dump(2) + "\n");
  return ev.registered >= 3 ? kOk : kFailed;
}

int cmdImportCameras(const Pipeline& pipeline, const RunRequest& req, const std::string& cameras, const std::string& format,
                     bool intrinsics_only) {
  const ProjectLock lock = lockProject(req.project_dir);
  Project project = Project::exists(req.project_dir) ? Project::open(req.project_dir) : Project::create(req.project_dir, req.images_dir);
  if (fs::absolute(req.images_dir).lexically_normal() != project.imageDir()) project.setImageDir(req.images_dir);
  if (!req.preset.empty()) {
    presetFromName(req.preset);
    project.preset = req.preset;
  }
  ProgressPrinter printer("import-cameras");
  const KnownCamerasResult r = importKnownCameras(pipeline, project, cameras, format, progressFor(printer), intrinsics_only);
  printer.finish();
  if (intrinsics_only) {
    std::printf("Project %s: known intrinsics for %d photos; sfm will keep them fixed\nNext: parallax-cli run --project %s\n",
                project.dir().string().c_str(), r.matched, project.dir().string().c_str());
    return kOk;
  }
  std::printf("Project %s: %d photos with known cameras (features, match and sfm provided, not run)\n",
              project.dir().string().c_str(), r.matched);
  if (!r.without_camera.empty()) std::printf("  %zu photos have no camera in %s and are left out\n", r.without_camera.size(), cameras.c_str());
  if (!r.without_photo.empty()) std::printf("  %zu cameras have no photo in the image folder\n", r.without_photo.size());
  std::printf("Next: parallax-cli dense %s\n", project.dir().string().c_str());
  return kOk;
}

int cmdImportStereo(const Pipeline& pipeline, const RunRequest& req, const StereoRequest& st) {
  // The whole sequence is checked before the project is touched.
  const StereoSequence seq = readStereoSequence(st.left, st.right, st.calib, st.poses);
  const ProjectLock lock = lockProject(req.project_dir);
  Project project = Project::exists(req.project_dir) ? Project::open(req.project_dir) : Project::create(req.project_dir, st.left);
  if (!req.preset.empty()) {
    presetFromName(req.preset);
    project.preset = req.preset;
  }
  ProgressPrinter printer("import-stereo");
  const StereoImportResult r = importStereoSequence(pipeline, project, seq, progressFor(printer));
  printer.finish();
  std::printf("Project %s: stereo rig, %d frames, baseline %.4g, %dx%d\n", project.dir().string().c_str(), r.frames, seq.rig.baseline,
              seq.rig.width, seq.rig.height);
  if (r.posed > 0) std::printf("  %d poses from %s (features, match and sfm provided, not run)\n", r.posed, r.poses_from.c_str());
  else std::printf("  no poses given: sfm finds them from the left photos, stereo-rig scales them by the baseline\n");
  std::printf("Next: parallax-cli run --project %s  (stereo-rig makes the dense cloud)\n", project.dir().string().c_str());
  return kOk;
}

int cmdEvalCloud(const std::string& cloud_in, const std::string& reference, const std::vector<double>& taus,
                 const std::string& align, const std::string& gt, const std::string& gt_format, const std::string& json_out) {
  fs::path cloud_path = cloud_in;
  std::optional<Project> project;
  if (Project::exists(cloud_in)) {
    project = Project::open(cloud_in);
    cloud_path = project->denseDir() / "fused.ply";
  }
  PointCloud ours = readCloudPly(cloud_path);
  const PointCloud ref = readCloudPly(reference);
  if (!align.empty()) {
    if (align != "sim3-from-cameras") throw Error("--align " + align, "unknown (use sim3-from-cameras)");
    if (!project) throw Error(cloud_in, "--align sim3-from-cameras needs a project folder (its cameras are aligned)");
    if (gt.empty() || gt_format.empty()) throw Error("--align", "needs --gt and --gt-format");
    const Reconstruction rec = readColmapText(project->sparseDir());
    const GroundTruth truth = readGroundTruth(gt, gt_format);
    std::vector<Eigen::Vector3d> src, dst;
    for (const auto& [id, img] : rec.images) {
      auto it = truth.find(fs::path(img.name).filename().string());
      if (img.registered && it != truth.end()) {
        src.push_back(img.center());
        dst.push_back(it->second.C);
      }
    }
    if (src.size() < 3) throw Error(gt, "fewer than 3 cameras in common with the project");
    const Similarity sim = estimateSimilarity(src, dst);
    for (auto& p : ours.xyz) p = sim.apply(p.cast<double>()).cast<float>();
    for (auto& n : ours.normal) n = (sim.R * n.cast<double>()).cast<float>();
    std::printf("aligned %zu cameras (scale %.6g)\n", src.size(), sim.s);
  }
  const CloudEvaluation ev = evaluateCloud(ours, ref, taus);
  std::printf("points %zu, reference points %zu (spacing: median %.6g between neighbours)\n", ev.ours, ev.reference, ev.reference_spacing);
  std::printf("accuracy (distance to the reference): mean %.6g, median %.6g, 90th percentile %.6g\n", ev.accuracy_mean,
              ev.accuracy_median, ev.accuracy_p90);
  std::printf("%12s %10s %13s %8s\n", "tau", "precision", "completeness", "F-score");
  for (const auto& sc : ev.scores) std::printf("%12.6g %10.4f %13.4f %8.4f\n", sc.tau, sc.precision, sc.completeness, sc.fscore);
  if (!json_out.empty()) writeTextAtomic(json_out, ev.toJson().dump(2) + "\n");
  return kOk;
}

int cmdTask(const Pipeline& pipeline, const std::string& dir, const std::string& stage_name, size_t index) {
  // A stage's plans are named STAGE or STAGE.PHASE (pipeline/executor.h).
  const Stage* stage = pipeline.find(planStage(stage_name));
  if (!stage) throw Error("--stage " + stage_name, "unknown stage");
  const Project project = Project::open(dir);
  const TaskPlan plan = readTaskPlan(project, stage_name);
  if (index >= plan.count)
    throw Error("--index " + std::to_string(index), "the " + stage_name + " plan has " + std::to_string(plan.count) + " tasks");
  Timer timer;
  stage->runTask(project, plan, index, Progress());
  markTaskFinished(project, plan, index);
  std::printf("%s task %zu of %zu done in %.1f s\n", stage_name.c_str(), index, plan.count, timer.seconds());
  return kOk;
}

int cmdSample(const std::string& dir, const SampleOptions& options) {
  SampleOptions opt = options;
  opt.focal = 620.0 * opt.width / 640.0;
  ProgressPrinter printer("sample");
  const int n = writeSyntheticSample(dir, opt, progressFor(printer));
  printer.finish();
  std::printf("Wrote %d views to %s/images (ground truth in %s/gt)\n", n, dir.c_str(), dir.c_str());
  return kOk;
}

}  // namespace parallax::cli
