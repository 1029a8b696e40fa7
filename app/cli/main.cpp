// parallax-cli: the batch face of Parallax. Every stage command and `run` share the pipeline and
// the parameter schema with the GUI.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "base/error.h"
#include "base/log.h"
#include "base/memory_tuning.h"
#include "base/openmp_wait.h"
#include "base/thread_pool.h"
#include "io/photo_handoff.h"
#include "commands.h"
#include "pipeline/executor.h"
#include "progress_printer.h"
#include "stage_flags.h"

using namespace parallax;
using namespace parallax::cli;

namespace {

// A subcommand and what it does once parsed.
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

// Everything the command line can say, filled in by CLI11 as it parses.
struct Args {
  bool version = false, verbose = false, quiet = false;
  RoiRequest roi;
  bool roi_auto = false, roi_off = false;
  int threads = 0;
  RunRequest req;
  std::map<std::string, StageFlags> flags;
  std::string src, format, out, gt, gt_format, json_out;
  std::string task_stage;
  size_t task_index = 0;
  std::string cameras_path, cameras_format;
  bool intrinsics_only = false;
  StereoRequest stereo;
  std::string ref_cloud, align;
  std::vector<double> taus;
  std::string sample_dir, sample_scene = "objects";
  SampleOptions sample;
  std::string mesh_out;
  std::vector<int> hole_ids;
  bool hole_undo = false;
  std::string check_dir;
  std::string render_out, render_view = "iso", render_size = "1024x768", render_mode = "auto";
  double point_size = 3.0;
  bool no_cameras = false;
  int turntable = 0;
};

// A malformed --stage.param value is a usage error (exit 2), reported before any work.
bool readOverrides(Args& a, Pipeline& pipeline, const std::string& key, std::map<std::string, nlohmann::json>* out) {
  try {
    *out = a.flags[key].overrides(pipeline);
    return true;
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return false;
  }
}

// new, run, one command per stage, task: the pipeline on a project.
void addStageCommands(CLI::App& app, Pipeline& pipeline, Args& a, std::vector<Command>& cmds) {
  auto* c_new = app.add_subcommand("new", "create a project for a folder of photos");
  c_new->add_option("project", a.req.project_dir, "project folder")->required();
  c_new->add_option("--images", a.req.images_dir, "folder of photos")->required()->check(CLI::ExistingDirectory);
  c_new->add_option("--preset", a.req.preset, "fast | balanced | high");
  cmds.push_back({c_new, [&] { return cmdNew(pipeline, a.req); }});

  auto* c_run = app.add_subcommand("run", "run every stage (skips those already up to date)");
  c_run->add_option("--project", a.req.project_dir, "project folder (created if missing)")->required();
  c_run->add_option("--images", a.req.images_dir, "folder of photos")->check(CLI::ExistingDirectory);
  c_run->add_option("--preset", a.req.preset, "fast | balanced | high");
  c_run->add_flag("--force", a.req.force, "re-run stages even when up to date");
  c_run->add_option("--until", a.req.until, "stop after this stage (e.g. sfm for the sparse model only)");
  c_run->add_option("--executor", a.req.executor, "where the tasks run: local (this computer) or slurm (a cluster's job arrays; the project folder must be shared)");
  a.flags["run"].add(*c_run, pipeline);
  a.flags["run"].addSchema(*c_run, executorSchema());
  cmds.push_back({c_run, [&]() -> int { return readOverrides(a, pipeline, "run", &a.req.overrides) ? cmdRunStages(pipeline, a.req, {}) : kUsage; }});

  for (const auto& name : pipeline.stageNames()) {
    auto* c = app.add_subcommand(name, "run the '" + name + "' stage");
    c->add_option("project", a.req.project_dir, "project folder")->required();
    c->add_flag("--force", a.req.force, "re-run even when up to date");
    if (name == "import") c->add_option("--images", a.req.images_dir, "folder of photos")->check(CLI::ExistingDirectory);
    a.flags[name].add(*c, pipeline, {name});
    c->add_option("--executor", a.req.executor, "where the tasks run: local or slurm");
    a.flags[name].addSchema(*c, executorSchema());
    cmds.push_back({c, [&, name]() -> int { return readOverrides(a, pipeline, name, &a.req.overrides) ? cmdRunStages(pipeline, a.req, {name}) : kUsage; }});
  }

  auto* c_task = app.add_subcommand("task", "run one task of a stage's current plan (what a Slurm array task runs)");
  c_task->add_option("project", a.req.project_dir, "project folder")->required();
  c_task->add_option("--stage", a.task_stage, "stage (features, match)")->required();
  c_task->add_option("--index", a.task_index, "task index (SLURM_ARRAY_TASK_ID)")->required();
  cmds.push_back({c_task, [&] { return cmdTask(pipeline, a.req.project_dir, a.task_stage, a.task_index); }});
}

// Models out and in: another format, compared with the truth, made from known cameras.
void addModelInOutCommands(CLI::App& app, Pipeline& pipeline, Args& a, std::vector<Command>& cmds) {
  auto* c_export = app.add_subcommand("export-sparse", "write the sparse model (cameras and points) in another format");
  c_export->add_option("project", a.src, "project folder or model folder")->required();
  c_export->add_option("--format", a.format, "colmap | ply | bundler | nvm")->required();
  c_export->add_option("--out", a.out, "output path (a folder for colmap)")->required();
  cmds.push_back({c_export, [&] { return cmdExport(a.src, a.format, a.out); }});

  auto* c_eval = app.add_subcommand("eval-poses", "compare a model's cameras with ground truth");
  c_eval->add_option("model", a.src, "project folder or COLMAP text model folder")->required();
  c_eval->add_option("--gt", a.gt, "ground-truth file or folder")->required();
  c_eval->add_option("--gt-format", a.gt_format, "middlebury | strecha | kitti | robovision | colmap")->required();
  c_eval->add_option("--json", a.json_out, "also write the result as JSON here");
  cmds.push_back({c_eval, [&] { return cmdEvalPoses(a.src, a.gt, a.gt_format, a.json_out); }});

  auto* c_cams = app.add_subcommand("import-cameras", "make a project from photos with known (calibrated) cameras: no SfM");
  c_cams->add_option("project", a.req.project_dir, "project folder (created if missing)")->required();
  c_cams->add_option("--images", a.req.images_dir, "folder of photos")->required()->check(CLI::ExistingDirectory);
  c_cams->add_option("--format", a.cameras_format, "colmap | middlebury | strecha | robovision | kitti | intrinsics (a JSON file of your own calibration, with --intrinsics-only)")->required();
  c_cams->add_option("cameras", a.cameras_path, "the cameras: COLMAP model folder, *_par.txt, folder of .camera files, robovision images folder, KITTI folder (calib.txt, poses.txt), or intrinsics .json")->required();
  c_cams->add_option("--preset", a.req.preset, "fast | balanced | high");
  c_cams->add_flag("--intrinsics-only", a.intrinsics_only, "take only the intrinsics: SfM finds the poses and keeps the intrinsics fixed");
  cmds.push_back({c_cams, [&] { return cmdImportCameras(pipeline, a.req, a.cameras_path, a.cameras_format, a.intrinsics_only); }});

  auto* c_stereo = app.add_subcommand("import-stereo", "make a project from a calibrated stereo sequence (left and right photos, calib.txt, poses)");
  c_stereo->add_option("project", a.req.project_dir, "project folder (created if missing)")->required();
  c_stereo->add_option("--left", a.stereo.left, "folder of left photos")->required()->check(CLI::ExistingDirectory);
  c_stereo->add_option("--right", a.stereo.right, "folder of right photos (same names as the left ones, or same count)")->required()->check(CLI::ExistingDirectory);
  c_stereo->add_option("--calib", a.stereo.calib, "KITTI calib.txt: P0 and P1, rectified")->required()->check(CLI::ExistingFile);
  c_stereo->add_option("--poses", a.stereo.poses, "KITTI poses.txt (one per frame) or a COLMAP text model folder; without it sfm finds the poses");
  c_stereo->add_option("--preset", a.req.preset, "fast | balanced | high");
  cmds.push_back({c_stereo, [&] { return cmdImportStereo(pipeline, a.req, a.stereo); }});

}

// Clouds compared with a reference, and the built-in sample.
void addEvaluationCommands(CLI::App& app, Args& a, std::vector<Command>& cmds) {
  auto* c_evc = app.add_subcommand("eval-cloud", "compare a point cloud with a reference cloud (accuracy, completeness, F-score)");
  c_evc->add_option("cloud", a.src, "our cloud (.ply) or a project folder (its dense/fused.ply)")->required();
  c_evc->add_option("reference", a.ref_cloud, "reference cloud (.ply)")->required()->check(CLI::ExistingFile);
  c_evc->add_option("--tau", a.taus, "distance thresholds in scene units")->required()->expected(1, 32);
  c_evc->add_option("--align", a.align, "sim3-from-cameras: first align the project's cameras to --gt (a similarity)");
  c_evc->add_option("--gt", a.gt, "ground-truth cameras for --align");
  c_evc->add_option("--gt-format", a.gt_format, "middlebury | strecha | kitti | robovision | colmap");
  c_evc->add_option("--json", a.json_out, "also write the result as JSON here");
  cmds.push_back({c_evc, [&] { return cmdEvalCloud(a.src, a.ref_cloud, a.taus, a.align, a.gt, a.gt_format, a.json_out); }});

  auto* c_sample = app.add_subcommand("sample", "render the built-in synthetic sample scene");
  c_sample->add_option("dir", a.sample_dir, "output folder")->required();
  c_sample->add_option("--views", a.sample.views, "number of views")->check(CLI::Range(3, 3000));
  c_sample->add_option("--width", a.sample.width, "image width")->check(CLI::Range(64, 8192));
  c_sample->add_option("--height", a.sample.height, "image height")->check(CLI::Range(64, 8192));
  c_sample->add_option("--fov", a.sample.fov_deg, "horizontal field of view of the cameras, degrees (the ring moves back for a narrow one)")
      ->check(CLI::Range(1.0, 120.0));
  c_sample->add_option("--exposure", a.sample.exposure, "grey levels scaled by this (a darker photo)")->check(CLI::Range(0.05, 1.0));
  c_sample->add_option("--scene", a.sample_scene, "objects | sparse-texture (faint textures on black)")
      ->check(CLI::IsMember({"objects", "sparse-texture"}));
  c_sample->add_flag("--clutter", a.sample.clutter, "also boxes and a ball beyond the camera ring (what a region of interest leaves out)");
  cmds.push_back({c_sample, [&]() -> int {
                    a.sample.scene = a.sample_scene == "sparse-texture" ? SampleScene::SparseTexture : SampleScene::Objects;
                    return cmdSample(a.sample_dir, a.sample);
                  }});
}

// Meshing any cloud, repairs by hand, checking a project, drawing any model.
void addModelCommands(CLI::App& app, Pipeline& pipeline, Args& a, std::vector<Command>& cmds) {
  auto* c_meshc = app.add_subcommand("mesh-cloud", "mesh any point cloud file (screened Poisson), outside a project");
  c_meshc->add_option("cloud", a.src, "point cloud (.ply, with or without normals)")->required()->check(CLI::ExistingFile);
  c_meshc->add_option("--out", a.mesh_out, "mesh file to write (.ply)")->required();
  c_meshc->add_option("--preset", a.req.preset, "fast | balanced | high");
  a.flags["mesh-cloud"].add(*c_meshc, pipeline, {"mesh"});
  cmds.push_back({c_meshc, [&]() -> int {
                    std::map<std::string, nlohmann::json> o;
                    if (!readOverrides(a, pipeline, "mesh-cloud", &o)) return kUsage;
                    auto it = o.find("mesh");
                    return cmdMeshCloud(pipeline, a.src, a.mesh_out, a.req.preset, it == o.end() ? nlohmann::json::object() : it->second);
                  }});

  auto* c_fill = app.add_subcommand("fill-hole", "fill holes chosen by id (see mesh/holes.json), or undo the last manual fill");
  c_fill->add_option("project", a.req.project_dir, "project folder")->required();
  c_fill->add_option("--id", a.hole_ids, "hole id(s) to fill")->expected(1, 1000);
  c_fill->add_flag("--undo", a.hole_undo, "undo the last manual fill");
  cmds.push_back({c_fill, [&]() -> int {
                    if (a.hole_ids.empty() == !a.hole_undo) {
                      std::fprintf(stderr, "error: fill-hole needs --id N or --undo\n");
                      return kUsage;
                    }
                    return cmdFillHole(pipeline, a.req, a.hole_ids, a.hole_undo);
                  }});

  auto* c_roi = app.add_subcommand("roi", "show or set the region of interest the dense stage keeps (a box in the model's frame)");
  c_roi->add_option("project", a.roi.project_dir, "project folder")->required();
  c_roi->add_flag("--show", a.roi.show, "print the box in use");
  c_roi->add_option("--set", a.roi.set, "a box of your own: centre x y z and size sx sy sz (model units)")->expected(6);
  c_roi->add_option("--rotation", a.roi.rotation, "the box turned by these angles about x, y and z (degrees)")->expected(3);
  c_roi->add_flag("--auto", a.roi_auto, "estimate the box from where the cameras look (dense/roi.json)");
  c_roi->add_flag("--off", a.roi_off, "keep every point");
  cmds.push_back({c_roi, [&]() -> int {
                    if (int(a.roi.show) + int(!a.roi.set.empty()) + int(a.roi_auto) + int(a.roi_off) != 1) {
                      std::fprintf(stderr, "error: roi needs one of --show, --set cx cy cz sx sy sz, --auto, --off\n");
                      return kUsage;
                    }
                    a.roi.mode = a.roi_auto ? "auto" : a.roi_off ? "off" : "";
                    return cmdRoi(a.roi);
                  }});

  auto* c_check = app.add_subcommand("check", "verify a project (files, hashes, database) and say what a rerun would redo");
  c_check->add_option("project", a.check_dir, "project folder")->required();
  cmds.push_back({c_check, [&] { return cmdCheck(pipeline, a.check_dir); }});

  auto* c_render = app.add_subcommand("render", "render a model to PNG offscreen (no X server needed)");
  c_render->add_option("source", a.src, "project folder, COLMAP text model folder, or .ply")->required();
  c_render->add_option("--out", a.render_out, "PNG file to write")->required();
  c_render->add_option("--view", a.render_view, "front | iso | top | camera:N");
  c_render->add_option("--size", a.render_size, "WIDTHxHEIGHT");
  c_render->add_option("--point-size", a.point_size, "point size in pixels")->check(CLI::Range(1.0, 50.0));
  c_render->add_flag("--no-cameras", a.no_cameras, "hide the camera frustums");
  c_render->add_option("--turntable", a.turntable, "write N frames turning once around the model (NAME_000.png ...), for a video")
      ->check(CLI::Range(0, 3600));
  c_render->add_option("--mode", a.render_mode, "auto | points | shaded | textured | wireframe | holes (auto: the textured mesh, else the mesh, else points)");
  cmds.push_back({c_render, [&]() -> int {
                    int w = 0, h = 0;
                    if (std::sscanf(a.render_size.c_str(), "%dx%d", &w, &h) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192) {
                      std::fprintf(stderr, "error: --size %s: expected WIDTHxHEIGHT, e.g. 1024x768\n", a.render_size.c_str());
                      return kUsage;
                    }
                    return cmdRender(a.src, a.render_out, a.render_view, w, h, a.point_size, !a.no_cameras, a.verbose, a.render_mode,
                                     a.turntable);
                  }});
}

}  // namespace

int main(int argc, char** argv) {
  restartWithPassiveOpenMpWait();
  tuneMemoryAllocator(ProcessLife::Batch);
  // A batch run decodes each small photo once: import hands what it decoded to features (at most
  // 64 MB of photos: larger sets decode again, where decoding is a small part of their features).
  photo_handoff::enable(size_t(64) << 20);
  installInterruptHandler();
  Pipeline pipeline;
  CLI::App app{"Parallax: photos to 3D models (batch tool)"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // global flags (-q, --threads) also work after the subcommand
  Args a;
  app.add_flag("--version", a.version, "print the version and exit");
  app.add_flag("-v,--verbose", a.verbose, "more log output");
  app.add_flag("-q,--quiet", a.quiet, "only warnings and errors");
  app.add_option("--threads", a.threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 256));
  std::vector<Command> commands;
  addStageCommands(app, pipeline, a, commands);
  addModelInOutCommands(app, pipeline, a, commands);
  addEvaluationCommands(app, a, commands);
  addModelCommands(app, pipeline, a, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kUsage;
  }
  if (a.version) {
    std::printf("parallax-cli %s\n", PARALLAX_VERSION);
    return kOk;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return kUsage;
  }
  setLogLevel(a.verbose ? LogLevel::Debug : a.quiet ? LogLevel::Warning : LogLevel::Info);
  ProgressPrinter::setQuiet(a.quiet);
  logDebug("memory: ", memoryTuningSummary());
  if (a.threads > 0) ThreadPool::setGlobalThreads(a.threads);

  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const Cancelled&) {
    std::fprintf(stderr, "\ncancelled: the project is as it was before this stage\n");
    return kCancelled;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nerror: %s\n", e.what());
    return kFailed;
  }
  return kUsage;
}
