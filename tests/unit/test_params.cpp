#include <cctype>
#include <gtest/gtest.h>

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
