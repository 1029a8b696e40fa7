// match: nearest-neighbour matching of descriptors for the selected image pairs (exhaustive,
// sequential, or by image retrieval; auto chooses by the number of photos), then geometric
// verification (F / E / H). Writes matches and two-view geometries.
#include <mutex>

#include "base/log.h"
#include "base/thread_pool.h"
#include "io/database.h"
#include "matching/descriptor_matcher.h"
#include "matching/image_retrieval.h"
#include "matching/pair_selection.h"
#include "matching/two_view_verifier.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

class MatchStage : public Stage {
 public:
  bool writesDatabase() const override { return true; }
  const StageSchema& schema() const override {
    static const StageSchema s{
        "match",
        "Match images",
        {
            {"mode", "Which photos to compare", ParamLevel::Basic, ParamType::Choice, "auto", 0, 0, "",
             "auto: every pair up to 'exhaustive_up_to' photos, retrieval above; exhaustive: every pair; sequential: each image with the next 'overlap' by name; "
             "retrieval: each image with its most similar ones (a vocabulary tree of its own features)",
             {"auto", "exhaustive", "sequential", "retrieval"}},
            {"exhaustive_up_to", "Compare every pair up to", ParamLevel::More, ParamType::Int, 40, 2, 100000, "photos",
             "auto mode: up to this many photos every pair is compared, above it only retrieved ones (every pair grows with the square of the count; measured crossover on the sample: 30 photos 0.9 s vs 1.1 s, 50 photos 2.2 s vs 1.7 s)"},
            {"retrieval_images", "Similar photos to compare", ParamLevel::More, ParamType::Int, 20, 1, 1000, "images",
             "retrieval (and loop detection): how many of the most similar photos each photo is compared with", {}, 12, 30},
            {"retrieval_neighbours", "Following photos to compare too", ParamLevel::More, ParamType::Int, 3, 0, 1000, "images",
             "retrieval: also compare each photo with the next ones by name (photos taken one after another overlap)"},
            {"loop_detection", "Find where a sequence returns", ParamLevel::More, ParamType::Bool, false, 0, 0, "",
             "sequential mode: also compare each photo with its most similar ones, to close loops of a video or a drive"},
            {"overlap", "Following photos to compare", ParamLevel::Basic, ParamType::Int, 10, 1, 1000, "images", "sequential mode: how many following images to match"},
            {"loop", "Photos go round in a ring", ParamLevel::Basic, ParamType::Bool, false, 0, 0, "", "sequential mode: the sequence is a closed ring (last matches first)"},
            {"ratio", "Match distinctiveness (ratio test)", ParamLevel::More, ParamType::Float, 0.8, 0.3, 1.0, "", "Lowe's ratio test: best / second-best distance"},
            {"max_distance", "Largest descriptor distance", ParamLevel::More, ParamType::Float, 0.7, 0.1, 1.42, "", "largest descriptor distance accepted (unit vectors)"},
            {"cross_check", "Only mutual best matches", ParamLevel::More, ParamType::Bool, true, 0, 0, "", "keep only mutual best matches"},
            {"max_error", "Largest geometric error", ParamLevel::More, ParamType::Float, 4.0, 0.5, 20.0, "px", "epipolar / homography error for geometric inliers"},
            {"min_inliers", "Fewest matches per photo pair", ParamLevel::More, ParamType::Int, 15, 8, 1000, "matches", "pairs with fewer verified matches are discarded"},
        }};
    return s;
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    MatchOptions mo;
    mo.ratio = params.at("ratio").get<double>();
    mo.max_distance = params.at("max_distance").get<double>();
    mo.cross_check = params.at("cross_check").get<bool>();
    VerifyOptions vo;
    vo.max_error = params.at("max_error").get<double>();
    vo.min_inliers = params.at("min_inliers").get<int>();

    Database db(project.databasePath());
    const auto cameras = db.readCameras();
    std::vector<DbImage> images = db.readImages();
    std::sort(images.begin(), images.end(), [](const DbImage& a, const DbImage& b) { return a.name < b.name; });
    const int n = static_cast<int>(images.size());
    std::vector<DescriptorMatrix> desc(n);
    std::vector<std::vector<Keypoint>> kps(n);
    progress.report(0.0, "loading features");
    for (int i = 0; i < n; ++i) {
      kps[i] = db.readKeypoints(images[i].image_id);
      desc[i] = toUnitFloat(db.readDescriptors(images[i].image_id));
    }
    PairMode mode = pairModeFromName(params.at("mode").get<std::string>());
    if (mode == PairMode::Auto) mode = n <= params.at("exhaustive_up_to").get<int>() ? PairMode::Exhaustive : PairMode::Retrieval;
    const bool loops = mode == PairMode::Sequential && params.at("loop_detection").get<bool>();
    // A video or a drive with frames missing: sequential matching then bridges each gap with fewer
    // overlapping frames than asked; say where.
    nlohmann::json gaps = nlohmann::json::array();
    if (mode == PairMode::Sequential) {
      std::vector<std::string> names;
      for (const auto& im : images) names.push_back(im.name);
      for (const auto& g : sequenceGaps(names)) {
        logWarn("match: the sequence has a gap: ", g, "; sequential matching compares across it");
        gaps.push_back(g);
      }
    }
    std::vector<std::pair<int, int>> pairs;
    if (mode == PairMode::Retrieval || loops) {
      progress.report(0.0, "finding similar photos");
      RetrievalOptions ro;
      ro.images = params.at("retrieval_images").get<int>();
      ro.neighbours = mode == PairMode::Retrieval ? params.at("retrieval_neighbours").get<int>() : params.at("overlap").get<int>();
      ro.wrap = params.at("loop").get<bool>();
      pairs = retrievalPairs(desc, ro);
    } else {
      pairs = selectPairs(n, mode, params.at("overlap").get<int>(), params.at("loop").get<bool>());
    }
    const std::string mode_used = std::string(pairModeName(mode)) + (loops ? " + loop detection" : "");
    std::vector<std::vector<FeatureMatch>> raw(pairs.size());
    std::vector<TwoViewGeometry> geo(pairs.size());
    std::mutex m;
    size_t done = 0;
    ThreadPool::global().parallelFor(pairs.size(), [&](size_t k) {
      progress.check();
      const auto [i, j] = pairs[k];
      raw[k] = matchDescriptors(desc[i], desc[j], mo);
      VerifyOptions v = vo;
      v.seed = static_cast<unsigned>(k + 1);
      geo[k] = verifyPair(kps[i], kps[j], cameras.at(images[i].camera_id), cameras.at(images[j].camera_id), raw[k], v);
      std::lock_guard<std::mutex> lock(m);
      ++done;
      progress.report(static_cast<double>(done) / pairs.size(), images[i].name + " - " + images[j].name + ": " +
                      std::to_string(geo[k].inliers.size()) + " verified matches");
    });
    int verified = 0;
    size_t total_inliers = 0;
    db.begin();
    try {
      db.clearMatches();
      db.setStageStamp("match", project.stage("match").stamp);
      for (size_t k = 0; k < pairs.size(); ++k) {
        const auto [i, j] = pairs[k];
        if (raw[k].empty()) continue;
        db.writeMatches(images[i].image_id, images[j].image_id, raw[k]);
        if (static_cast<int>(geo[k].inliers.size()) >= vo.min_inliers) {
          db.writeTwoViewGeometry(images[i].image_id, images[j].image_id, geo[k]);
          ++verified;
          total_inliers += geo[k].inliers.size();
        }
      }
      db.commit();
    } catch (...) {
      db.rollback();
      throw;
    }
    // Images that share no verified pair with anything cannot be registered.
    std::vector<int> links(n, 0);
    for (size_t k = 0; k < pairs.size(); ++k)
      if (static_cast<int>(geo[k].inliers.size()) >= vo.min_inliers) { ++links[pairs[k].first]; ++links[pairs[k].second]; }
    nlohmann::json isolated = nlohmann::json::array();
    for (int i = 0; i < n; ++i)
      if (links[i] == 0) {
        isolated.push_back(images[i].name);
        logWarn("match: ", images[i].name, " shares no verified matches with any other image");
      }
    logInfo("match: ", pairs.size(), " pairs (", mode_used, "), ", verified, " verified");
    return {{"mode", mode_used}, {"pairs", pairs.size()}, {"verified_pairs", verified}, {"verified_matches", total_inliers}, {"isolated_images", isolated}, {"sequence_gaps", gaps}};
  }
};

}  // namespace

std::unique_ptr<Stage> makeMatchStage() { return std::make_unique<MatchStage>(); }

}  // namespace parallax
