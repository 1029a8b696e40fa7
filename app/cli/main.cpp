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
  bool version = false, verbose = false, quiet = false;
  int threads = 0;
  app.add_flag("--version", version, "print the version and exit");
  app.add_flag("-v,--verbose", verbose, "more log output");
  app.add_flag("-q,--quiet", quiet, "only warnings and errors");
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 256));

  RunRequest req;
  std::map<std::string, StageFlags> flags;

  auto* c_new = app.add_subcommand("new", "create a project for a folder of photos");
  c_new->add_option("project", req.project_dir, "project folder")->required();
  c_new->add_option("--images", req.images_dir, "folder of photos")->required()->check(CLI::ExistingDirectory);
  c_new->add_option("--preset", req.preset, "fast | balanced | high");

  auto* c_run = app.add_subcommand("run", "run every stage (skips those already up to date)");
  c_run->add_option("--project", req.project_dir, "project folder (created if missing)")->required();
  c_run->add_option("--images", req.images_dir, "folder of photos")->check(CLI::ExistingDirectory);
  c_run->add_option("--preset", req.preset, "fast | balanced | high");
  c_run->add_flag("--force", req.force, "re-run stages even when up to date");
  c_run->add_option("--until", req.until, "stop after this stage (e.g. sfm for the sparse model only)");
  c_run->add_option("--executor", req.executor, "where the tasks run: local (this computer) or slurm (a cluster's job arrays; the project folder must be shared)");
  flags["run"].add(*c_run, pipeline);
  flags["run"].addSchema(*c_run, executorSchema());

  std::vector<std::pair<std::string, CLI::App*>> stage_cmds;
  for (const auto& name : pipeline.stageNames()) {
    auto* c = app.add_subcommand(name, "run the '" + name + "' stage");
    c->add_option("project", req.project_dir, "project folder")->required();
    c->add_flag("--force", req.force, "re-run even when up to date");
    if (name == "import") c->add_option("--images", req.images_dir, "folder of photos")->check(CLI::ExistingDirectory);
    flags[name].add(*c, pipeline, {name});
    c->add_option("--executor", req.executor, "where the tasks run: local or slurm");
    flags[name].addSchema(*c, executorSchema());
    stage_cmds.push_back({name, c});
  }

  std::string task_stage;
  size_t task_index = 0;
  auto* c_task = app.add_subcommand("task", "run one task of a stage's current plan (what a Slurm array task runs)");
  c_task->add_option("project", req.project_dir, "project folder")->required();
  c_task->add_option("--stage", task_stage, "stage (features, match)")->required();
  c_task->add_option("--index", task_index, "task index (SLURM_ARRAY_TASK_ID)")->required();

  std::string src, format, out, gt, gt_format, json_out;
  auto* c_export = app.add_subcommand("export-sparse", "write the sparse model (cameras and points) in another format");
  c_export->add_option("project", src, "project folder or model folder")->required();
  c_export->add_option("--format", format, "colmap | ply | bundler | nvm")->required();
  c_export->add_option("--out", out, "output path (a folder for colmap)")->required();

  auto* c_eval = app.add_subcommand("eval-poses", "compare a model's cameras with ground truth");
  c_eval->add_option("model", src, "project folder or COLMAP text model folder")->required();
  c_eval->add_option("--gt", gt, "ground-truth file or folder")->required();
  c_eval->add_option("--gt-format", gt_format, "middlebury | strecha | kitti | robovision | colmap")->required();
  c_eval->add_option("--json", json_out, "also write the result as JSON here");

  std::string cameras_path, cameras_format;
  auto* c_cams = app.add_subcommand("import-cameras", "make a project from photos with known (calibrated) cameras: no SfM");
  c_cams->add_option("project", req.project_dir, "project folder (created if missing)")->required();
  c_cams->add_option("--images", req.images_dir, "folder of photos")->required()->check(CLI::ExistingDirectory);
  c_cams->add_option("--format", cameras_format, "colmap | middlebury | strecha | robovision | kitti | intrinsics (a JSON file of your own calibration, with --intrinsics-only)")->required();
  c_cams->add_option("cameras", cameras_path, "the cameras: COLMAP model folder, *_par.txt, folder of .camera files, robovision images folder, KITTI folder (calib.txt, poses.txt), or intrinsics .json")->required();
  c_cams->add_option("--preset", req.preset, "fast | balanced | high");
  bool intrinsics_only = false;
  c_cams->add_flag("--intrinsics-only", intrinsics_only, "take only the intrinsics: SfM finds the poses and keeps the intrinsics fixed");

  StereoRequest stereo;
  auto* c_stereo = app.add_subcommand("import-stereo", "make a project from a calibrated stereo sequence (left and right photos, calib.txt, poses)");
  c_stereo->add_option("project", req.project_dir, "project folder (created if missing)")->required();
  c_stereo->add_option("--left", stereo.left, "folder of left photos")->required()->check(CLI::ExistingDirectory);
  c_stereo->add_option("--right", stereo.right, "folder of right photos (same names as the left ones, or same count)")->required()->check(CLI::ExistingDirectory);
  c_stereo->add_option("--calib", stereo.calib, "KITTI calib.txt: P0 and P1, rectified")->required()->check(CLI::ExistingFile);
  c_stereo->add_option("--poses", stereo.poses, "KITTI poses.txt (one per frame) or a COLMAP text model folder; without it sfm finds the poses");
  c_stereo->add_option("--preset", req.preset, "fast | balanced | high");

  std::string ref_cloud, align;
  std::vector<double> taus;
  auto* c_evc = app.add_subcommand("eval-cloud", "compare a point cloud with a reference cloud (accuracy, completeness, F-score)");
  c_evc->add_option("cloud", src, "our cloud (.ply) or a project folder (its dense/fused.ply)")->required();
  c_evc->add_option("reference", ref_cloud, "reference cloud (.ply)")->required()->check(CLI::ExistingFile);
  c_evc->add_option("--tau", taus, "distance thresholds in scene units")->required()->expected(1, 32);
  c_evc->add_option("--align", align, "sim3-from-cameras: first align the project's cameras to --gt (a similarity)");
  c_evc->add_option("--gt", gt, "ground-truth cameras for --align");
  c_evc->add_option("--gt-format", gt_format, "middlebury | strecha | kitti | robovision | colmap");
  c_evc->add_option("--json", json_out, "also write the result as JSON here");

  std::string sample_dir;
  SampleOptions sample;
  std::string sample_scene = "objects";
  auto* c_sample = app.add_subcommand("sample", "render the built-in synthetic sample scene");
  c_sample->add_option("dir", sample_dir, "output folder")->required();
  c_sample->add_option("--views", sample.views, "number of views")->check(CLI::Range(3, 3000));
  c_sample->add_option("--width", sample.width, "image width")->check(CLI::Range(64, 8192));
  c_sample->add_option("--height", sample.height, "image height")->check(CLI::Range(64, 8192));
  c_sample->add_option("--fov", sample.fov_deg, "horizontal field of view of the cameras, degrees (the ring moves back for a narrow one)")
      ->check(CLI::Range(1.0, 120.0));
  c_sample->add_option("--exposure", sample.exposure, "grey levels scaled by this (a darker photo)")->check(CLI::Range(0.05, 1.0));
  c_sample->add_option("--scene", sample_scene, "objects | sparse-texture (faint textures on black)")
      ->check(CLI::IsMember({"objects", "sparse-texture"}));

  std::string render_out, render_view = "iso", render_size = "1024x768";
  double point_size = 3.0;
  bool no_cameras = false;
  std::string mesh_out;
  auto* c_meshc = app.add_subcommand("mesh-cloud", "mesh any point cloud file (screened Poisson), outside a project");
  c_meshc->add_option("cloud", src, "point cloud (.ply, with or without normals)")->required()->check(CLI::ExistingFile);
  c_meshc->add_option("--out", mesh_out, "mesh file to write (.ply)")->required();
  c_meshc->add_option("--preset", req.preset, "fast | balanced | high");
  flags["mesh-cloud"].add(*c_meshc, pipeline, {"mesh"});

  std::vector<int> hole_ids;
  bool hole_undo = false;
  auto* c_fill = app.add_subcommand("fill-hole", "fill holes chosen by id (see mesh/holes.json), or undo the last manual fill");
  c_fill->add_option("project", req.project_dir, "project folder")->required();
  c_fill->add_option("--id", hole_ids, "hole id(s) to fill")->expected(1, 1000);
  c_fill->add_flag("--undo", hole_undo, "undo the last manual fill");

  std::string check_dir;
  auto* c_check = app.add_subcommand("check", "verify a project (files, hashes, database) and say what a rerun would redo");
  c_check->add_option("project", check_dir, "project folder")->required();

  auto* c_render = app.add_subcommand("render", "render a model to PNG offscreen (no X server needed)");
  c_render->add_option("source", src, "project folder, COLMAP text model folder, or .ply")->required();
  c_render->add_option("--out", render_out, "PNG file to write")->required();
  c_render->add_option("--view", render_view, "front | iso | top | camera:N");
  c_render->add_option("--size", render_size, "WIDTHxHEIGHT");
  c_render->add_option("--point-size", point_size, "point size in pixels")->check(CLI::Range(1.0, 50.0));
  c_render->add_flag("--no-cameras", no_cameras, "hide the camera frustums");
  std::string render_mode = "auto";
  int turntable = 0;
  c_render->add_option("--turntable", turntable, "write N frames turning once around the model (NAME_000.png ...), for a video")
      ->check(CLI::Range(0, 3600));
  c_render->add_option("--mode", render_mode, "auto | points | shaded | textured | wireframe | holes (auto: the textured mesh, else the mesh, else points)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kUsage;
  }
  if (version) {
    std::printf("parallax-cli %s\n", PARALLAX_VERSION);
    return kOk;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return kUsage;
  }
  setLogLevel(verbose ? LogLevel::Debug : quiet ? LogLevel::Warning : LogLevel::Info);
  ProgressPrinter::setQuiet(quiet);
  logDebug("memory: ", memoryTuningSummary());
  if (threads > 0) ThreadPool::setGlobalThreads(threads);

  try {
    if (c_new->parsed()) return cmdNew(pipeline, req);
    // A malformed --stage.param value is a usage error (exit 2), reported before any work.
    auto overridesOf = [&](const std::string& key, bool* ok) {
      try {
        *ok = true;
        return flags[key].overrides(pipeline);
      } catch (const Error& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        *ok = false;
        return std::map<std::string, nlohmann::json>{};
      }
    };
    bool ok = true;
    if (c_run->parsed()) {
      req.overrides = overridesOf("run", &ok);
      return ok ? cmdRunStages(pipeline, req, {}) : kUsage;
    }
    for (const auto& [name, c] : stage_cmds)
      if (c->parsed()) {
        req.overrides = overridesOf(name, &ok);
        return ok ? cmdRunStages(pipeline, req, {name}) : kUsage;
      }
    if (c_meshc->parsed()) {
      const auto o = overridesOf("mesh-cloud", &ok);
      if (!ok) return kUsage;
      auto it = o.find("mesh");
      return cmdMeshCloud(pipeline, src, mesh_out, req.preset, it == o.end() ? nlohmann::json::object() : it->second);
    }
    if (c_fill->parsed()) {
      if (hole_ids.empty() == !hole_undo) {
        std::fprintf(stderr, "error: fill-hole needs --id N or --undo\n");
        return kUsage;
      }
      return cmdFillHole(pipeline, req, hole_ids, hole_undo);
    }
    if (c_task->parsed()) return cmdTask(pipeline, req.project_dir, task_stage, task_index);
    if (c_cams->parsed()) return cmdImportCameras(pipeline, req, cameras_path, cameras_format, intrinsics_only);
    if (c_stereo->parsed()) return cmdImportStereo(pipeline, req, stereo);
    if (c_evc->parsed()) return cmdEvalCloud(src, ref_cloud, taus, align, gt, gt_format, json_out);
    if (c_export->parsed()) return cmdExport(src, format, out);
    if (c_eval->parsed()) return cmdEvalPoses(src, gt, gt_format, json_out);
    if (c_check->parsed()) return cmdCheck(pipeline, check_dir);
    if (c_sample->parsed()) {
      sample.scene = sample_scene == "sparse-texture" ? SampleScene::SparseTexture : SampleScene::Objects;
      return cmdSample(sample_dir, sample);
    }
    if (c_render->parsed()) {
      int w = 0, h = 0;
      if (std::sscanf(render_size.c_str(), "%dx%d", &w, &h) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192) {
        std::fprintf(stderr, "error: --size %s: expected WIDTHxHEIGHT, e.g. 1024x768\n", render_size.c_str());
        return kUsage;
      }
      return cmdRender(src, render_out, render_view, w, h, point_size, !no_cameras, verbose, render_mode, turntable);
    }
  } catch (const Cancelled&) {
    std::fprintf(stderr, "\ncancelled: the project is as it was before this stage\n");
    return kCancelled;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nerror: %s\n", e.what());
    return kFailed;
  }
  return kUsage;
}
