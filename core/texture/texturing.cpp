#include "texture/texturing.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "base/error.h"
#include "base/log.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "texture/rasterizer.h"

namespace parallax {

nlohmann::json TextureReport::toJson() const {
  return {{"faces", faces},          {"unseen_faces", unseen_faces}, {"charts", charts},
          {"pages", pages},          {"page_width", page_width},     {"page_height", page_height},
          {"views", views},          {"atlas_fill", atlas_fill},     {"seam_edges_share", seam_edges_share}};
}

namespace {

struct Candidate {
  int view;
  float quality;
};

struct Rect {
  int chart = -1;  // -1: the block of unseen faces
  int x = 0, y = 0, w = 0, h = 0;  // source rectangle (image pixels) or block size
  int page = 0, px = 0, py = 0;    // placement
};

// Shelf packing, tallest first. Returns the page count; sets each rect's page and position.
int packRects(std::vector<Rect>& rects, int side) {
  std::vector<int> order(rects.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return rects[a].h > rects[b].h || (rects[a].h == rects[b].h && a < b); });
  int page = 0, x = 0, y = 0, shelf = 0;
  for (int i : order) {
    Rect& r = rects[i];
    if (x + r.w > side) x = 0, y += shelf, shelf = 0;
    if (y + r.h > side) ++page, x = 0, y = 0, shelf = 0;
    r.page = page, r.px = x, r.py = y;
    x += r.w;
    shelf = std::max(shelf, r.h);
  }
  return rects.empty() ? 0 : page + 1;
}

}  // namespace

FacesSeen facesSeenBy(const TriangleMesh& m, const DenseView& view, double min_cos, const cv::Mat* mask) {
  if (mask && (mask->cols != view.width || mask->rows != view.height || mask->type() != CV_8U))
    throw Error("view " + view.name, "its mask is not the view's size");
  FacesSeen seen;
  const int F = static_cast<int>(m.faces.size());
  const FaceBuffer fb = rasterizeFaces(m, view);
  const Eigen::Vector3d C = view.center();
  for (int f = 0; f < F; ++f) {
    const auto& t = m.faces[f];
    Eigen::Vector2d p[3];
    double z[3];
    bool in = true;
    for (int k = 0; k < 3 && in; ++k)
      in = view.project(m.vertices[t[k]].cast<double>(), &p[k], &z[k]) && p[k].x() >= 0 && p[k].y() >= 0 &&
           p[k].x() <= view.width - 1 && p[k].y() <= view.height - 1;
    if (!in) continue;
    const Eigen::Vector3d centroid = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]).cast<double>() / 3.0;
    const Eigen::Vector3d n = m.faceNormal(f).cast<double>();
    const double cosine = n.dot((C - centroid).normalized());
    if (cosine < min_cos) continue;
    Eigen::Vector2d pc;
    double zc;
    view.project(centroid, &pc, &zc);
    const int x = std::clamp(int(std::lround(pc.x())), 0, view.width - 1), y = std::clamp(int(std::lround(pc.y())), 0, view.height - 1);
    const size_t i = size_t(y) * view.width + x;
    if (fb.face[i] != f && !(fb.depth[i] >= zc * 0.99)) continue;
    if (mask && !mask->at<uint8_t>(y, x)) continue;
    const double area = 0.5 * std::abs((p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x());
    seen.emplace_back(f, float(area));
  }
  return seen;
}

std::vector<cv::Mat> textureMesh(TriangleMesh& m, const std::vector<TextureInput>& views, const TextureOptions& o,
                                 const Progress& progress, TextureReport& report, const std::vector<FacesSeen>* seen) {
  const int V = static_cast<int>(views.size());
  // Which photos see each face, and how well (given, or computed here photo by photo).
  std::vector<FacesSeen> seen_here;
  if (!seen) {
    progress.report(0.0, "visibility in " + std::to_string(V) + " photos");
    seen_here.resize(V);
    std::atomic<int> done{0};
    ThreadPool::global().parallelFor(size_t(V), [&](size_t vi) {
      progress.check();
      seen_here[vi] = facesSeenBy(m, views[vi].view, o.min_cos);
      const int d = ++done;
      progress.report(0.3 * d / V, "visibility: " + std::to_string(d) + " of " + std::to_string(V) + " photos");
    });
    seen = &seen_here;
  }
  std::vector<DenseView> cameras;
  std::unordered_map<std::string, cv::Mat> by_name;
  for (const auto& v : views) cameras.push_back(v.view), by_name[v.view.name] = v.image;
  const PhotoSource photos = [&by_name](const std::string& name) {
    const auto it = by_name.find(name);
    return it == by_name.end() ? cv::Mat() : it->second;
  };
  const std::vector<TexturePage> layout = layoutTexture(m, cameras, *seen, o, photos, progress.sub(0.3, 0.6), report);
  std::vector<cv::Mat> pages;
  for (size_t p = 0; p < layout.size(); ++p) {
    progress.report(0.6 + 0.4 * double(p) / double(layout.size()), "drawing atlas page " + std::to_string(p + 1) + " of " + std::to_string(layout.size()));
    pages.push_back(drawTexturePage(layout[p], photos, progress));
  }
  progress.report(1.0, std::to_string(report.charts) + " charts on " + std::to_string(pages.size()) + " page(s)");
  return pages;
}

namespace {

// The layout's steps, in the order layoutTexture takes them; each reads what the ones before it made.
class TextureLayout {
 public:
  TextureLayout(TriangleMesh& m, const std::vector<DenseView>& views, const std::vector<FacesSeen>& seen, const TextureOptions& o,
                const PhotoSource& photos, const Progress& progress, TextureReport& report)
      : m(m), views(views), seen(seen), o(o), photos(photos), progress(progress), report(report),
        F(static_cast<int>(m.faces.size())), V(static_cast<int>(views.size())), NV(static_cast<int>(m.vertices.size())) {}

  std::vector<TexturePage> run() {
    if (F == 0) throw Error("texture", "the mesh has no faces");
    if (V == 0) throw Error("texture", "no registered photos to take colours from");
    report = TextureReport();
    report.faces = F, report.views = V;
    if (seen.size() != size_t(V)) throw Error("texture", "the visibility given does not cover every photo");
    progress.check();
    gatherCandidates();
    linkFaceNeighbours();
    choosePhotoPerFace();
    groupCharts();
    measureChartRectangles();
    blockUnseenFaces();
    packPages();
    progress.report(0.1, "levelling colours along seams");
    numberChartCorners();
    readColoursAtChartCorners();
    if (o.level_seams) levelSeams();
    progress.check();
    describePages();
    colourVertices();
    placeUnseenFaces();
    m.colors.resize(m.vertices.size());
    for (size_t v = 0; v < m.vertices.size(); ++v)
      m.colors[v] = {cv::saturate_cast<uint8_t>(vertex_colour[v][2]), cv::saturate_cast<uint8_t>(vertex_colour[v][1]),
                     cv::saturate_cast<uint8_t>(vertex_colour[v][0])};
    m.pages.clear();
    for (int p = 0; p < page_count; ++p) m.pages.push_back("texture_" + std::to_string(p) + ".png");
    progress.report(1.0, std::to_string(charts) + " charts laid out on " + std::to_string(page_count) + " page(s)");
    return std::move(pages);
  }

 private:
  TriangleMesh& m;
  const std::vector<DenseView>& views;
  const std::vector<FacesSeen>& seen;
  const TextureOptions& o;
  const PhotoSource& photos;
  const Progress& progress;
  TextureReport& report;
  const int F, V, NV;
  static constexpr int cell = 4;  // px: an unseen face's square in its block

  size_t blocks = 1;                   // blocks of faces worked on in parallel
  std::vector<int> cstart;             // face f's candidates: cand[cstart[f] .. cstart[f+1])
  std::vector<Candidate> cand;
  std::vector<int> vf_start, vf;       // vertex v's faces: vf[vf_start[v] .. vf_start[v+1]), in face order
  std::vector<int> adj;                // the face across each face's edge k (3f+k), -1 at a border
  std::vector<int> label;              // the photo each face takes its colours from, -1 where none sees it
  std::vector<int> chart;              // each face's chart
  int charts = 0;
  std::vector<int> chart_view;         // each chart's photo
  std::vector<Eigen::Vector2f> corner_px;  // each face corner (3f+k) in its face's photo
  std::vector<Rect> rects;             // the charts' source rectangles, then the unseen faces' blocks
  std::vector<int> unseen;             // faces no photo sees
  int block_cols = 0;
  int side = 0, page_count = 0;
  // (chart, vertex) pairs, numbered by chart then vertex: a chart's pairs are one run of the list.
  std::vector<int> chart_first_pair, corner_pair, pair_vertex, pair_chart;
  size_t P = 0;
  std::vector<cv::Vec3f> pair_colour, offset;
  std::vector<TexturePage> pages;
  std::vector<cv::Vec3f> vertex_colour;

  int blockFace(size_t b) const { return int(size_t(F) * b / blocks); }

  // Candidates per face, in view order. Each view's list is in face order (as facesSeenBy makes
  // it), so blocks of faces are counted and filled in parallel, the same as one pass would.
  void gatherCandidates() {
    cstart.assign(F + 1, 0);
    bool in_face_order = true;
    for (int v = 0; v < V; ++v)
      for (size_t i = 0; i < seen[v].size(); ++i) {
        const int f = seen[v][i].first;
        if (f < 0 || f >= F) throw Error("texture", "the visibility given names a face the mesh does not have");
        in_face_order = in_face_order && (i == 0 || f > seen[v][i - 1].first);
      }
    blocks = in_face_order ? std::min<size_t>(64, size_t(F) / 8192 + 1) : 1;
    std::vector<std::vector<size_t>> block_at(V, std::vector<size_t>(blocks + 1));
    for (int v = 0; v < V; ++v) {
      const FacesSeen& list = seen[v];
      for (size_t b = 0; b <= blocks; ++b)
        block_at[v][b] = b == blocks ? list.size()
                         : b == 0    ? 0
                                     : size_t(std::lower_bound(list.begin(), list.end(), blockFace(b),
                                                               [](const std::pair<int, float>& a, int f) { return a.first < f; }) -
                                              list.begin());
    }
    ThreadPool::global().parallelFor(blocks, [&](size_t b) {
      for (int v = 0; v < V; ++v)
        for (size_t i = block_at[v][b]; i < block_at[v][b + 1]; ++i) ++cstart[seen[v][i].first + 1];
    });
    std::partial_sum(cstart.begin(), cstart.end(), cstart.begin());
    cand.resize(cstart.back());
    std::vector<int> fill(cstart.begin(), cstart.end() - 1);
    ThreadPool::global().parallelFor(blocks, [&](size_t b) {
      for (int v = 0; v < V; ++v)
        for (size_t i = block_at[v][b]; i < block_at[v][b + 1]; ++i) {
          const auto& e = seen[v][i];
          cand[fill[e.first]++] = {v, e.second};
        }
    });
  }

  // Face adjacency through edges, from each vertex's faces. Where more than two faces share an
  // edge, each corner on it (in corner order) links to the next one's face, the last to the one
  // before it.
  void linkFaceNeighbours() {
    vf_start.assign(NV + 1, 0);
    vf.resize(size_t(F) * 3);
    for (int f = 0; f < F; ++f)
      for (int k = 0; k < 3; ++k) ++vf_start[m.faces[f][k] + 1];
    std::partial_sum(vf_start.begin(), vf_start.end(), vf_start.begin());
    {
      std::vector<int> fill(vf_start.begin(), vf_start.end() - 1);
      for (int f = 0; f < F; ++f)
        for (int k = 0; k < 3; ++k) vf[fill[m.faces[f][k]]++] = f;  // each vertex's faces in face order
    }
    adj.assign(size_t(F) * 3, -1);
    ThreadPool::global().parallelFor(blocks, [&](size_t blk) {
      std::vector<int> on_edge;
      for (int f = blockFace(blk); f < blockFace(blk + 1); ++f)
        for (int k = 0; k < 3; ++k) {
          const int a = m.faces[f][k], b = m.faces[f][(k + 1) % 3];
          const int lo = std::min(a, b), hi = std::max(a, b);
          on_edge.clear();
          for (int i = vf_start[lo]; i < vf_start[lo + 1]; ++i) {
            const int g = vf[i];
            if (i > vf_start[lo] && vf[i - 1] == g) continue;  // a face that holds the vertex twice
            for (int kk = 0; kk < 3; ++kk) {
              const int c = m.faces[g][kk], d = m.faces[g][(kk + 1) % 3];
              if (std::min(c, d) == lo && std::max(c, d) == hi) on_edge.push_back(3 * g + kk);
            }
          }
          const size_t j = size_t(std::find(on_edge.begin(), on_edge.end(), 3 * f + k) - on_edge.begin());
          if (on_edge.size() > 1) adj[3 * f + k] = (j + 1 < on_edge.size() ? on_edge[j + 1] : on_edge[j - 1]) / 3;
        }
    });
  }

  // The best photo per face, then rounds of iterated conditional modes trading quality for seams.
  void choosePhotoPerFace() {
    progress.report(0.0, "choosing a photo per face");
    label.assign(F, -1);
    std::vector<float> best_q(F, 0);
    for (int f = 0; f < F; ++f)
      for (int c = cstart[f]; c < cstart[f + 1]; ++c)
        if (cand[c].quality > best_q[f]) best_q[f] = cand[c].quality, label[f] = cand[c].view;
    for (int round = 0; round < o.smoothing_rounds && o.smoothness > 0; ++round) {
      progress.check();
      size_t changed = 0;
      for (int f = 0; f < F; ++f) {
        if (cstart[f + 1] - cstart[f] < 2) continue;
        double best = 1e300;
        int best_label = label[f];
        for (int c = cstart[f]; c < cstart[f + 1]; ++c) {
          double e = 1.0 - cand[c].quality / best_q[f];
          for (int k = 0; k < 3; ++k) {
            const int g = adj[3 * f + k];
            if (g >= 0 && label[g] >= 0 && label[g] != cand[c].view) e += o.smoothness;
          }
          if (e < best) best = e, best_label = cand[c].view;
        }
        if (best_label != label[f]) label[f] = best_label, ++changed;
      }
      if (changed == 0) break;
    }
    cand.clear();
  }

  // Charts: faces that share an edge and a photo; and the share of edges that are seams.
  void groupCharts() {
    chart.assign(F, -1);
    std::vector<int> stack;
    for (int f = 0; f < F; ++f) {
      if (label[f] < 0 || chart[f] >= 0) continue;
      chart[f] = charts;
      stack.assign(1, f);
      while (!stack.empty()) {
        const int g = stack.back();
        stack.pop_back();
        for (int k = 0; k < 3; ++k) {
          const int h = adj[3 * g + k];
          if (h >= 0 && chart[h] < 0 && label[h] == label[f]) chart[h] = charts, stack.push_back(h);
        }
      }
      ++charts;
    }
    report.charts = charts;
    size_t seam_edges = 0, edges = 0;
    for (int f = 0; f < F; ++f)
      for (int k = 0; k < 3; ++k) {
        const int g = adj[3 * f + k];
        if (g > f) ++edges, seam_edges += label[g] != label[f];
      }
    report.seam_edges_share = edges ? double(seam_edges) / double(edges) : 0;
  }

  // Corner pixels in each face's photo, and each chart's source rectangle.
  void measureChartRectangles() {
    corner_px.assign(size_t(F) * 3, Eigen::Vector2f::Zero());
    rects.resize(charts);
    std::vector<Eigen::Vector4f> box(charts, Eigen::Vector4f(1e30f, 1e30f, -1e30f, -1e30f));
    for (int f = 0; f < F; ++f) {
      if (label[f] < 0) continue;
      const DenseView& view = views[label[f]];
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector2d p;
        double z;
        view.project(m.vertices[m.faces[f][k]].cast<double>(), &p, &z);
        corner_px[3 * f + k] = p.cast<float>();
        Eigen::Vector4f& b = box[chart[f]];
        b[0] = std::min(b[0], float(p.x())), b[1] = std::min(b[1], float(p.y()));
        b[2] = std::max(b[2], float(p.x())), b[3] = std::max(b[3], float(p.y()));
      }
    }
    chart_view.assign(charts, -1);
    for (int f = 0; f < F; ++f)
      if (label[f] >= 0) chart_view[chart[f]] = label[f];
    for (int c = 0; c < charts; ++c) {
      const DenseView& view = views[chart_view[c]];
      Rect& r = rects[c];
      r.chart = c;
      r.x = std::max(0, int(std::floor(box[c][0])) - o.padding);
      r.y = std::max(0, int(std::floor(box[c][1])) - o.padding);
      r.w = std::min(view.width, int(std::ceil(box[c][2])) + o.padding + 1) - r.x;
      r.h = std::min(view.height, int(std::ceil(box[c][3])) + o.padding + 1) - r.y;
    }
  }

  int facesPerBlock() const { return block_cols * std::max(1, o.page_size / cell); }

  // Unseen faces: blocks of 4x4 cells, one per face, coloured from the vertices.
  void blockUnseenFaces() {
    for (int f = 0; f < F; ++f)
      if (label[f] < 0) unseen.push_back(f);
    report.unseen_faces = unseen.size();
    if (unseen.empty()) return;
    block_cols = std::max(1, std::min(o.page_size / cell, int(std::ceil(std::sqrt(double(unseen.size()))))));
    const int per_block = facesPerBlock();
    for (size_t start = 0; start < unseen.size(); start += per_block) {
      Rect r;
      r.chart = -1 - int(start / per_block);
      const int n = int(std::min(unseen.size() - start, size_t(per_block)));
      r.w = block_cols * cell;
      r.h = ((n + block_cols - 1) / block_cols) * cell;
      rects.push_back(r);
    }
  }

  // Pages: as small a square as holds everything (at most page_size, at least the largest chart).
  void packPages() {
    double total = 0;
    int largest = 0;
    for (const auto& r : rects) total += double(r.w) * r.h, largest = std::max({largest, r.w, r.h});
    side = 256;
    while (side < o.page_size && double(side) * side < 1.3 * total) side *= 2;
    side = std::max(std::min(side, o.page_size), largest);
    page_count = packRects(rects, side);
    report.pages = page_count;
    report.page_width = report.page_height = side;
    report.atlas_fill = total / (double(side) * side * page_count);
  }

  // The (chart, vertex) pairs from each vertex's faces: each vertex's charts (sorted, once), then
  // the pairs' numbers, and the pair at each face corner.
  void numberChartCorners() {
    std::vector<int> vc_start(NV + 1, 0), vc;
    vc.reserve(size_t(F) * 3);
    chart_first_pair.assign(charts + 1, 0);
    for (int v = 0; v < NV; ++v) {
      const size_t from = vc.size();
      for (int i = vf_start[v]; i < vf_start[v + 1]; ++i)
        if (label[vf[i]] >= 0) vc.push_back(chart[vf[i]]);
      std::sort(vc.begin() + long(from), vc.end());
      vc.erase(std::unique(vc.begin() + long(from), vc.end()), vc.end());
      vc_start[v + 1] = int(vc.size());
      for (size_t i = from; i < vc.size(); ++i) ++chart_first_pair[vc[i] + 1];
    }
    std::partial_sum(chart_first_pair.begin(), chart_first_pair.end(), chart_first_pair.begin());
    corner_pair.assign(size_t(F) * 3, -1);
    pair_vertex.resize(chart_first_pair.back());
    pair_chart.resize(chart_first_pair.back());
    std::vector<int> next(chart_first_pair.begin(), chart_first_pair.end() - 1);
    std::vector<int> ids(vc.size());  // the pair of (vc[i], its vertex)
    for (int v = 0; v < NV; ++v) {
      for (int i = vc_start[v]; i < vc_start[v + 1]; ++i) {
        ids[i] = next[vc[i]]++;
        pair_vertex[ids[i]] = v, pair_chart[ids[i]] = vc[i];
      }
      for (int i = vf_start[v]; i < vf_start[v + 1]; ++i) {
        const int g = vf[i];
        if (label[g] < 0) continue;
        const int id = ids[size_t(std::lower_bound(vc.begin() + vc_start[v], vc.begin() + vc_start[v + 1], chart[g]) - vc.begin())];
        for (int k = 0; k < 3; ++k)
          if (m.faces[g][k] == v) corner_pair[3 * g + k] = id;
      }
    }
    P = pair_vertex.size();
  }

  // Each photo some chart uses is read once (by one worker) for the colours at its charts' corners.
  void readColoursAtChartCorners() {
    pair_colour.resize(P);
    offset.assign(P, cv::Vec3f(0, 0, 0));
    std::vector<std::vector<size_t>> pairs_of_view(V);
    for (size_t p = 0; p < P; ++p) pairs_of_view[chart_view[pair_chart[p]]].push_back(p);
    std::atomic<int> read{0};
    const int used = int(std::count_if(pairs_of_view.begin(), pairs_of_view.end(), [](const auto& v) { return !v.empty(); }));
    ThreadPool::global().parallelFor(size_t(V), [&](size_t v) {
      if (pairs_of_view[v].empty()) return;
      progress.check();
      const DenseView& view = views[v];
      const cv::Mat image = photos(view.name);
      if (image.empty() || image.type() != CV_8UC3) throw Error(view.name, "cannot read this photo for the texture");
      if (image.cols != view.width || image.rows != view.height)
        throw Error(view.name, "its size (" + std::to_string(image.cols) + "x" + std::to_string(image.rows) + ") is not its camera's (" +
                                   std::to_string(view.width) + "x" + std::to_string(view.height) + ")");
      for (size_t p : pairs_of_view[v]) {
        Eigen::Vector2d px;
        double z;
        view.project(m.vertices[pair_vertex[p]].cast<double>(), &px, &z);
        pair_colour[p] = sampleBilinear(image, px.x(), px.y());
      }
      const int d = ++read;
      progress.report(0.1 + 0.8 * d / std::max(1, used), "colours at seams: " + std::to_string(d) + " of " + std::to_string(used) + " photos");
    });
  }

  // Seam levelling: a colour offset per (vertex, chart), set at seam vertices to meet the mean of
  // the photos there, and faded into the chart by rounds of neighbour averaging.
  void levelSeams() {
    std::vector<bool> fixed(P, false);
    // Pairs are sorted by chart, so a vertex's pairs are gathered through a per-vertex list.
    std::vector<int> vstart(m.vertices.size() + 1, 0);
    for (size_t p = 0; p < P; ++p) ++vstart[pair_vertex[p] + 1];
    std::partial_sum(vstart.begin(), vstart.end(), vstart.begin());
    std::vector<int> vpairs(P), vfill(vstart.begin(), vstart.end() - 1);
    for (size_t p = 0; p < P; ++p) vpairs[vfill[pair_vertex[p]]++] = int(p);
    for (size_t v = 0; v < m.vertices.size(); ++v) {
      const int n = vstart[v + 1] - vstart[v];
      if (n < 2) continue;
      bool mixed = false;
      cv::Vec3f mean(0, 0, 0);
      for (int i = vstart[v]; i < vstart[v + 1]; ++i) {
        mean += pair_colour[vpairs[i]];
        mixed = mixed || chart_view[pair_chart[vpairs[i]]] != chart_view[pair_chart[vpairs[vstart[v]]]];
      }
      if (!mixed) continue;
      mean /= float(n);
      for (int i = vstart[v]; i < vstart[v + 1]; ++i) offset[vpairs[i]] = mean - pair_colour[vpairs[i]], fixed[vpairs[i]] = true;
    }
    fadeOffsets(fixed);
  }

  // Each pair's neighbours along the faces' edges (with repeats, in the order the edges come),
  // then rounds in which every free pair takes its neighbours' mean, in parallel.
  void fadeOffsets(const std::vector<bool>& fixed) {
    std::vector<int> nb_start(P + 1, 0);
    for (int f = 0; f < F; ++f)
      if (label[f] >= 0)
        for (int k = 0; k < 3; ++k) ++nb_start[corner_pair[3 * f + k] + 1], ++nb_start[corner_pair[3 * f + (k + 1) % 3] + 1];
    std::partial_sum(nb_start.begin(), nb_start.end(), nb_start.begin());
    std::vector<int> nb(nb_start.back());
    {
      std::vector<int> fill(nb_start.begin(), nb_start.end() - 1);
      for (int f = 0; f < F; ++f)
        if (label[f] >= 0)
          for (int k = 0; k < 3; ++k) {
            const int a = corner_pair[3 * f + k], b = corner_pair[3 * f + (k + 1) % 3];
            nb[fill[a]++] = b;
            nb[fill[b]++] = a;
          }
    }
    std::vector<cv::Vec3f> next(offset);
    const size_t pair_blocks = std::min<size_t>(64, P / 8192 + 1);
    for (int round = 0; round < o.level_rounds; ++round) {
      ThreadPool::global().parallelFor(pair_blocks, [&](size_t b) {
        for (size_t p = P * b / pair_blocks; p < P * (b + 1) / pair_blocks; ++p) {
          if (fixed[p] || nb_start[p + 1] == nb_start[p]) continue;
          cv::Vec3f sum(0, 0, 0);
          for (int i = nb_start[p]; i < nb_start[p + 1]; ++i) sum += offset[nb[i]];
          next[p] = sum / float(nb_start[p + 1] - nb_start[p]);
        }
      });
      offset.swap(next);  // fixed and isolated pairs are never written: the same in both
    }
  }

  Eigen::Vector2f toUv(float ax, float ay) const { return Eigen::Vector2f((ax + 0.5f) / side, 1.f - (ay + 0.5f) / side); }

  // What each page holds: its charts (photo, rectangles, corners and their offsets), and the uvs.
  void describePages() {
    pages.resize(page_count);
    std::vector<std::vector<int>> page_photo(page_count, std::vector<int>(V, -1));
    for (auto& page : pages) page.side = side, page.cell = cell, page.padding = o.padding, page.level_seams = o.level_seams;
    std::vector<std::vector<int>> chart_faces(charts);
    for (int f = 0; f < F; ++f)
      if (label[f] >= 0) chart_faces[chart[f]].push_back(f);
    m.uvs.assign(size_t(F) * 3, Eigen::Vector2f::Zero());
    m.face_page.assign(F, 0);
    // A chart's (chart, vertex) pairs are one run of the pair list (numbered by chart): its points.
    std::vector<Eigen::Vector2f> pair_px(P, Eigen::Vector2f::Zero());
    for (size_t i = 0; i < corner_pair.size(); ++i)
      if (corner_pair[i] >= 0) pair_px[corner_pair[i]] = corner_px[i];
    for (const Rect& r : rects) {
      if (r.chart < 0) continue;
      TexturePage& page = pages[r.page];
      const int view = chart_view[r.chart];
      int& photo = page_photo[r.page][view];
      if (photo < 0) photo = int(page.photos.size()), page.photos.push_back(views[view].name);
      PageChart c;
      c.photo = photo, c.x = r.x, c.y = r.y, c.w = r.w, c.h = r.h, c.px = r.px, c.py = r.py;
      const int first = chart_first_pair[r.chart], last = chart_first_pair[r.chart + 1];
      c.points.assign(pair_px.begin() + first, pair_px.begin() + last);
      c.offsets.assign(offset.begin() + first, offset.begin() + last);
      c.faces.reserve(chart_faces[r.chart].size());
      for (int f : chart_faces[r.chart]) {
        m.face_page[f] = r.page;
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector2f& q = corner_px[3 * f + k];
          m.uvs[3 * f + k] = toUv(q.x() - r.x + r.px, q.y() - r.y + r.py);
        }
        c.faces.emplace_back(corner_pair[3 * f] - first, corner_pair[3 * f + 1] - first, corner_pair[3 * f + 2] - first);
      }
      page.charts.push_back(std::move(c));
    }
  }

  // Vertex colours: the photos' at charted vertices, levelled; elsewhere the mesh's colours where it
  // has them, else the mean of known neighbours, swept (the unseen cells take theirs from these).
  void colourVertices() {
    vertex_colour.assign(m.vertices.size(), cv::Vec3f(0, 0, 0));
    std::vector<bool> vertex_known(m.vertices.size(), false);
    for (size_t p = 0; p < P; ++p)
      if (!vertex_known[pair_vertex[p]]) {
        const cv::Vec3f c = pair_colour[p] + offset[p];
        vertex_colour[pair_vertex[p]] = cv::Vec3f(std::clamp(c[0], 0.f, 255.f), std::clamp(c[1], 0.f, 255.f), std::clamp(c[2], 0.f, 255.f));
        vertex_known[pair_vertex[p]] = true;
      }
    progress.check();
    for (size_t v = 0; v < m.vertices.size(); ++v)
      if (!vertex_known[v] && m.hasColors()) {
        vertex_colour[v] = cv::Vec3f(m.colors[v][2], m.colors[v][1], m.colors[v][0]);  // BGR
        vertex_known[v] = true;
      }
    spreadToUnknownVertices(m.faces, vertex_colour, vertex_known, cv::Vec3f(0, 0, 0));
    for (size_t v = 0; v < m.vertices.size(); ++v)
      if (!vertex_known[v]) vertex_colour[v] = cv::Vec3f(128, 128, 128);  // an island no photo saw, with no colour
  }

  // Each unseen face: a cell of its block, in the mean colour of its vertices.
  void placeUnseenFaces() {
    for (const auto& r : rects) {
      if (r.chart >= 0) continue;
      const int block = -1 - r.chart;
      const int per_block = facesPerBlock();
      for (int i = 0; i < per_block && size_t(block * per_block + i) < unseen.size(); ++i) {
        const int f = unseen[block * per_block + i];
        const int cx = r.px + (i % block_cols) * cell, cy = r.py + (i / block_cols) * cell;
        const auto& t = m.faces[f];
        pages[r.page].cells.push_back({cx, cy, (vertex_colour[t[0]] + vertex_colour[t[1]] + vertex_colour[t[2]]) / 3.f});
        m.face_page[f] = r.page;
        m.uvs[3 * f + 0] = toUv(cx + 1.f, cy + 1.f);
        m.uvs[3 * f + 1] = toUv(cx + 2.f, cy + 1.f);
        m.uvs[3 * f + 2] = toUv(cx + 1.f, cy + 2.f);
      }
    }
  }
};

}  // namespace

std::vector<TexturePage> layoutTexture(TriangleMesh& m, const std::vector<DenseView>& views, const std::vector<FacesSeen>& seen,
                                       const TextureOptions& o, const PhotoSource& photos, const Progress& progress, TextureReport& report) {
  o.check();
  return TextureLayout(m, views, seen, o, photos, progress, report).run();
}

void TextureOptions::check() const {
  requireAtLeast("texture.smoothness", smoothness, 0);
  requireAtLeast("texture.smoothing_rounds", smoothing_rounds, 0);
  requireAtLeast("texture.max_page_size", page_size, 64);
  requireBetween("texture.padding", padding, 0, 64);
  requireAtLeast("texture.level_rounds", level_rounds, 0);
  requireBetween("texture.min_cos", min_cos, -1, 1);
}

}  // namespace parallax
