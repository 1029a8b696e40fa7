// match: nearest-neighbour matching of descriptors for the selected image pairs (exhaustive,
// sequential, or by image retrieval; auto chooses by the number of photos), then geometric
// verification (F / E / H). Writes matches and two-view geometries.
#include <algorithm>
#include <map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "base/timer.h"
#include "io/database.h"
#include "matching/descriptor_matcher.h"
#include "matching/image_retrieval.h"
#include "matching/pair_selection.h"
#include "matching/two_view_verifier.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
struct MatchParams {
  PairMode mode = PairMode::Auto;
  int exhaustive_up_to = 40;
  int retrieval_images = 20;
  int retrieval_neighbours = 3;
  bool loop_detection = false;
  int overlap = 10;
  bool loop = false;
  MatchOptions match;
  VerifyOptions verify;
};

const BoundSchema<MatchParams>& bound() {
  static const BoundSchema<MatchParams> s = [] {
    using P = MatchParams;
    BoundSchema<P> b("match", "Match images");
    b.addChoice(&P::mode, "mode", "Which photos to compare",
                "auto: every pair up to 'exhaustive_up_to' photos, retrieval above; exhaustive: every pair; sequential: each image with the next 'overlap' by name; "
                "retrieval: each image with its most similar ones (a vocabulary tree of its own features)",
                {{"auto", PairMode::Auto, "Automatic (by photo count)"},
                 {"exhaustive", PairMode::Exhaustive, "Every pair"},
                 {"sequential", PairMode::Sequential, "In name order (video, drive)"},
                 {"retrieval", PairMode::Retrieval, "Most similar photos"}});
    b.add(&P::exhaustive_up_to, "exhaustive_up_to", "Compare every pair up to",
          "auto mode: up to this many photos every pair is compared, above it only retrieved ones (every pair grows with the square of the count; measured crossover on the sample: 30 photos 0.9 s vs 1.1 s, 50 photos 2.2 s vs 1.7 s)")
        .more().range(2, 100000).units("photos");
    b.add(&P::retrieval_images, "retrieval_images", "Similar photos to compare",
          "retrieval (and loop detection): how many of the most similar photos each photo is compared with")
        .more().range(1, 1000).units("images").presets(12, 30);
    b.add(&P::retrieval_neighbours, "retrieval_neighbours", "Following photos to compare too",
          "retrieval: also compare each photo with the next ones by name (photos taken one after another overlap)")
        .more().range(0, 1000).units("images");
    b.add(&P::loop_detection, "loop_detection", "Find where a sequence returns",
          "sequential mode: also compare each photo with its most similar ones, to close loops of a video or a drive")
        .more();
    b.add(&P::overlap, "overlap", "Following photos to compare", "sequential mode: how many following images to match").range(1, 1000).units("images");
    b.add(&P::loop, "loop", "Photos go round in a ring", "sequential mode: the sequence is a closed ring (last matches first)");
    b.add(member(&P::match, &MatchOptions::ratio), "ratio", "Match distinctiveness (ratio test)", "Lowe's ratio test: best / second-best distance")
        .more().range(0.3, 1.0);
    b.add(member(&P::match, &MatchOptions::max_distance), "max_distance", "Largest descriptor distance",
          "largest descriptor distance accepted (unit vectors)")
        .more().range(0.1, 1.42);
    b.add(member(&P::match, &MatchOptions::cross_check), "cross_check", "Only mutual best matches", "keep only mutual best matches").more();
    b.addChoice(member(&P::match, &MatchOptions::search), "nearest_neighbours", "How the closest features are found",
                "exact: each feature compared with every feature of the other photo; approximate: FLANN's kd-trees, which miss a few % "
                "of the matches but grow with the feature count instead of its square; auto: approximate only where it is the faster "
                "(measured: above about 20,000 features a photo on processors without AVX-512 VNNI; never on those with it)",
                {{"auto", NeighbourSearch::Auto, "Automatic (the faster)"},
                 {"exact", NeighbourSearch::Exact, "Exact (every feature compared)"},
                 {"approximate", NeighbourSearch::Approximate, "Approximate (very many features)"}})
        .more().addedLater();
    b.add(member(&P::verify, &VerifyOptions::max_error), "max_error", "Largest geometric error", "epipolar / homography error for geometric inliers")
        .more().range(0.5, 20.0).units("px");
    b.add(member(&P::verify, &VerifyOptions::min_inliers), "min_inliers", "Fewest matches per photo pair", "pairs with fewer verified matches are discarded")
        .more().range(8, 1000).units("matches");
    return b;
  }();
  return s;
}

class MatchStage : public Stage {
 public:
  bool writesDatabase() const override { return true; }
  const StageSchema& schema() const override { return bound().schema(); }

  // Task t: matches and verified geometries of its block of pairs, into a database file of its own.
  void runTask(const Project& project, const TaskPlan& plan, size_t t, const Progress& progress) const override {
    const auto& d = plan.data;
    MatchInputs in;
    for (const auto& im : d.at("images")) in.images.push_back({im.at(1).get<int>(), im.at(0).get<std::string>(), im.at(2).get<int>()});
    const Database db(project.databasePath());
    in.cameras = db.readCameras();
    const size_t n = in.images.size(), per = d.at("per_task").get<size_t>();
    in.desc.resize(n);
    in.kps.resize(n);
    std::vector<bool> loaded(n, false);
    const auto& pairs = d.at("pairs");
    for (size_t k = t * per; k < std::min(pairs.size(), (t + 1) * per); ++k)
      for (int side = 0; side < 2; ++side) {
        const size_t i = pairs[k].at(side).get<size_t>();
        if (i >= n) throw Error(project.dir().string(), "match task plan names photo " + std::to_string(i) + " of " + std::to_string(n));
        if (loaded[i]) continue;
        in.kps[i] = db.readKeypoints(in.images[i].image_id);
        in.desc[i] = prepareForMatching(db.readDescriptors(in.images[i].image_id));
        loaded[i] = true;
      }
    matchBlock(project, plan, t, in, progress);
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    Database db(project.databasePath());
    const auto cameras = db.readCameras();
    std::vector<DbImage> images = db.readImages();
    std::sort(images.begin(), images.end(), [](const DbImage& a, const DbImage& b) { return a.name < b.name; });
    const int n = static_cast<int>(images.size());
    const MatchParams p = bound().read(params);
    PairMode mode = p.mode;
    if (mode == PairMode::Auto) mode = n <= p.exhaustive_up_to ? PairMode::Exhaustive : PairMode::Retrieval;
    const bool loops = mode == PairMode::Sequential && p.loop_detection;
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
    // Every photo's features in memory: for retrieval, and for tasks run here (a cluster's tasks
    // read the ones they need themselves).
    const auto executor = makeExecutor(project);
    std::vector<MatchDescriptors> desc(n);
    std::vector<std::vector<Keypoint>> kps(n);
    if (mode == PairMode::Retrieval || loops || executor->name() == "local") {
      progress.report(0.0, "loading features");
      const Timer load;
      for (int i = 0; i < n; ++i) {
        kps[i] = db.readKeypoints(images[i].image_id);
        desc[i] = prepareForMatching(db.readDescriptors(images[i].image_id));
      }
      logDebug("match: features of ", n, " photos loaded in ", load.seconds(), " s");
    }
    std::vector<std::pair<int, int>> pairs;
    if (mode == PairMode::Retrieval || loops) {
      progress.report(0.0, "finding similar photos");
      RetrievalOptions ro;
      ro.images = p.retrieval_images;
      ro.neighbours = mode == PairMode::Retrieval ? p.retrieval_neighbours : p.overlap;
      ro.wrap = p.loop;
      std::vector<DescriptorMatrix> unit(n);
      for (int i = 0; i < n; ++i) unit[i] = byteMatchingAvailable() ? toUnitFloat(desc[i].bytes) : desc[i].unit;
      pairs = retrievalPairs(unit, ro);
    } else {
      pairs = selectPairs(n, mode, p.overlap, p.loop);
    }
    const std::string mode_used = std::string(pairModeName(mode)) + (loops ? " + loop detection" : "");

    // The tasks: blocks of pairs (pipeline/executor.h), the same wherever they run.
    TaskPlan plan;
    plan.stage = "match";
    const size_t per = executor->itemsPerTask(pairs.size(), "pairs");
    plan.count = (pairs.size() + per - 1) / per;
    plan.data = {{"params", params}, {"per_task", per}, {"features", project.stage("features").stamp},
                 {"images", nlohmann::json::array()}, {"pairs", nlohmann::json::array()}};
    for (const auto& im : images) plan.data["images"].push_back({im.name, im.image_id, im.camera_id});
    for (const auto& [i, j] : pairs) plan.data["pairs"].push_back({i, j});
    MatchInputs in{images, cameras, std::move(desc), std::move(kps)};
    const auto output = [&](size_t t) { return taskOutput(project, "match", t, ".db"); };
    runTasks(project, plan, [&](size_t t, const Progress& p) { matchBlock(project, plan, t, in, p); }, output, progress.sub(0.05, 0.95));

    // Merge: every task's matches and geometries into database.db, in one transaction (timed apart:
    // on a cluster it is the part that stays on the submitting node).
    const Timer merge;
    progress.report(0.95, "gathering the matches of " + std::to_string(plan.count) + " tasks");
    int verified = 0;
    size_t total_inliers = 0;
    std::vector<int> links(n, 0);
    std::map<int, int> index_of;
    for (int i = 0; i < n; ++i) index_of[images[i].image_id] = i;
    db.begin();
    try {
      db.clearMatches();
      db.setStageStamp("match", project.stage("match").stamp);
      for (size_t t = 0; t < plan.count; ++t) {
        progress.check();
        const Database tdb(output(t), Database::Mode::ReadOnly);
        for (const auto& [ids, m] : tdb.readAllMatches()) db.writeMatches(ids.first, ids.second, m);
        for (const auto& [ids, g] : tdb.readAllTwoViewGeometries()) {
          db.writeTwoViewGeometry(ids.first, ids.second, g);
          ++verified;
          total_inliers += g.inliers.size();
          ++links[index_of.at(ids.first)];
          ++links[index_of.at(ids.second)];
        }
      }
      db.commit();
    } catch (...) {
      db.rollback();
      throw;
    }
    clearTasks(project, "match");
    // Images that share no verified pair with anything cannot be registered.
    nlohmann::json isolated = nlohmann::json::array();
    for (int i = 0; i < n; ++i)
      if (links[i] == 0) {
        isolated.push_back(images[i].name);
        logWarn("match: ", images[i].name, " shares no verified matches with any other image");
      }
    logInfo("match: ", pairs.size(), " pairs (", mode_used, "), ", verified, " verified");
    return {{"mode", mode_used},         {"pairs", pairs.size()},        {"verified_pairs", verified},
            {"verified_matches", total_inliers}, {"isolated_images", isolated}, {"sequence_gaps", gaps},
            {"merge_seconds", merge.seconds()}};
  }

 private:
  struct MatchInputs {
    std::vector<DbImage> images;  // sorted by name, as the plan's pair indices count them
    std::map<int, Camera> cameras;
    std::vector<MatchDescriptors> desc;
    std::vector<std::vector<Keypoint>> kps;
  };

  static void matchBlock(const Project& project, const TaskPlan& plan, size_t t, const MatchInputs& in, const Progress& progress) {
    const MatchParams p = bound().read(plan.data.at("params"));
    const MatchOptions& mo = p.match;
    const VerifyOptions& vo = p.verify;
    const auto& pairs = plan.data.at("pairs");
    const size_t per = plan.data.at("per_task").get<size_t>();
    writeDatabaseAtomic(taskOutput(project, "match", t, ".db"), [&](Database& tdb) {
      for (size_t k = t * per; k < std::min(pairs.size(), (t + 1) * per); ++k) {
        progress.check();
        const size_t i = pairs[k].at(0).get<size_t>(), j = pairs[k].at(1).get<size_t>();
        const auto raw = matchDescriptors(in.desc[i], in.desc[j], mo);
        if (raw.empty()) continue;
        VerifyOptions v = vo;
        v.seed = static_cast<unsigned>(k + 1);  // the pair's own seed: the same result in any task split
        const TwoViewGeometry geo = verifyPair(in.kps[i], in.kps[j], in.cameras.at(in.images[i].camera_id),
                                               in.cameras.at(in.images[j].camera_id), raw, v);
        tdb.writeMatches(in.images[i].image_id, in.images[j].image_id, raw);
        if (static_cast<int>(geo.inliers.size()) >= vo.min_inliers)
          tdb.writeTwoViewGeometry(in.images[i].image_id, in.images[j].image_id, geo);
      }
    });
  }
};

}  // namespace

std::unique_ptr<Stage> makeMatchStage() { return std::make_unique<MatchStage>(); }

}  // namespace parallax
