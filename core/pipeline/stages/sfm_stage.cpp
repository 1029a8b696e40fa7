// sfm: incremental structure from motion on the verified matches; writes sparse/ (COLMAP text
// model, coloured sparse.ply, bundle.out + list.txt, model.nvm, summary.json). The mapper is one
// task (pipeline/executor.h) that assembles the new sparse/ as tasks/sfm/task_0.out/: on this
// computer it runs in this process; on a cluster it is a job of its own on a whole node, and the
// submitting machine only moves the finished folder in. Either way the folder is swapped in whole.
#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/timer.h"
#include "io/database.h"
#include "io/known_cameras.h"
#include "io/model_io.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"
#include "sfm/colorize.h"
#include "sfm/focal_search.h"
#include "sfm/incremental_mapper.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

nlohmann::json modelSummary(const Reconstruction& rec, int total_images) {
  nlohmann::json j;
  j["registered"] = rec.numRegistered();
  j["images"] = total_images;
  j["points"] = rec.points.size();
  j["mean_track_length"] = rec.meanTrackLength();
  j["mean_reprojection_error_px"] = rec.meanReprojectionError();
  for (const auto& [id, c] : rec.cameras) {
    nlohmann::json jc{{"camera_id", id}, {"model", cameraModelName(c.model)}, {"params", c.params}};
    j["cameras"].push_back(jc);
  }
  return j;
}

void writeModel(const Reconstruction& rec, const fs::path& dir) {
  writeColmapText(rec, dir);
  writePointsPly(rec, dir / "sparse.ply");
}

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
enum class MapperKind { Incremental, Global };
struct SfmParams {
  MapperKind mapper = MapperKind::Incremental;
  MapperOptions options;
  bool keep_intrinsics = false;
};

const BoundSchema<SfmParams>& bound() {
  static const BoundSchema<SfmParams> s = [] {
    using P = SfmParams;
    using M = MapperOptions;
    BoundSchema<P> b("sfm", "Structure from motion");
    b.addChoice(&P::mapper, "mapper", "How cameras are found",
                "incremental: photo by photo from the best pair (the most robust); global: all at once from the pairs' relative poses "
                "(rotation averaging, then positions), one model",
                {{"incremental", MapperKind::Incremental, "Photo by photo (most robust)"}, {"global", MapperKind::Global, "All at once (global)"}})
        .more();
    b.add(member(&P::options, &M::max_reproj_error), "max_reproj_error", "Largest reprojection error",
          "observations farther than this from their projection are outliers")
        .more().range(0.5, 20.0).units("px");
    b.add(member(&P::options, &M::min_tri_angle_deg), "min_tri_angle", "Smallest triangulation angle",
          "points seen under a smaller angle are too uncertain and dropped")
        .more().range(0.1, 20.0).units("deg");
    b.add(member(&P::options, &M::refine_focal), "refine_focal", "Refine focal lengths", "refine focal lengths in bundle adjustment");
    b.addTextChoice(member(&P::options, &M::refine_distortion), "refine_distortion", "Refine lens distortion",
                    "radial distortion to refine: auto (by field of view), none, k1 or k1k2",
                    {{"auto", "Automatic (by field of view)"}, {"none", "None"}, {"k1", "One coefficient (k1)"}, {"k1k2", "Two coefficients (k1, k2)"}});
    b.add(member(&P::options, &M::refine_principal_point), "refine_principal_point", "Refine the image centre",
          "refine the principal point in the final adjustments")
        .more().presets(false, true);
    b.add(member(&P::options, &M::self_calibrate), "self_calibrate", "Estimate unknown focal lengths",
          "estimate the focal length of cameras without EXIF from the fundamental matrices")
        .more();
    b.add(member(&P::options, &M::multiple_models), "multiple_models", "Allow several separate models",
          "start new models for images that do not connect to the first")
        .more();
    b.add(member(&P::options, &M::min_model_size), "min_model_size", "Fewest photos in a model", "smaller models are discarded")
        .more().range(2, 100000).units("images");
    b.add(member(&P::options, &M::local_ba_images), "local_ba_images", "Photos adjusted together", "images adjusted together after each registration")
        .more().range(2, 100).units("images");
    b.add(member(&P::options, &M::seed), "seed", "Random seed", "random seed for robust estimation (same seed, same result)")
        .more().range(0, 1000000);
    b.add(&P::keep_intrinsics, "keep_intrinsics", "Keep the given camera calibration",
          "use the known intrinsics given by import-cameras --intrinsics-only and keep them fixed (poses only)")
        .more();
    return b;
  }();
  return s;
}

class SfmStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.sparseDir() / "images.txt"};
  }
  std::vector<std::filesystem::path> outputFolders(const Project& project) const override { return {project.sparseDir()}; }

  std::string externalFingerprint(const Project& project, const nlohmann::json&) const override {
    // The known intrinsics, when the project has them, are an input.
    std::error_code ec;
    if (!std::filesystem::exists(project.knownIntrinsicsPath(), ec)) return "";
    return readTextFile(project.knownIntrinsicsPath());
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    // What the mapper reads, so that a model kept from an interrupted run is reused only when its
    // inputs are the same: the database as the earlier stages left it, the known intrinsics.
    const nlohmann::json data = {{"params", params},
                                 {"inputs", {stageStamp(project, "import"), stageStamp(project, "features"), stageStamp(project, "match")}},
                                 {"known_intrinsics", hexHash(fnv1a(externalFingerprint(project, params)))}};
    const fs::path out = runWholeNodeTask(
        project, "sfm", data, [&](const fs::path& dir, const Progress& p) { reconstruct(project, params, dir, p); }, progress.sub(0.0, 0.99));
    const nlohmann::json summary = readJsonFile(out / "summary.json", "the structure-from-motion task's summary");
    swapInDirectory(out, project.sparseDir());
    clearTasks(project, "sfm");
    logInfo("sfm: registered ", summary["registered"].get<int>(), " / ", summary["images"].get<int>(), " images, ",
            summary["points"].get<size_t>(), " points, mean track ", summary["mean_track_length"].get<double>(),
            ", mean reprojection error ", summary["mean_reprojection_error_px"].get<double>(), " px");
    return summary;
  }

  // The mapper on a cluster's node: the model (and every other model found) into tasks/sfm/task_0.out/.
  void runTask(const Project& project, const TaskPlan& plan, size_t, const Progress& progress) const override {
    runWholeNodeTaskHere(
        project, "sfm", [&](const fs::path& dir, const Progress& p) { reconstruct(project, plan.data.at("params"), dir, p); }, progress);
  }

 private:
  void reconstruct(const Project& project, const nlohmann::json& params, const fs::path& tmp, const Progress& progress) const {
    const SfmParams p = bound().read(params);
    MapperOptions mo = p.options;
    const bool keep = p.keep_intrinsics;
    std::map<std::string, Camera> known;
    if (keep) {
      known = readKnownIntrinsics(project.knownIntrinsicsPath());
      // Known intrinsics are final: no self-calibration, nothing refined but the poses.
      mo.refine_focal = false;
      mo.refine_distortion = "none";
      mo.refine_principal_point = false;
      mo.self_calibrate = false;
    }
    Timer timer;
    MapperInput input;
    std::map<int, std::vector<KeypointColour>> stored_colours;  // from the features stage
    {
      Database db(project.databasePath());
      input.cameras = db.readCameras();
      int next_camera = 1;
      for (const auto& [id, c] : input.cameras) next_camera = std::max(next_camera, id + 1);
      for (const auto& im : db.readImages()) {
        MapperImage mi{im.image_id, im.camera_id, im.name, {}};
        if (keep) {
          auto it = known.find(im.name);
          if (it == known.end())
            throw Error(project.knownIntrinsicsPath().string(), "has no intrinsics for " + im.name);
          Camera c = it->second;
          c.camera_id = next_camera++;
          c.has_prior_focal = true;
          input.cameras[c.camera_id] = c;
          mi.camera_id = c.camera_id;
        }
        for (const auto& k : db.readKeypoints(im.image_id)) mi.points2d.emplace_back(k.x, k.y);
        auto colours = db.readKeypointColours(im.image_id);
        if (!colours.empty() && colours.size() == mi.points2d.size()) stored_colours[im.image_id] = std::move(colours);
        input.graph.addImage(im.image_id, static_cast<int>(mi.points2d.size()));
        input.images.push_back(std::move(mi));
      }
      for (const auto& [key, g] : db.readAllTwoViewGeometries()) input.graph.addPair(key.first, key.second, g.inliers, g.config);
    }
    const int total = static_cast<int>(input.images.size());
    IncrementalMapper mapper(std::move(input), mo);
    // Photos whose keypoint colours the database lacks are read on the sampler's thread meanwhile,
    // at the keypoints the mapper holds (declared after the mapper: it stops before the mapper goes).
    std::vector<PhotoKeypoints> photos;
    for (const auto& im : mapper.input().images)
      if (!stored_colours.count(im.image_id) && !im.points2d.empty()) photos.push_back({im.image_id, im.name, &im.points2d});
    KeypointColourSampler sampler(project.imageDir(), std::move(photos));  // on its own thread, from here
    const bool global = p.mapper == MapperKind::Global;
    const auto runMapper = [global](IncrementalMapper& m, const Progress& pr) { return global ? m.runGlobal(pr) : m.run(pr); };
    FocalSearchReport focal_search;
    std::vector<Reconstruction> models = searchFocalLengths(mapper.input(), mo, runMapper(mapper, progress.sub(0.0, 0.45)),
                                                            mapper.selfCalibratedFocals(), runMapper,
                                                            progress.sub(0.45, 0.9), &focal_search);
    if (models.empty())
      throw Error(project.dir().string(), "no model could be built: the images share too few verified matches "
                                          "(too little overlap, or no texture)");
    progress.report(0.9, "colouring points");
    stored_colours.merge(sampler.takeColours());
    for (auto& m : models) {
      colorizePoints(m, stored_colours);
      m.updatePointErrors();
    }

    nlohmann::json summary;
    {
      const Reconstruction& best = models.front();
      writeModel(best, tmp);
      writeBundler(best, tmp / "bundle.out", tmp / "list.txt");
      writeNvm(best, tmp / "model.nvm");
      summary = modelSummary(best, total);
      summary["models"] = models.size();
      summary["mapper"] = global ? "global" : "incremental";
      std::vector<std::string> missing;
      for (const auto& [id, img] : best.images)
        if (!img.registered) missing.push_back(img.name);
      summary["unregistered"] = missing;
      for (size_t k = 1; k < models.size(); ++k) {
        writeModel(models[k], tmp / "models" / std::to_string(k));
        summary["other_models"].push_back(modelSummary(models[k], total));
      }
      for (const auto& [cam, f] : mapper.selfCalibratedFocals()) summary["self_calibrated_focal"][std::to_string(cam)] = f;
      summary["focal_search"] = focal_search.toJson();
      summary["sfm_seconds"] = timer.seconds();
      nlohmann::json times;
      for (const auto& [name, rec] : project.stages)
        if (name != "sfm" && rec.status == "done") times[name] = rec.seconds;
      times["sfm"] = timer.seconds();
      summary["stage_seconds"] = times;
      writeTextAtomic(tmp / "summary.json", summary.dump(2) + "\n");
      progress.check();
    }
  }
};

}  // namespace

std::unique_ptr<Stage> makeSfmStage() { return std::make_unique<SfmStage>(); }

}  // namespace parallax
