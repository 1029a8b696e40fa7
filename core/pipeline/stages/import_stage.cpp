// import: reads the image folder, checks every picture, takes focal priors from EXIF and groups
// images into cameras; writes a fresh database.db (to a temporary file, renamed when complete).
#include <cerrno>
#include <algorithm>
#include <map>
#include <mutex>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/thread_pool.h"
#include "io/database.h"
#include "io/image_metadata.h"
#include "io/photo_handoff.h"
#include "io/photo_masks.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"
#include "tasks/task_record.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

// The photos of the image folder, sorted; with camera_mode per-folder also those in its subfolders
// (hidden folders, the project's own folder and links to folders are not entered: no loops).
// Entries that cannot be read are said by name (unless quiet) and skipped.
std::vector<fs::path> listPhotos(const Project& project, const std::string& camera_mode, bool quiet) {
  const fs::path dir = project.imageDir();
  const bool recurse = camera_mode == "per-folder";
  std::error_code ec;
  const fs::path project_dir = fs::weakly_canonical(project.dir(), ec);
  std::vector<fs::path> files;
  std::error_code list_ec;
  auto visit = [&](const fs::directory_entry& e) {
    std::error_code entry_ec;
    const bool regular = e.is_regular_file(entry_ec);
    if (entry_ec) {
      // A link that loops or points nowhere: said by name, and the rest of the folder goes on.
      if (!quiet)
        logWarn(e.path().string(), ": skipped (", entry_ec.value() == ELOOP ? "a symbolic link that loops" : entry_ec.message(), ")");
      return;
    }
    if (regular && isImageExtension(e.path())) files.push_back(e.path());
    else if (regular && !quiet) logDebug("import: not an image, ignored: ", e.path().string());
  };
  if (!recurse) {
    for (auto it = fs::directory_iterator(dir, list_ec); !list_ec && it != fs::directory_iterator(); it.increment(list_ec)) visit(*it);
  } else {
    auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, list_ec);
    for (; !list_ec && it != fs::recursive_directory_iterator(); it.increment(list_ec)) {
      std::error_code d_ec;
      if (it->is_directory(d_ec) && !it->is_symlink(d_ec)) {
        const bool hidden = it->path().filename().string().rfind('.', 0) == 0;
        if (hidden || fs::weakly_canonical(it->path(), d_ec) == project_dir) it.disable_recursion_pending();
        continue;
      }
      visit(*it);
    }
  }
  if (list_ec) {
    if (quiet) return {};
    throw Error(dir.string(), "cannot list folder (" + list_ec.message() + ")");
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The stage's parameters (pipeline/param_binding.h).
struct ImportParams {
  std::string camera_mode = "per-model";
  double default_focal_factor = 1.2;  // times the long image side, for photos without an EXIF focal length
  // The lens of photos without an EXIF focal length, when the user knows it (0: not given): in pixels
  // of the photo's long side, or as the focal length that gives the same view on a 36 mm wide frame.
  double focal_px = 0;
  double focal_35mm = 0;
  std::string masks;  // a folder of per-photo masks (io/photo_masks.h); empty: none
};

const BoundSchema<ImportParams>& bound() {
  static const BoundSchema<ImportParams> s = [] {
    using P = ImportParams;
    BoundSchema<P> b("import", "Import photos");
    b.addTextChoice(&P::camera_mode, "camera_mode", "Which photos share a camera",
                    "per-model: one camera per EXIF model and image size; single: all images share one camera; "
                    "per-image: every photo its own focal length and distortion (zoom lenses, mixed phones); "
                    "per-folder: one camera per subfolder of the photo folder (one folder per camera or zoom setting), "
                    "photos in subfolders included",
                    {{"per-model", "One per camera model"},
                     {"single", "All photos one camera"},
                     {"per-image", "One per photo (zoom lens)"},
                     {"per-folder", "One per subfolder"}});
    b.add(&P::default_focal_factor, "default_focal_factor", "Focal length guess without EXIF",
          "focal length guess, as a multiple of the long image side, for images without EXIF focal length")
        .more().range(0.3, 5.0).units("x max(w,h)");
    b.add(&P::focal_px, "focal_px", "Focal length without EXIF (pixels)",
          "the focal length of photos without EXIF, in pixels along the long side, when you know it (a machine-vision "
          "lens, a calibrated camera); taken as known, not guessed. 0: not known")
        .more().range(0.0, 1e6).units("px").addedLater();
    b.add(&P::focal_35mm, "focal_35mm", "Focal length without EXIF (35 mm equivalent)",
          "the same as a 35 mm equivalent focal length (50 for a normal lens, 200 for a telephoto): the lens that "
          "would see as much on a 36 mm wide frame. 0: not known")
        .more().range(0.0, 5000.0).units("mm").addedLater();
    b.add(&P::masks, "masks", "Folder of photo masks",
          "a folder with a black-and-white PNG per photo (photo.jpg.png or photo.png, the photo's size): white where the "
          "photo shows what to reconstruct, black where it does not (a turntable, a hand, the background); empty: none")
        .more().addedLater();
    b.then([](P& o) {
      if (o.focal_px > 0 && o.focal_35mm > 0)
        throw Error("import", "give the focal length of photos without EXIF once: focal_px or focal_35mm, not both");
    });
    return b;
  }();
  return s;
}

// Cameras: one per (EXIF make+model, size), a single shared one, or one per photo. Names each
// usable image's camera model; the groups are lists of indices into images.
std::map<std::string, std::vector<size_t>> groupIntoCameras(std::vector<ProjectImage>& images, const std::vector<ImageMetadata>& meta,
                                                            const std::string& camera_mode, const fs::path& dir) {
  const bool single = camera_mode == "single", per_image = camera_mode == "per-image", per_folder = camera_mode == "per-folder";
  std::map<std::string, std::vector<size_t>> groups;
  for (size_t i = 0; i < images.size(); ++i) {
    if (!images[i].usable()) continue;
    const ImageMetadata& md = meta[i];
    images[i].camera_model_name = (md.make + " " + md.model);
    if (images[i].camera_model_name == " ") images[i].camera_model_name = "unknown";
    const std::string size = std::to_string(md.width) + "x" + std::to_string(md.height);
    std::string key = single       ? "single"
                      : per_image  ? images[i].name
                      : per_folder ? fs::path(images[i].name).parent_path().generic_string() + "|" + size
                                   : images[i].camera_model_name + "|" + size;
    groups[key].push_back(i);
  }
  if (single) {
    const auto& g = groups["single"];
    for (size_t i : g)
      if (meta[i].width != meta[g[0]].width || meta[i].height != meta[g[0]].height)
        throw Error(dir.string(), "camera_mode=single needs all images the same size; " + images[i].name + " differs");
  }
  return groups;
}

// The user's masks (import.masks), one per photo where the folder has one; a mask that cannot be
// used (unreadable, not the photo's size) is named and left out, its photo used whole, as is a photo
// without one. Returns what was found, for the summary (null without a folder).
nlohmann::json attachMasks(std::vector<ProjectImage>& images, const std::string& folder) {
  if (folder.empty()) return nullptr;
  const fs::path dir = fs::absolute(folder);
  if (!fs::is_directory(dir)) throw Error(folder, "the folder of masks (import.masks) does not exist");
  size_t found = 0;
  nlohmann::json without = nlohmann::json::array(), refused = nlohmann::json::array();
  for (ProjectImage& im : images) {
    if (!im.usable()) continue;
    const fs::path file = findPhotoMask(dir, im.name);
    if (file.empty()) {
      without.push_back(im.name);
      continue;
    }
    try {
      std::string warning;
      readPhotoMask(file, im.width, im.height, &warning);
      if (!warning.empty()) logWarn("import: mask ", warning);
      im.mask = file.string();
      ++found;
    } catch (const Error& e) {
      logWarn("import: mask not used, its photo is used whole: ", e.what());
      refused.push_back(e.what());
    }
  }
  if (found == 0)
    throw Error(dir.string(), "holds no mask that fits a photo (each named like photo.jpg.png or photo.png, the photo's size)");
  if (!without.empty())
    logWarn("import: ", without.size(), " photo(s) have no mask in ", dir.string(), " and are used whole (the first: ",
            without[0].get<std::string>(), ")");
  logInfo("import: ", found, " photo mask(s) from ", dir.string());
  return {{"folder", dir.string()}, {"found", found}, {"photos_without", without}, {"refused", refused}};
}

class ImportStage : public Stage {
 public:
  bool writesDatabase() const override { return true; }
  const StageSchema& schema() const override { return bound().schema(); }

  std::string externalFingerprint(const Project& project, const nlohmann::json& params) const override {
    // The photo listing with sizes and modification times: new or changed photos re-run import.
    std::string listing = project.imageDir().string();
    std::vector<std::string> rows;
    // (Fingerprints may be asked of partial parameters: a missing camera_mode lists one folder.)
    for (const fs::path& f : listPhotos(project, params.value("camera_mode", std::string()), /*quiet=*/true)) {
      rows.push_back(f.lexically_relative(project.imageDir()).generic_string() + ":" + fileStamp(f));
    }
    // The masks' folder listing, with sizes and times: a mask added or redrawn re-runs import.
    const std::string masks = params.value("masks", std::string());
    std::error_code ec;
    if (!masks.empty() && fs::is_directory(masks, ec))
      for (const auto& e : fs::directory_iterator(masks, ec))
        if (e.is_regular_file(ec)) rows.push_back("mask:" + e.path().filename().string() + ":" + fileStamp(e.path()));
    std::sort(rows.begin(), rows.end());
    for (const auto& r : rows) listing += "|" + r;
    return hexHash(fnv1a(listing));
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    const fs::path dir = project.imageDir();
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      if (ec && ec.value() == ELOOP) throw Error(dir.string(), "image folder is a symbolic link that loops back on itself");
      throw Error(dir.string(), "image folder does not exist");
    }
    const ImportParams options = bound().read(params);
    std::vector<fs::path> files = listPhotos(project, options.camera_mode, /*quiet=*/false);
    if (files.empty()) throw Error(dir.string(), "contains no JPEG, PNG or TIFF images");

    std::vector<ProjectImage> images(files.size());
    std::vector<ImageMetadata> meta(files.size());
    std::mutex m;
    int done = 0;
    ThreadPool::global().parallelFor(files.size(), [&](size_t i) {
      progress.check();
      ProjectImage& im = images[i];
      im.name = files[i].lexically_relative(dir).generic_string();  // "a/b.jpg" for a photo in subfolder a
      try {
        cv::Mat decoded;
        meta[i] = readImageMetadata(files[i], photo_handoff::enabled() ? &decoded : nullptr);
        photo_handoff::put(files[i], decoded);  // for the features stage of this run (batch runs only)
        im.width = meta[i].width;
        im.height = meta[i].height;
      } catch (const Error& e) {
        im.problem = e.what();
      }
      std::lock_guard<std::mutex> lock(m);
      progress.report(static_cast<double>(++done) / files.size(), "checked " + im.name);
    });
    int usable = 0;
    for (const auto& im : images) {
      if (!im.usable()) logWarn("skipping ", im.problem);
      else ++usable;
    }
    if (usable < 2)
      throw Error(dir.string(), "has " + std::to_string(usable) + " usable image(s); at least 2 are needed");

    const nlohmann::json masks = attachMasks(images, options.masks);
    const std::string& camera_mode = options.camera_mode;
    const bool per_image = camera_mode == "per-image";
    const double factor = options.default_focal_factor;
    const auto groups = groupIntoCameras(images, meta, camera_mode, dir);

    const fs::path db_path = project.databasePath();
    ensureWritableDir(project.dir());
    const fs::path tmp = tempPathFor(db_path);
    int warned_focal = 0;
    try {
      Database db(tmp, Database::Mode::Scratch);  // renamed into place when whole
      db.begin();
      for (const auto& [key, members] : groups) {
        // The group's focal prior: the median of its images' EXIF priors.
        std::vector<double> f;
        bool from_exif = true;
        std::string source;
        for (size_t i : members) {
          FocalPrior p = focalPrior(meta[i]);
          const double long_side = std::max(meta[i].width, meta[i].height);
          if (!p.from_exif && (options.focal_px > 0 || options.focal_35mm > 0)) {
            p.focal_px = options.focal_px > 0 ? options.focal_px : options.focal_35mm / 36.0 * long_side;
            p.from_exif = true;  // a prior the user gave, as good as EXIF's
            p.source = options.focal_px > 0 ? "given in pixels" : "given as 35 mm equivalent";
          }
          if (!p.from_exif) p.focal_px = factor * long_side;
          f.push_back(p.focal_px);
          from_exif = from_exif && p.from_exif;
          source = p.source;
          images[i].focal_px = p.focal_px;
          images[i].focal_source = p.from_exif ? p.source : "guess " + std::to_string(factor) + "*max(w,h)";
        }
        std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
        const size_t first = members.front();
        Camera cam = Camera::makeRadial(meta[first].width, meta[first].height, f[f.size() / 2]);
        cam.has_prior_focal = from_exif;
        if (!from_exif) ++warned_focal;
        if (!from_exif && !per_image)  // per-image: said once below, not once per photo
          logWarn("no EXIF focal length for ", members.size(), " image(s) of camera '", images[first].camera_model_name,
                  "': guessing ", cam.focalX(), " px; structure from motion will estimate it");
        const int cam_id = db.addCamera(cam);
        for (size_t i : members) images[i].camera_id = cam_id;
      }
      if (per_image && warned_focal > 0)
        logWarn("no EXIF focal length for ", warned_focal, " photo(s), each its own camera: guessing ", factor,
                " x the long side; structure from motion will estimate each");
      for (auto& im : images)
        if (im.usable()) im.image_id = db.addImage(im.name, im.camera_id);
      db.setStageStamp("import", project.stage("import").stamp);
      db.commit();
    } catch (...) {
      std::error_code rm;
      fs::remove(tmp, rm);
      throw;
    }
    replaceDatabaseFile(tmp, db_path);
    project.images = images;
    nlohmann::json summary{{"images", images.size()}, {"usable", usable}, {"cameras", groups.size()},
                           {"cameras_without_focal", warned_focal}};
    if (!masks.is_null()) summary["masks"] = masks;
    for (const auto& im : images)
      if (!im.usable()) summary["skipped"].push_back(im.problem);
    logInfo("import: ", usable, " of ", images.size(), " images usable, ", groups.size(), " camera(s)");
    return summary;
  }
};

}  // namespace

std::unique_ptr<Stage> makeImportStage() { return std::make_unique<ImportStage>(); }

}  // namespace parallax
