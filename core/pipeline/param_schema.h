#pragma once
// One declaration per stage parameter (name, type, default, range, unit, help, presets). The CLI
// flags and --help, the GUI parameter panel and the project.json entries are all generated from it.
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace parallax {

enum class ParamType { Int, Float, Bool, Choice, Text };
enum class Preset { Fast, Balanced, High };
// Basic parameters are shown in the GUI panel; More ones are folded under "More".
enum class ParamLevel { Basic, More };

Preset presetFromName(const std::string& name);  // throws Error
std::string presetName(Preset p);

struct ParamSpec {
  std::string name;
  std::string label;  // what the GUI shows, in words ("Most features per photo")
  ParamLevel level = ParamLevel::Basic;
  ParamType type = ParamType::Float;
  nlohmann::json def;  // the Balanced value
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string unit;
  std::string help;
  std::vector<std::string> choices;  // for Choice
  nlohmann::json fast;               // null = same as default
  nlohmann::json high;               // null = same as default
  // For Choice: what the GUI shows for each choice, in words, in the order of `choices` (the CLI
  // and project.json keep the short values).
  std::vector<std::string> choice_labels;
  // A parameter added after projects were made with its stage, whose default does what the stage
  // did before it existed: at that default it is left out of the stage's fingerprint, so that an
  // older project's results stay up to date instead of being redone with everything after them.
  bool added_later = false;

  // Chained setters, for declarations made through BoundSchema (param_binding.h).
  ParamSpec& more() { return level = ParamLevel::More, *this; }
  ParamSpec& range(double lo, double hi) { return min = lo, max = hi, *this; }
  ParamSpec& units(std::string u) { return unit = std::move(u), *this; }
  ParamSpec& presets(nlohmann::json fast_value, nlohmann::json high_value) {
    return fast = std::move(fast_value), high = std::move(high_value), *this;
  }
  ParamSpec& addedLater() { return added_later = true, *this; }

  nlohmann::json presetValue(Preset p) const;
  // Empty when valid, else the reason ("must be between 1 and 100").
  std::string validate(const nlohmann::json& value) const;
  // Parses text typed by a user into a typed value; throws Error with the reason.
  nlohmann::json parse(const std::string& text) const;
  std::string typeName() const;
  // The help as a sentence start (capitalised), for tooltips.
  std::string helpSentence() const;
};

struct StageSchema {
  std::string stage;
  std::string title;
  std::vector<ParamSpec> params;

  const ParamSpec* find(const std::string& name) const;
  // Preset values, then the overrides (which are validated; throws Error naming stage.param).
  nlohmann::json resolve(Preset preset, const nlohmann::json& overrides) const;
};

std::string valueToText(const nlohmann::json& v);

}  // namespace parallax
