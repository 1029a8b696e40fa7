// features: detects and describes local features in every usable image, in parallel; writes
// keypoints and descriptors into database.db inside one transaction (rolled back on cancel).
#include <mutex>

#include "base/error.h"
#include "base/log.h"
#include "base/thread_pool.h"
#include "features/feature_extractor.h"
#include "io/database.h"
#include "io/image_metadata.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

class FeaturesStage : public Stage {
 public:
  bool writesDatabase() const override { return true; }
  const StageSchema& schema() const override {
    static const StageSchema s{
        "features",
        "Detect features",
        {
            {"type", "Feature detector", ParamLevel::Basic, ParamType::Choice, "sift", 0, 0, "", "detector: sift, asift (affine-simulated SIFT, for strong viewpoint changes) or akaze",
             {"sift", "asift", "akaze"}},
            {"max_features", "Most features per photo", ParamLevel::Basic, ParamType::Int, 8000, 100, 100000, "features", "most features kept per image (strongest first)", {}, 4000, 16000},
            {"max_image_size", "Largest photo size for features", ParamLevel::Basic, ParamType::Int, 1800, 200, 20000, "px", "images with a longer side are downscaled for detection (memory grows with its square)", {}, 1400, 3200},
            {"root_sift", "RootSIFT descriptors", ParamLevel::More, ParamType::Bool, true, 0, 0, "", "RootSIFT descriptors (Hellinger kernel), better matching"},
            {"contrast_threshold", "Weakest contrast kept", ParamLevel::More, ParamType::Float, 0.02, 0.001, 0.2, "", "SIFT contrast threshold: lower finds more features in flat images"},
            {"normalize_contrast", "Even out dark or hazy photos", ParamLevel::More, ParamType::Bool, true, 0, 0, "", "stretch each photo's brightness range before detection (dark or hazy photos)"},
        }};
    return s;
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    FeatureOptions opt;
    opt.type = featureTypeFromName(params.at("type").get<std::string>());
    opt.max_features = params.at("max_features").get<int>();
    opt.max_image_size = params.at("max_image_size").get<int>();
    opt.root_sift = params.at("root_sift").get<bool>();
    opt.contrast_threshold = params.at("contrast_threshold").get<double>();
    opt.normalize_contrast = params.at("normalize_contrast").get<bool>();

    std::vector<const ProjectImage*> todo;
    for (const auto& im : project.images)
      if (im.usable()) todo.push_back(&im);
    Database db(project.databasePath());
    db.begin();
    std::mutex db_mutex;
    size_t total = 0, done = 0;
    std::vector<std::string> empty;
    try {
      db.clearFeatures();  // the matches go with them
      db.clearStageStamps({"match"});
      db.setStageStamp("features", project.stage("features").stamp);
      ThreadPool::global().parallelFor(todo.size(), [&](size_t k) {
        progress.check();
        const ProjectImage& im = *todo[k];
        cv::Mat img;
        try {
          img = loadImageColor(project.imageDir() / im.name);
        } catch (const Error& e) {
          logWarn("features: ", e.what());
          std::lock_guard<std::mutex> lock(db_mutex);
          empty.push_back(im.name);
          db.writeKeypoints(im.image_id, {});
          db.writeDescriptors(im.image_id, cv::Mat(0, 128, CV_8U));
          return;
        }
        ImageFeatures f = extractFeatures(img, opt);
        std::lock_guard<std::mutex> lock(db_mutex);
        db.writeKeypoints(im.image_id, f.keypoints);
        db.writeDescriptors(im.image_id, f.descriptors);
        total += f.keypoints.size();
        if (f.keypoints.size() < 50) empty.push_back(im.name);
        ++done;
        progress.report(static_cast<double>(done) / todo.size(),
                        im.name + ": " + std::to_string(f.keypoints.size()) + " features");
      });
      db.commit();
    } catch (...) {
      db.rollback();
      throw;
    }
    for (const auto& n : empty) logWarn("features: ", n, " has almost no features (blurred, flat or dark?)");
    const double mean = todo.empty() ? 0 : static_cast<double>(total) / todo.size();
    logInfo("features: ", todo.size(), " images, ", mean, " features per image");
    return {{"images", todo.size()}, {"features_total", total}, {"features_per_image", mean}, {"few_features", empty}};
  }
};

}  // namespace

std::unique_ptr<Stage> makeFeaturesStage() { return std::make_unique<FeaturesStage>(); }

}  // namespace parallax
