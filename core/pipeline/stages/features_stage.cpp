// features: detects and describes local features in every usable image, as tasks of a few
// photos each (on this computer's cores or a cluster's jobs); then writes every task's keypoints,
// descriptors and keypoint colours (for the sparse points' colours, sfm/colorize.h) into
// database.db inside one transaction (rolled back on cancel).
#include <algorithm>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "base/timer.h"
#include "features/feature_extractor.h"
#include "io/database.h"
#include "io/image_metadata.h"
#include "io/photo_handoff.h"
#include "io/photo_masks.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"
#include "tasks/task_record.h"
#include "sfm/colorize.h"

namespace parallax {

namespace {

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
const BoundSchema<FeatureOptions>& bound() {
  static const BoundSchema<FeatureOptions> s = [] {
    using O = FeatureOptions;
    BoundSchema<O> b("features", "Detect features");
    b.addChoice(&O::type, "type", "Feature detector", "detector: sift, asift (affine-simulated SIFT, for strong viewpoint changes) or akaze",
                {{"sift", FeatureType::Sift, "SIFT (the usual choice)"},
                 {"asift", FeatureType::Asift, "ASIFT (strong changes of viewpoint)"},
                 {"akaze", FeatureType::Akaze, "AKAZE (fast)"}});
    b.add(&O::max_features, "max_features", "Most features per photo", "most features kept per image (strongest first)")
        .range(100, 100000).units("features").presets(4000, 16000);
    b.add(&O::max_image_size, "max_image_size", "Largest photo size for features",
          "images with a longer side are downscaled for detection (memory grows with its square)")
        .range(200, 20000).units("px").presets(1400, 3200);
    b.add(&O::root_sift, "root_sift", "RootSIFT descriptors", "RootSIFT descriptors (Hellinger kernel), better matching").more();
    b.add(&O::contrast_threshold, "contrast_threshold", "Weakest contrast kept", "SIFT contrast threshold: lower finds more features in flat images")
        .more().range(0.001, 0.2);
    b.add(&O::normalize_contrast, "normalize_contrast", "Even out dark or hazy photos",
          "stretch each photo's brightness range before detection (dark or hazy photos)")
        .more();
    b.add(&O::adapt_contrast, "adapt_contrast", "Look again in faint photos",
          "a photo with very few features (faint textures, a black background) is searched again at a lower contrast threshold")
        .more().addedLater();
    b.then([](O& o) { o.check(); });
    return b;
  }();
  return s;
}

class FeaturesStage : public Stage {
 public:
  bool writesDatabase() const override { return true; }
  const StageSchema& schema() const override { return bound().schema(); }

  // The photo's mask, or none (named in the log) where it cannot be used.
  static cv::Mat photoMask(const std::string& path, const cv::Mat& photo) {
    try {
      return readPhotoMask(path, photo.cols, photo.rows);
    } catch (const Error& e) {
      logWarn("features: mask not used: ", e.what());
      return cv::Mat();
    }
  }

  // Task i: the features of its block of photos, into a database file of its own.
  void runTask(const Project& project, const TaskPlan& plan, size_t index, const Progress& progress) const override {
    const nlohmann::json& d = plan.data;
    const FeatureOptions opt = bound().read(d.at("params"));
    const size_t per = d.at("per_task").get<size_t>();
    const auto& images = d.at("images");
    writeDatabaseAtomic(taskOutput(project, "features", index, ".db"), [&](Database& tdb) {
      for (size_t k = index * per; k < std::min(images.size(), (index + 1) * per); ++k) {
        progress.check();
        const std::string name = images[k].at(0).get<std::string>();
        const int id = images[k].at(1).get<int>();
        cv::Mat img;
        try {
          img = photo_handoff::take(project.imageDir() / name);  // decoded by this run's import, if kept
          if (img.empty()) img = loadImageColor(project.imageDir() / name);
        } catch (const Error& e) {
          logWarn("features: ", e.what());
          tdb.writeKeypoints(id, {});
          tdb.writeDescriptors(id, cv::Mat(0, 128, CV_8U));
          tdb.writeKeypointColours(id, {});
          continue;
        }
        const cv::Mat mask = images[k].size() > 3 ? photoMask(images[k].at(3).get<std::string>(), img) : cv::Mat();
        const ImageFeatures f = extractFeatures(img, opt, mask.empty() ? nullptr : &mask);
        tdb.writeKeypoints(id, f.keypoints);
        tdb.writeDescriptors(id, f.descriptors);
        tdb.writeKeypointColours(id, keypointColours(img, f.keypoints));
      }
    });
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    std::vector<const ProjectImage*> todo;
    for (const auto& im : project.images)
      if (im.usable()) todo.push_back(&im);
    // The tasks: blocks of photos (pipeline/executor.h), the same wherever they run.
    TaskPlan plan;
    plan.stage = "features";
    const size_t per = makeExecutor(project)->itemsPerTask(todo.size(), "images");
    plan.count = (todo.size() + per - 1) / per;
    // The plan names what the tasks read, so a task kept from an earlier run is reused only when
    // its photos and the import are still the same.
    plan.data = {{"params", params}, {"per_task", per}, {"import", project.stage("import").stamp}, {"images", nlohmann::json::array()}};
    for (const auto* im : todo) {
      nlohmann::json row = {im->name, im->image_id, fileStamp(project.imageDir() / im->name)};
      if (!im->mask.empty()) row.push_back(im->mask), row.push_back(fileStamp(im->mask));
      plan.data["images"].push_back(row);
    }
    const auto output = [&](size_t i) { return taskOutput(project, "features", i, ".db"); };
    runTasks(project, plan, [&](size_t i, const Progress& p) { runTask(project, plan, i, p); }, output, progress.sub(0, 0.95));

    // Merge: every task's rows into database.db, in one transaction, in photo order (timed apart:
    // on a cluster it is the part that stays on the submitting node).
    const Timer merge;
    progress.report(0.95, "gathering the features of " + std::to_string(plan.count) + " tasks");
    Database db(project.databasePath());
    db.begin();
    size_t total = 0;
    std::vector<std::string> empty;
    try {
      db.clearFeatures();  // the matches go with them
      db.clearStageStamps({"match"});
      db.setStageStamp("features", project.stage("features").stamp);
      for (size_t t = 0; t < plan.count; ++t) {
        progress.check();
        const Database tdb(output(t), Database::Mode::ReadOnly);
        for (size_t k = t * per; k < std::min(todo.size(), (t + 1) * per); ++k) {
          const int id = todo[k]->image_id;
          const auto kps = tdb.readKeypoints(id);
          const cv::Mat desc = tdb.readDescriptors(id);
          // (A task kept from an older Parallax has no colours: sfm then reads the photo for them.)
          const auto colours = tdb.readKeypointColours(id);
          if (kps.size() != static_cast<size_t>(desc.rows) || (!colours.empty() && kps.size() != colours.size()))
            throw Error(output(t).string(), "keypoints, descriptors and colours of " + todo[k]->name + " disagree");
          db.writeKeypoints(id, kps);
          db.writeDescriptors(id, desc);
          if (!colours.empty()) db.writeKeypointColours(id, colours);
          total += kps.size();
          if (kps.size() < 50) empty.push_back(todo[k]->name);
        }
      }
      db.commit();
    } catch (...) {
      db.rollback();
      throw;
    }
    clearTasks(project, "features");
    for (const auto& n : empty) logWarn("features: ", n, " has almost no features (blurred, flat or dark?)");
    const double mean = todo.empty() ? 0 : static_cast<double>(total) / todo.size();
    logInfo("features: ", todo.size(), " images, ", mean, " features per image");
    return {{"images", todo.size()}, {"features_total", total}, {"features_per_image", mean}, {"few_features", empty},
            {"merge_seconds", merge.seconds()}};
  }

};

}  // namespace

std::unique_ptr<Stage> makeFeaturesStage() { return std::make_unique<FeaturesStage>(); }

}  // namespace parallax
