#include "io/ply_cloud.h"

#include <cmath>
#include <limits>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

void writeCloudPly(const PointCloud& c, const fs::path& path) {
  if (c.hasNormals() && c.normal.size() != c.size()) throw Error(path.string(), "normals do not match the points");
  if (c.hasColors() && c.rgb.size() != c.size()) throw Error(path.string(), "colours do not match the points");
  writeFileAtomic(path, [&](std::ostream& os) {
    os << "ply\nformat binary_little_endian 1.0\ncomment written by Parallax\nelement vertex " << c.size() << "\n"
       << "property float x\nproperty float y\nproperty float z\n";
    if (c.hasNormals()) os << "property float nx\nproperty float ny\nproperty float nz\n";
    if (c.hasColors()) os << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    os << "end_header\n";
    const size_t stride = 12 + (c.hasNormals() ? 12 : 0) + (c.hasColors() ? 3 : 0);
    std::vector<char> buf;
    constexpr size_t kChunk = 1 << 16;
    for (size_t start = 0; start < c.size(); start += kChunk) {
      const size_t end = std::min(c.size(), start + kChunk);
      buf.resize((end - start) * stride);
      char* p = buf.data();
      for (size_t i = start; i < end; ++i) {
        std::memcpy(p, c.xyz[i].data(), 12);
        p += 12;
        if (c.hasNormals()) { std::memcpy(p, c.normal[i].data(), 12); p += 12; }
        if (c.hasColors()) { std::memcpy(p, c.rgb[i].data(), 3); p += 3; }
      }
      os.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    }
  });
}

namespace {

struct PlyProperty {
  std::string name;
  int bytes = 0;
  char kind = 'f';  // f float, i signed, u unsigned
};

PlyProperty propertyOf(const std::string& type, const std::string& name, const fs::path& path) {
  static const std::pair<const char*, PlyProperty> kTypes[] = {
      {"char", {"", 1, 'i'}},  {"int8", {"", 1, 'i'}},   {"uchar", {"", 1, 'u'}},  {"uint8", {"", 1, 'u'}},
      {"short", {"", 2, 'i'}}, {"int16", {"", 2, 'i'}},  {"ushort", {"", 2, 'u'}}, {"uint16", {"", 2, 'u'}},
      {"int", {"", 4, 'i'}},   {"int32", {"", 4, 'i'}},  {"uint", {"", 4, 'u'}},   {"uint32", {"", 4, 'u'}},
      {"float", {"", 4, 'f'}}, {"float32", {"", 4, 'f'}}, {"double", {"", 8, 'f'}}, {"float64", {"", 8, 'f'}}};
  for (const auto& [n, p] : kTypes)
    if (type == n) {
      PlyProperty r = p;
      r.name = name;
      return r;
    }
  throw Error(path.string(), "unknown PLY property type '" + type + "'");
}

double decode(const char* p, const PlyProperty& prop) {
  switch (prop.bytes) {
    case 1: return prop.kind == 'i' ? double(*reinterpret_cast<const int8_t*>(p)) : double(*reinterpret_cast<const uint8_t*>(p));
    case 2: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return prop.kind == 'i' ? double(int16_t(v)) : double(v);
    }
    case 4: {
      if (prop.kind == 'f') { float f; std::memcpy(&f, p, 4); return f; }
      uint32_t v;
      std::memcpy(&v, p, 4);
      return prop.kind == 'i' ? double(int32_t(v)) : double(v);
    }
    case 8: { double d; std::memcpy(&d, p, 8); return d; }
  }
  return 0;
}

}  // namespace

namespace {

// Face element: lists (count type + item type) and scalars, in the order the header gives them.
struct FaceProperty {
  std::string name;
  bool list = false;
  PlyProperty count, item;
};

struct PlyHeader {
  std::string format;
  bool vertex_seen = false, before_vertex_element = false, face_seen = false;
  size_t count = 0, face_count = 0;
  std::vector<PlyProperty> props;
  std::vector<FaceProperty> face_props;
  std::vector<std::string> comments;
  bool ascii() const { return format == "ascii"; }
};

FaceProperty facePropertyOf(std::istringstream& ss, const fs::path& path) {
  std::string type, name;
  ss >> type;
  FaceProperty fp;
  if (type == "list") {
    std::string ct, it;
    ss >> ct >> it >> name;
    fp.list = true;
    fp.count = propertyOf(ct, "", path);
    fp.item = propertyOf(it, "", path);
  } else {
    ss >> name;
    fp.item = propertyOf(type, name, path);
  }
  fp.name = name;
  return fp;
}

// The header's lines up to end_header (the stream is left at the first byte of the data).
PlyHeader readHeader(std::istream& in, const fs::path& path) {
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw Error(path.string(), "not a PLY file (no 'ply' header)");
  enum class Element { None, Vertex, Face, Other } current = Element::None;
  PlyHeader h;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "end_header") break;
    if (word == "format") ss >> h.format;
    else if (word == "comment") h.comments.push_back(line.size() > 8 ? line.substr(8) : "");
    else if (word == "element") {
      std::string name;
      long long n = -1;
      ss >> name >> n;
      if (n < 0) throw Error(path.string(), "malformed element line '" + line + "'");
      if (name == "vertex") { current = Element::Vertex; h.vertex_seen = true; h.count = static_cast<size_t>(n); }
      else if (name == "face" && h.vertex_seen && !h.face_seen) { current = Element::Face; h.face_seen = true; h.face_count = static_cast<size_t>(n); }
      else {
        current = Element::Other;
        if (!h.vertex_seen && n > 0) h.before_vertex_element = true;
      }
    } else if (word == "property" && current == Element::Vertex) {
      std::string type, name;
      ss >> type;
      if (type == "list") throw Error(path.string(), "list properties on vertices are not supported");
      ss >> name;
      h.props.push_back(propertyOf(type, name, path));
    } else if (word == "property" && current == Element::Face) {
      h.face_props.push_back(facePropertyOf(ss, path));
    }
  }
  if (!in) throw Error(path.string(), "truncated PLY header (no end_header)");
  return h;
}

// The PLY that Parallax reads.
void checkSupported(const PlyHeader& h, const fs::path& path) {
  if (!h.vertex_seen) throw Error(path.string(), "no vertex element");
  if (h.before_vertex_element) throw Error(path.string(), "elements before the vertices are not supported");
  if (h.format != "ascii" && h.format != "binary_little_endian")
    throw Error(path.string(), "PLY format '" + h.format + "' is not supported (ascii or binary_little_endian)");
}

// A header that promises more than the file could hold is refused before anything is allocated.
void checkCounts(const PlyHeader& h, const fs::path& path) {
  if (h.count > (size_t(1) << 31)) throw Error(path.string(), "implausible vertex count " + std::to_string(h.count));
  if (h.face_count > (size_t(1) << 31)) throw Error(path.string(), "implausible face count " + std::to_string(h.face_count));
  // Every vertex takes at least its properties' bytes (binary) or a digit and a space each
  // (ascii); every face at least one byte.
  size_t vbytes = 0;
  for (const auto& p : h.props) vbytes += h.ascii() ? 2 : static_cast<size_t>(p.bytes);
  std::error_code ec;
  const double fsize = static_cast<double>(std::filesystem::file_size(path, ec));
  const double need = double(h.count) * double(std::max<size_t>(vbytes, 1)) + double(h.face_count) * (h.face_props.empty() ? 0.0 : 1.0);
  if (!ec && need > fsize)
    throw Error(path.string(), "the header promises " + std::to_string(h.count) + " vertices and " + std::to_string(h.face_count) +
                                   " faces, more than its " + std::to_string(static_cast<long long>(fsize)) + " bytes can hold (truncated?)");
}

// Values beyond what the target type holds are clamped (converting them is undefined). Found by fuzz_ply.
float toFloat(double x) {
  return std::isnan(x) ? std::numeric_limits<float>::quiet_NaN()
                       : static_cast<float>(std::clamp(x, -double(std::numeric_limits<float>::max()), double(std::numeric_limits<float>::max())));
}

PointCloud readVertices(std::istream& in, const PlyHeader& h, const fs::path& path) {
  const auto& props = h.props;
  int ix[3] = {-1, -1, -1}, in_[3] = {-1, -1, -1}, ic[3] = {-1, -1, -1};
  const char* kXyz[3] = {"x", "y", "z"};
  const char* kN[3] = {"nx", "ny", "nz"};
  const char* kC[3] = {"red", "green", "blue"};
  for (int k = 0; k < static_cast<int>(props.size()); ++k)
    for (int a = 0; a < 3; ++a) {
      if (props[k].name == kXyz[a]) ix[a] = k;
      if (props[k].name == kN[a]) in_[a] = k;
      if (props[k].name == kC[a] || props[k].name == std::string("diffuse_") + kC[a]) ic[a] = k;
    }
  if (ix[0] < 0 || ix[1] < 0 || ix[2] < 0) throw Error(path.string(), "vertices have no x, y, z");
  const bool has_n = in_[0] >= 0 && in_[1] >= 0 && in_[2] >= 0;
  const bool has_c = ic[0] >= 0 && ic[1] >= 0 && ic[2] >= 0;
  checkCounts(h, path);
  const size_t count = h.count;
  PointCloud c;
  c.xyz.resize(count);
  if (has_n) c.normal.resize(count);
  if (has_c) c.rgb.resize(count);
  std::vector<double> v(props.size());
  auto store = [&](size_t i) {  // NaN colours become 0
    c.xyz[i] = Eigen::Vector3f(toFloat(v[ix[0]]), toFloat(v[ix[1]]), toFloat(v[ix[2]]));
    if (has_n) c.normal[i] = Eigen::Vector3f(toFloat(v[in_[0]]), toFloat(v[in_[1]]), toFloat(v[in_[2]]));
    if (has_c)
      for (int a = 0; a < 3; ++a) c.rgb[i][a] = std::isnan(v[ic[a]]) ? 0 : static_cast<uint8_t>(std::clamp(v[ic[a]], 0.0, 255.0));
  };
  if (h.ascii()) {
    for (size_t i = 0; i < count; ++i) {
      for (double& x : v)
        if (!(in >> x)) throw Error(path.string(), "truncated: vertex " + std::to_string(i) + " of " + std::to_string(count));
      store(i);
    }
    return c;
  }
  size_t stride = 0;
  for (const auto& p : props) stride += p.bytes;
  std::vector<char> rec(stride);
  for (size_t i = 0; i < count; ++i) {
    if (!in.read(rec.data(), static_cast<std::streamsize>(stride)))
      throw Error(path.string(), "truncated: vertex " + std::to_string(i) + " of " + std::to_string(count));
    size_t off = 0;
    for (size_t k = 0; k < props.size(); ++k) {
      v[k] = decode(rec.data() + off, props[k]);
      off += props[k].bytes;
    }
    store(i);
  }
  return c;
}

// Faces: polygons are fanned into triangles; "texcoord" lists (u v per corner) are kept for triangles.
void readFaces(std::istream& in, const PlyHeader& h, const fs::path& path, PlyData& data) {
  const size_t count = h.count, face_count = h.face_count;
  auto readValue = [&](const PlyProperty& p, size_t face) -> double {
    if (h.ascii()) {
      double x;
      if (!(in >> x)) throw Error(path.string(), "truncated: face " + std::to_string(face) + " of " + std::to_string(face_count));
      return x;
    }
    char buf[8];
    if (!in.read(buf, p.bytes)) throw Error(path.string(), "truncated: face " + std::to_string(face) + " of " + std::to_string(face_count));
    return decode(buf, p);
  };
  data.faces.reserve(face_count);
  std::vector<double> items;
  for (size_t f = 0; f < face_count; ++f) {
    for (const auto& fp : h.face_props) {
      if (!fp.list) {
        const double x = readValue(fp.item, f);
        if (fp.item.name == "texnumber") data.texnumber.push_back(std::isnan(x) ? 0 : static_cast<int>(std::clamp(x, -1e9, 1e9)));
        continue;
      }
      const double n = readValue(fp.count, f);
      if (!(n >= 0 && n <= 1024)) throw Error(path.string(), "face " + std::to_string(f) + " has an implausible list size");
      items.resize(static_cast<size_t>(n));
      for (double& x : items) x = readValue(fp.item, f);
      if (fp.name == "vertex_indices" || fp.name == "vertex_index") {
        for (double x : items)
          if (!(x >= 0 && x < double(count)))
            throw Error(path.string(), "face " + std::to_string(f) + " names vertex " +
                                           // (a huge or NaN index must not be converted to an integer: undefined)
                                           (std::abs(x) < 1e15 ? std::to_string(static_cast<long long>(x)) : std::string("out of range")) +
                                           " of " + std::to_string(count));
        for (size_t k = 2; k < items.size(); ++k)
          data.faces.emplace_back(int(items[0]), int(items[k - 1]), int(items[k]));
      } else if (fp.name == "texcoord" && items.size() == 6) {
        for (double x : items) data.texcoords.push_back(toFloat(x));
      }
    }
  }
  if (!data.texcoords.empty() && data.texcoords.size() != data.faces.size() * 6) data.texcoords.clear();
  if (data.texnumber.size() != data.faces.size()) data.texnumber.clear();
}

}  // namespace

PlyData readPly(const fs::path& path, bool with_faces) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open for reading");
  const PlyHeader header = readHeader(in, path);
  checkSupported(header, path);
  PlyData data;
  data.comments = header.comments;
  data.vertices = readVertices(in, header, path);
  if (with_faces && header.face_seen) readFaces(in, header, path, data);
  return data;
}

PointCloud readCloudPly(const fs::path& path) { return readPly(path, false).vertices; }

}  // namespace parallax
