// stereo-rig: the dense cloud of a stereo-rig project (import-stereo), in place of dense. Disparity
// per keyframe, uncertainty, multi-view geometric and photometric checks, weighted fusion,
// visibility masks, radius outlier and voxel filters (stereo/stereo_fusion.h). Writes the dense
// workspace the later stages read (dense/fused.ply, dense/sparse with the keyframes' cameras,
// dense/images) plus dense/summary.json with the per-step table, swapped in whole.
#include <algorithm>
#include <filesystem>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "io/image_codec.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "mvs/dense_reconstructor.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"
#include "pipeline/stereo_project.h"
#include "tasks/task_record.h"
#include "stereo/stereo_fusion.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

// Poses found by sfm have an arbitrary scale: the stereo depth of the sparse points in a few
// keyframes gives it (median ratio of stereo depth to model depth).
double metricScale(const StereoSequence& seq, const Reconstruction& rec, const std::vector<int>& keys, const DisparityOptions& o,
                   const Progress& progress) {
  std::map<std::string, const Image*> by_name;
  for (const auto& [id, img] : rec.images)
    if (img.registered) by_name[img.name] = &img;
  std::vector<double> ratios;
  const int samples = std::min<int>(8, static_cast<int>(keys.size()));
  for (int s = 0; s < samples; ++s) {
    progress.check();
    const StereoFrame& f = seq.frames[keys[s * keys.size() / samples]];
    auto it = by_name.find(f.left);
    if (it == by_name.end()) continue;
    cv::Mat l, r;
    try {
      l = readImage(seq.left_dir / f.left, ImageMode::Grey);
      r = readImage(seq.right_dir / f.right, ImageMode::Grey);
    } catch (const Error&) {
      continue;  // a sample less for the scale
    }
    const cv::Mat d = computeDisparity(l, r, o);
    const Image& img = *it->second;
    for (size_t i = 0; i < img.points2d.size() && i < img.point3d_ids.size(); ++i) {
      const int64_t id = img.point3d_ids[i];
      if (id < 0 || !rec.points.count(id)) continue;
      const double z = (img.R() * rec.points.at(id).xyz + img.t).z();
      const int x = static_cast<int>(std::lround(img.points2d[i].x())), y = static_cast<int>(std::lround(img.points2d[i].y()));
      if (z <= 0 || x < 0 || y < 0 || x >= d.cols || y >= d.rows) continue;
      const float disp = d.at<float>(y, x);
      if (disp > 1) ratios.push_back(seq.rig.fx * seq.rig.baseline / disp / z);
    }
  }
  if (ratios.size() < 20)
    throw Error("stereo-rig", "cannot find the scale of the sfm poses: only " + std::to_string(ratios.size()) +
                                  " sparse points have a stereo depth (give the poses with import-stereo --poses)");
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
struct StereoRigParams {
  double keyframe_min_motion = 0.5;  // scene units
  double keyframe_min_turn = 5.0;    // degrees
  StereoFusionOptions fusion;
};

const BoundSchema<StereoRigParams>& bound() {
  static const BoundSchema<StereoRigParams> s = [] {
    using P = StereoRigParams;
    using F = StereoFusionOptions;
    BoundSchema<P> b("stereo-rig", "Stereo rig cloud");
    b.add(&P::keyframe_min_motion, "keyframe_min_motion", "Least motion between keyframes",
          "a frame becomes a keyframe when the rig moved at least this far since the last one (metres for KITTI)")
        .range(0.0, 1e6).units("scene units");
    b.add(&P::keyframe_min_turn, "keyframe_min_turn", "Least turn between keyframes", "a frame also becomes a keyframe when the rig turned at least this much")
        .more().range(0.0, 180.0).units("deg");
    b.add(member(&P::fusion, &F::disparity, &DisparityOptions::max_disparity), "max_disparity", "Largest disparity searched",
          "the nearest things the stereo matcher can see (a multiple of 16; larger: nearer, slower)")
        .range(16, 1024).units("px");
    b.add(member(&P::fusion, &F::disparity, &DisparityOptions::block_size), "block_size", "Stereo matching block",
          "side of the block compared between left and right photos (odd)")
        .more().range(1, 21).units("px");
    b.add(member(&P::fusion, &F::disparity, &DisparityOptions::wls), "wls_filter", "Smooth disparities (WLS)",
          "fill and smooth the disparity with an edge-aware filter (denser, slower)")
        .more();
    b.add(member(&P::fusion, &F::neighbourhood), "neighbourhood", "Keyframes compared",
          "each keyframe's points are checked against the keyframes around it (odd: 3 or 5)")
        .range(1, 9).units("keyframes").presets(3, 5);
    b.add(member(&P::fusion, &F::errors, &StereoErrors::sigma_pointing), "sigma_pointing", "Pointing error", "image position error from calibration")
        .more().range(0.01, 10.0).units("px");
    b.add(member(&P::fusion, &F::errors, &StereoErrors::sigma_matching), "sigma_matching", "Matching error", "disparity error of the stereo matcher")
        .more().range(0.01, 10.0).units("px");
    b.add(member(&P::fusion, &F::max_covariance_trace), "max_uncertainty", "Largest point uncertainty",
          "points whose position variance (covariance trace) is above this are dropped: far points are uncertain")
        .range(1e-6, 1e6).units("scene units²");
    b.add(member(&P::fusion, &F::max_distance), "max_distance", "Largest disagreement between keyframes",
          "a neighbouring keyframe agrees when its own point lies within this distance")
        .more().range(1e-6, 1e6).units("scene units");
    b.add(member(&P::fusion, &F::min_photo), "min_photo", "Least photo agreement",
          "mean correlation of the windows around a point in the neighbouring keyframes (higher: fewer, cleaner points; moving cars drop out)")
        .range(-1.0, 1.0);
    b.add(member(&P::fusion, &F::ncc_window), "ncc_window", "Correlation window", "side of the window correlated between keyframes (odd)")
        .more().range(3, 15).units("px");
    b.add(member(&P::fusion, &F::min_views), "min_views", "Keyframes that must agree", "keyframes whose stereo must agree on a point, the reference included")
        .more().range(1, 9).units("views");
    b.add(member(&P::fusion, &F::visibility_masks), "visibility_masks", "Skip what is already there",
          "a pixel where an earlier keyframe's point lands is not reconstructed again")
        .more();
    b.add(member(&P::fusion, &F::outlier_radius), "outlier_radius", "Stray point radius",
          "points with too few neighbours within this distance are dropped (0: off)")
        .more().range(0.0, 1e6).units("scene units");
    b.add(member(&P::fusion, &F::outlier_min_neighbours), "outlier_min_neighbours", "Least neighbours of a point", "for the stray point filter")
        .more().range(0, 100).units("points");
    b.add(member(&P::fusion, &F::voxel_size), "voxel_size", "Thin the cloud to one point per cube",
          "one point (the centroid) per cube of this size, per keyframe and over the whole cloud (0: off)")
        .range(0.0, 1e6).units("scene units").presets(0.1, 0.02);
    b.then([](P& p) {
      const StereoFusionOptions& o = p.fusion;
      if (o.min_views > o.neighbourhood)
        throw Error("stereo-rig.min_views", "is " + std::to_string(o.min_views) + " but only " + std::to_string(o.neighbourhood) +
                                                " keyframes are compared (stereo-rig.neighbourhood)");
    });
    return b;
  }();
  return s;
}

class StereoRigStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

  bool appliesTo(const Project& project) const override { return project.isStereo(); }

  std::string externalFingerprint(const Project& project, const nlohmann::json&) const override {
    if (!project.isStereo()) return "";
    std::string key = readTextFile(project.stereoRigPath());
    try {
      const StereoSequence s = readStereoRigFile(project);
      for (const auto& f : s.frames) key += "|" + fileStamp(s.right_dir / f.right);
    } catch (const Error&) {
      key += "|unreadable";
    }
    return key;
  }

  std::vector<fs::path> outputs(const Project& project) const override { return {project.denseDir() / "fused.ply"}; }
  std::vector<fs::path> outputFolders(const Project& project) const override { return {project.denseDir()}; }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    StereoSequence seq = readStereoRigFile(project);
    if (!fs::is_directory(seq.right_dir)) throw Error(seq.right_dir.string(), "the right photos' folder has gone");
    const StereoRigParams p = bound().read(params);
    const StereoFusionOptions& o = p.fusion;
    o.check();  // before any photo is read

    if (!fs::exists(project.sparseDir() / "images.txt"))
      throw Error(project.sparseDir().string(), "no poses (import-stereo with --poses, or run sfm first)");
    Reconstruction rec = readColmapText(project.sparseDir());
    setPosesFrom(seq, rec);
    double scale = 1.0;
    const bool metric = seq.poses_from.rfind("kitti", 0) == 0 || seq.poses_from.rfind("colmap", 0) == 0;
    if (!metric) {
      // sfm's poses: bring them to the rig's units first (keyframes are chosen by motion in metres).
      std::vector<int> all;
      for (int i = 0; i < static_cast<int>(seq.frames.size()); ++i)
        if (seq.frames[i].has_pose) all.push_back(i);
      if (all.size() < 2) throw Error("stereo-rig", "sfm registered " + std::to_string(all.size()) + " left photos: at least 2 are needed");
      scale = metricScale(seq, rec, all, o.disparity, progress);
      for (auto& f : seq.frames) f.t *= scale;
      for (auto& [id, img] : rec.images) img.t *= scale;
      logInfo("stereo-rig: sfm poses scaled by ", scale, " to the rig's baseline of ", seq.rig.baseline);
    }
    const std::vector<int> keys =
        chooseKeyframes(seq.frames, p.keyframe_min_motion, p.keyframe_min_turn);
    if (keys.size() < static_cast<size_t>(o.min_views))
      throw Error("stereo-rig", std::to_string(keys.size()) + " keyframes (of " + std::to_string(seq.frames.size()) +
                                    " frames) but stereo-rig.min_views is " + std::to_string(o.min_views) +
                                    ": lower stereo-rig.keyframe_min_motion");
    StereoFusionReport report;
    const PointCloud cloud = fuseStereoSequence(seq, keys, o, progress.sub(0.0, 0.93), report);
    if (cloud.size() == 0) throw Error("stereo-rig", "no point passed the checks (lower stereo-rig.min_photo or raise stereo-rig.max_uncertainty)");
    const nlohmann::json report_json = report.toJson();

    // The dense workspace, staged and swapped in whole: the cloud, the keyframes' cameras and photos.
    // A fixed name ending in ".staged": the project has one writer, and a run killed while staging
    // leaves a folder the next run's recovery knows to remove (recoverInterruptedWrites).
    const fs::path staged = project.dir() / ".dense.staged";
    try {
      fs::remove_all(staged);
      fs::create_directories(staged / "images");
      std::map<std::string, const Image*> by_name;
      for (const auto& [id, img] : rec.images)
        if (img.registered) by_name[img.name] = &img;
      Reconstruction model;
      for (int k : keys) {
        const StereoFrame& f = seq.frames[k];
        if (auto it = by_name.find(f.left); it != by_name.end()) {  // a keyframe has a pose: it is there
          Image copy = *it->second;
          copy.points2d.clear();
          copy.point3d_ids.clear();
          model.images[copy.image_id] = copy;
          model.cameras[copy.camera_id] = rec.cameras.at(copy.camera_id);
        }
        fs::copy_file(seq.left_dir / f.left, staged / "images" / f.left, fs::copy_options::overwrite_existing);
        progress.check();
      }
      writeColmapText(model, staged / "sparse");
      writeCloudPly(cloud, staged / "fused.ply");
      nlohmann::json summary = report_json;
      summary["method"] = "stereo-rig";
      summary["poses"] = seq.poses_from;
      summary["pose_scale"] = scale;
      writeTextAtomic(staged / "summary.json", summary.dump(1) + "\n");
    } catch (...) {
      std::error_code ec;
      fs::remove_all(staged, ec);
      throw;
    }
    swapInDirectory(staged, project.denseDir());
    progress.report(1.0, std::to_string(cloud.size()) + " points");
    logInfo("stereo-rig: ", cloud.size(), " points from ", keys.size(), " keyframes (", seq.frames.size(), " frames)\n", report.table());
    nlohmann::json s;
    s["method"] = "stereo-rig";
    s["points"] = cloud.size();
    s["frames"] = seq.frames.size();
    s["keyframes"] = keys.size();
    s["views"] = keys.size();
    s["pose_scale"] = scale;
    s["per_keyframe_mean"] = report_json["per_keyframe_mean"];
    s["points_before_final_filters"] = report.points_before_final;
    return s;
  }
};

}  // namespace

std::unique_ptr<Stage> makeStereoRigStage() { return std::make_unique<StereoRigStage>(); }

}  // namespace parallax
