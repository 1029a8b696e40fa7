#include <cctype>
#include <gtest/gtest.h>

#include "pipeline/param_binding.h"
#include "pipeline/pipeline.h"

using namespace parallax;

TEST(ParamSchema, ValidateAndParse) {
  ParamSpec p{"max_features", "Most features per photo", ParamLevel::Basic, ParamType::Int, 8000, 100, 100000, "features", "help", {}, 4000, 16000};
  EXPECT_EQ(p.validate(5000), "");
  EXPECT_NE(p.validate(50), "");
  EXPECT_NE(p.validate(2.5), "");
  EXPECT_EQ(p.parse("1234").get<int>(), 1234);
  EXPECT_THROW(p.parse("12x"), std::exception);
  EXPECT_THROW(p.parse("99"), std::exception);
  EXPECT_EQ(p.presetValue(Preset::Fast).get<int>(), 4000);
  EXPECT_EQ(p.presetValue(Preset::Balanced).get<int>(), 8000);
  ParamSpec c{"mode", "Mode", ParamLevel::Basic, ParamType::Choice, "a", 0, 0, "", "help", {"a", "b"}};
  EXPECT_EQ(c.validate("b"), "");
  EXPECT_NE(c.validate("z").find("a, b"), std::string::npos);
  ParamSpec b{"flag", "Flag", ParamLevel::More, ParamType::Bool, true, 0, 0, "", "help"};
  EXPECT_FALSE(b.parse("false").get<bool>());
  EXPECT_THROW(b.parse("maybe"), std::exception);
}

TEST(ParamSchema, EveryStageDeclaresValidDefaultsAndPresets) {
  Pipeline pipeline;
  ASSERT_EQ(pipeline.stageNames(), (std::vector<std::string>{"import", "features", "match", "sfm", "stereo-rig", "dense", "mesh", "holes", "texture", "export"}));
  for (const auto& s : pipeline.stages()) {
    for (const auto& p : s->schema().params) {
      EXPECT_FALSE(p.help.empty()) << s->name() << "." << p.name;
      // The GUI's label is words, not the identifier.
      EXPECT_FALSE(p.label.empty()) << s->name() << "." << p.name;
      EXPECT_EQ(p.label.find('_'), std::string::npos) << s->name() << "." << p.name << ": " << p.label;
      EXPECT_NE(p.label, p.name) << s->name() << "." << p.name;
      EXPECT_TRUE(std::isupper(static_cast<unsigned char>(p.label[0]))) << p.label;
      if (p.type == ParamType::Choice) {  // and so is each choice the GUI lists
        EXPECT_EQ(p.choice_labels.size(), p.choices.size()) << s->name() << "." << p.name;
        for (const auto& l : p.choice_labels) EXPECT_TRUE(!l.empty() && std::isupper(static_cast<unsigned char>(l[0]))) << l;
      }
      for (Preset pr : {Preset::Fast, Preset::Balanced, Preset::High})
        EXPECT_EQ(p.validate(p.presetValue(pr)), "") << s->name() << "." << p.name << " preset " << presetName(pr);
    }
  }
}

TEST(ParamSchema, ResolveRejectsUnknownAndInvalidOverrides) {
  Pipeline pipeline;
  const auto& schema = pipeline.find("features")->schema();
  const auto fast = schema.resolve(Preset::Fast, nlohmann::json::object());
  EXPECT_EQ(fast["max_features"].get<int>(), 4000);
  const auto over = schema.resolve(Preset::Fast, {{"max_features", 2000}});
  EXPECT_EQ(over["max_features"].get<int>(), 2000);
  EXPECT_THROW(schema.resolve(Preset::Balanced, {{"no_such", 1}}), std::exception);
  EXPECT_THROW(schema.resolve(Preset::Balanced, {{"max_features", -5}}), std::exception);
}

// A parameter added after projects were made (match.nearest_neighbours): at its default it leaves
// the stage's fingerprint as a project written before it existed recorded it; any other value
// changes it, as every parameter does.
TEST(ParamSchema, AParameterAddedLaterLeavesOlderProjectsUpToDate) {
  const Pipeline pipeline;
  const Project project;
  const nlohmann::json now = pipeline.resolveParams(project, "match");
  ASSERT_EQ(now.at("nearest_neighbours"), "auto");
  nlohmann::json before = now;
  before.erase("nearest_neighbours");  // the parameters as an older Parallax resolved them
  EXPECT_EQ(pipeline.fingerprint(project, "match", now), pipeline.fingerprint(project, "match", before));
  nlohmann::json changed = now;
  changed["nearest_neighbours"] = "approximate";
  EXPECT_NE(pipeline.fingerprint(project, "match", changed), pipeline.fingerprint(project, "match", now));
  // A parameter that is not marked keeps counting at its default.
  nlohmann::json without_ratio = now;
  without_ratio.erase("ratio");
  EXPECT_NE(pipeline.fingerprint(project, "match", without_ratio), pipeline.fingerprint(project, "match", now));
}

// A stage's parameters bound to an options struct (pipeline/param_binding.h).
namespace {
enum class Shade { Light, Dark };
struct Inner {
  float ratio = 0.7f;
  bool check = true;
};
struct BoundOptions {
  int count = 12;
  double size = 2.5;
  Shade shade = Shade::Dark;
  std::string mode = "b";
  Inner inner;
};
}  // namespace

TEST(ParamBinding, DefaultsAndTypesComeFromTheBoundMembers) {
  BoundSchema<BoundOptions> b("demo", "Demo");
  b.add(&BoundOptions::count, "count", "Count", "how many").range(1, 100).units("things").presets(6, 24);
  b.add(&BoundOptions::size, "size", "Size", "how big").more();
  b.addChoice(&BoundOptions::shade, "shade", "Shade", "which", {{"light", Shade::Light, "Light"}, {"dark", Shade::Dark, "Dark"}});
  b.addTextChoice(&BoundOptions::mode, "mode", "Mode", "which", {{"a", "A"}, {"b", "B"}});
  b.add(member(&BoundOptions::inner, &Inner::ratio), "ratio", "Ratio", "the ratio");
  b.add(member(&BoundOptions::inner, &Inner::check), "check", "Check", "whether");
  const StageSchema& s = b.schema();
  ASSERT_EQ(s.params.size(), 6u);
  EXPECT_EQ(s.params[0].type, ParamType::Int);
  EXPECT_EQ(s.params[0].def.get<int>(), 12);
  EXPECT_EQ(s.params[0].min, 1);
  EXPECT_EQ(s.params[0].unit, "things");
  EXPECT_EQ(s.params[0].presetValue(Preset::Fast).get<int>(), 6);
  EXPECT_EQ(s.params[1].type, ParamType::Float);
  EXPECT_EQ(s.params[1].level, ParamLevel::More);
  EXPECT_DOUBLE_EQ(s.params[1].def.get<double>(), 2.5);
  EXPECT_EQ(s.params[2].type, ParamType::Choice);
  EXPECT_EQ(s.params[2].def.get<std::string>(), "dark");
  EXPECT_EQ(s.params[2].choice_labels.at(0), "Light");
  EXPECT_EQ(s.params[3].type, ParamType::Choice);
  EXPECT_EQ(s.params[3].def.get<std::string>(), "b");
  // A float member's default is the decimal written (0.7), not the float's 0.699999988.
  EXPECT_EQ(s.params[4].def.dump(), "0.7");
  EXPECT_EQ(s.params[5].type, ParamType::Bool);
  EXPECT_TRUE(s.params[5].def.get<bool>());
}

TEST(ParamBinding, ReadFillsTheMembersThenRunsTheChecks) {
  BoundSchema<BoundOptions> b("demo", "Demo");
  b.add(&BoundOptions::count, "count", "Count", "how many").range(1, 100);
  b.addChoice(&BoundOptions::shade, "shade", "Shade", "which", {{"light", Shade::Light, "Light"}, {"dark", Shade::Dark, "Dark"}});
  b.add(member(&BoundOptions::inner, &Inner::ratio), "ratio", "Ratio", "the ratio");
  b.then([](BoundOptions& o) {
    if (o.count % 2) throw Error("demo.count", "must be even");
    o.size = o.count * 2.0;  // a value that follows from another
  });
  const BoundOptions o = b.read(b.schema().resolve(Preset::Balanced, {{"count", 40}, {"shade", "light"}, {"ratio", 0.55}}));
  EXPECT_EQ(o.count, 40);
  EXPECT_EQ(o.shade, Shade::Light);
  EXPECT_FLOAT_EQ(o.inner.ratio, 0.55f);
  EXPECT_DOUBLE_EQ(o.size, 80.0);
  EXPECT_EQ(o.mode, "b");  // not bound: the struct's default
  try {
    b.read(b.schema().resolve(Preset::Balanced, {{"count", 41}}));
    FAIL() << "an odd count was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("demo.count"), std::string::npos);
  }
}

TEST(ParamBinding, AnEnumDefaultOutsideTheChoicesIsRefusedWhereItIsDeclared) {
  BoundSchema<BoundOptions> b("demo", "Demo");
  EXPECT_THROW(b.addChoice(&BoundOptions::shade, "shade", "Shade", "which", {{"light", Shade::Light, "Light"}}), Error);
  EXPECT_THROW(b.addTextChoice(&BoundOptions::mode, "mode", "Mode", "which", {{"a", "A"}}), Error);
}

// Every stage's defaults, now taken from its options structs, are inside their own ranges and choices
// (a struct default and a declared range that disagree are caught here, not by a user).
TEST(ParamBinding, EveryStageDefaultPassesItsOwnChecks) {
  Pipeline pipeline;
  for (const auto& s : pipeline.stages()) {
    const auto& schema = s->schema();
    EXPECT_FALSE(schema.params.empty()) << schema.stage;
    for (const auto& p : schema.params) EXPECT_EQ(p.validate(p.def), "") << schema.stage << "." << p.name;
  }
}
