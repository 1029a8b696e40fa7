#include <gtest/gtest.h>

#include <Eigen/Core>

#include "mvs/fusion_task.h"
#include "mvs/patch_match.h"
#include "mvs/pmvs.h"
#include "tasks/reuse_key.h"

using namespace parallax;

namespace {

enum class Mode { Fast, Careful };
struct Inner {
  float threshold = 0.25f;
  Mode mode = Mode::Fast;
};
struct Options {
  int iterations = 3;
  double scale = 1.5;
  bool refine = true;
  Inner inner;
};
// The same struct with one field more, as a developer adds one.
struct OptionsWithAField {
  int iterations = 3;
  double scale = 1.5;
  bool refine = true;
  Inner inner;
  int added = 0;
};

}  // namespace

TEST(ReuseKey, AFieldAddedToTheStructIsInTheKey) {
  EXPECT_EQ(reuse_key_detail::fieldCount<Options>(), 4u);
  EXPECT_EQ(reuse_key_detail::fieldCount<OptionsWithAField>(), 5u);
  const std::string before = reuseKey("algo", 1, Options{}), after = reuseKey("algo", 1, OptionsWithAField{});
  EXPECT_NE(before, after);
  OptionsWithAField changed;
  changed.added = 1;
  EXPECT_NE(reuseKey("algo", 1, changed), after);
}

TEST(ReuseKey, EveryFieldAndTheRevisionChangeTheKey) {
  const Options base;
  const std::string key = reuseKey("algo", 1, base);
  EXPECT_EQ(key, reuseKey("algo", 1, Options{}));  // the same options, the same text
  std::vector<Options> variants(5, base);
  variants[0].iterations = 4;
  variants[1].scale = 1.5000001;
  variants[2].refine = false;
  variants[3].inner.threshold = 0.3f;
  variants[4].inner.mode = Mode::Careful;
  for (const auto& v : variants) EXPECT_NE(reuseKey("algo", 1, v), key);
  EXPECT_NE(reuseKey("algo", 2, base), key);
  EXPECT_NE(reuseKey("other", 1, base), key);
}

TEST(ReuseKey, ListsAreReadItemByItemWithTheirCount) {
  struct Inputs {
    std::vector<std::string> photos;
    std::vector<std::vector<int>> sources;
  };
  const Inputs a{{"a", "b"}, {{1, 2}, {3}}};
  Inputs b = a;
  b.sources = {{1}, {2, 3}};  // the same numbers, grouped otherwise
  Inputs c = a;
  c.photos = {"a|b"};
  EXPECT_NE(reuseKey("in", 0, a), reuseKey("in", 0, b));
  EXPECT_NE(reuseKey("in", 0, a), reuseKey("in", 0, c));
  EXPECT_EQ(reuseFingerprint("in", 0, a), reuseFingerprint("in", 0, Inputs(a)));
  EXPECT_EQ(reuseFingerprint("in", 0, a).size(), 16u);
}

TEST(ReuseKey, TextAndMatricesAreReadWhole) {
  struct Named {
    std::string name;
    Eigen::Matrix2d M = Eigen::Matrix2d::Identity();
  };
  Named a{"a|b", Eigen::Matrix2d::Identity()}, b{"a", Eigen::Matrix2d::Identity()};
  EXPECT_NE(reuseKey("v", 0, a), reuseKey("v", 0, b));
  Named c = b;
  c.M(1, 0) = 1e-6;
  EXPECT_NE(reuseKey("v", 0, c), reuseKey("v", 0, b));
}

// The dense options the depth maps, PMVS clusters and fused cloud are reused under: every field.
TEST(ReuseKey, DenseOptionsAreReadFieldByField) {
  EXPECT_EQ(reuse_key_detail::fieldCount<PatchMatchOptions>(), 14u);
  EXPECT_EQ(reuse_key_detail::fieldCount<PmvsOptions>(), 14u);
  EXPECT_EQ(reuse_key_detail::fieldCount<FusedCloudOptions>(), 6u);
  PatchMatchOptions pm;
  const std::string key = reuseKey("patch_match", 3, pm);
  pm.geometric_neighbours = 8;  // the last field
  EXPECT_NE(reuseKey("patch_match", 3, pm), key);
  PmvsOptions pmvs;
  const std::string pmvs_key = reuseKey("pmvs", 1, pmvs);
  pmvs.features.min_dog *= 2;  // a field of a nested struct
  EXPECT_NE(reuseKey("pmvs", 1, pmvs), pmvs_key);
  FusedCloudOptions fused;
  const std::string fused_key = reuseKey("fused_cloud", 0, fused);
  fused.fusion.max_normal_deg = 20;
  EXPECT_NE(reuseKey("fused_cloud", 0, fused), fused_key);
  // The region of interest's box is read whole: another box, another fused cloud.
  FusedCloudOptions boxed;
  boxed.use_region = true;
  const std::string boxed_key = reuseKey("fused_cloud", 0, boxed);
  EXPECT_NE(boxed_key, reuseKey("fused_cloud", 0, FusedCloudOptions()));
  boxed.region.size.z() = 2.0;
  EXPECT_NE(reuseKey("fused_cloud", 0, boxed), boxed_key);
}
