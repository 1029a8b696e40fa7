#include "mvs/patch_file.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace parallax {

void writePatchFile(const std::filesystem::path& path, const std::vector<Patch>& patches) {
  writeFileAtomic(path, [&](std::ostream& s) {
  s.precision(17);  // doubles survive the round trip exactly (a reused cluster gives the same cloud)
  s << "PATCHES\n" << patches.size() << "\n";
  for (const Patch& p : patches) {
    s << "PATCHS\n" << p.centre.x() << ' ' << p.centre.y() << ' ' << p.centre.z() << " 1\n"
      << p.normal.x() << ' ' << p.normal.y() << ' ' << p.normal.z() << " 0\n"
      << p.score << " 0 0\n" << p.good.size() << "\n";
    for (size_t i = 0; i < p.good.size(); ++i) s << (i ? " " : "") << p.good[i];
    std::vector<int> others;
    for (int v : p.visible)
      if (std::find(p.good.begin(), p.good.end(), v) == p.good.end()) others.push_back(v);
    s << "\n" << others.size() << "\n";
    for (size_t i = 0; i < others.size(); ++i) s << (i ? " " : "") << others[i];
    s << "\n\n";
  }
  });
}

std::vector<Patch> readPatchFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string(), "cannot open the patch file");
  std::string word;
  size_t count = 0;
  if (!(in >> word) || word != "PATCHES" || !(in >> count)) throw Error(path.string(), "not a PMVS patch file (no PATCHES header)");
  if (count > 500000000) throw Error(path.string(), "impossible patch count " + std::to_string(count));
  std::vector<Patch> out;
  out.reserve(std::min<size_t>(count, 10000000));
  for (size_t k = 0; k < count; ++k) {
    Patch p;
    double w0, w1, d1, d2;
    size_t nt = 0, nf = 0;
    auto bad = [&](const char* what) { return Error(path.string(), std::string("patch ") + std::to_string(k + 1) + ": " + what); };
    if (!(in >> word) || word != "PATCHS") throw bad("missing PATCHS");
    if (!(in >> p.centre.x() >> p.centre.y() >> p.centre.z() >> w0)) throw bad("bad centre");
    if (!(in >> p.normal.x() >> p.normal.y() >> p.normal.z() >> w1)) throw bad("bad normal");
    if (!(in >> p.score >> d1 >> d2)) throw bad("bad score");
    if (!(in >> nt) || nt > 100000) throw bad("bad image count");
    for (size_t i = 0; i < nt; ++i) {
      int v;
      if (!(in >> v) || v < 0) throw bad("bad image index");
      p.good.push_back(v);
    }
    if (!(in >> nf) || nf > 100000) throw bad("bad image count");
    p.visible = p.good;
    for (size_t i = 0; i < nf; ++i) {
      int v;
      if (!(in >> v) || v < 0) throw bad("bad image index");
      p.visible.push_back(v);
    }
    if (!p.centre.allFinite() || !p.normal.allFinite()) throw bad("not a finite number");
    if (!p.good.empty()) p.ref = p.good.front();
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace parallax
