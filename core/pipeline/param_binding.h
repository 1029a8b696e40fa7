#pragma once
// A stage's parameters bound to the members of its options struct: each declaration names the
// member it fills, and takes its type and its default from that member (the struct's default is
// the one default), so the schema (CLI flags, GUI panel, project.json) and the struct the stage
// runs with cannot disagree, and a misspelt member does not compile. See docs/ARCHITECTURE.md, "One
// parameter schema, three faces".
//
//   static const BoundSchema<MatchParams> s = [] {
//     BoundSchema<MatchParams> b("match", "Match images");
//     b.add(&MatchParams::overlap, "overlap", "Following photos to compare", "how many ...").range(1, 1000).units("images");
//     b.add(member(&MatchParams::match, &MatchOptions::ratio), "ratio", ...).more();
//     b.addChoice(&MatchParams::mode, "mode", ..., {{"auto", PairMode::Auto, "Automatic (by photo count)"}, ...});
//     return b;
//   }();
//   const MatchParams p = s.read(params);
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "pipeline/param_schema.h"

namespace parallax {

// A member of a member: member(&A::b, &B::c) reaches a.b.c, for a nested options struct.
template <class First, class... Rest>
auto member(First first, Rest... rest) {
  return [=](auto& object) -> auto& {
    auto& inner = object.*first;
    if constexpr (sizeof...(Rest) == 0)
      return inner;
    else
      return member(rest...)(inner);
  };
}

// One value of a choice kept in an enum (or any non-string) member: its name in the CLI and
// project.json, the value, and what the GUI shows.
template <class V>
struct ChoiceValue {
  std::string name;
  V value;
  std::string label;
};
// One value of a choice kept as text: its name and what the GUI shows.
struct ChoiceText {
  std::string name;
  std::string label;
};

namespace param_binding_detail {
// A float member's default as the decimal it was written as (0.7f -> 0.7, not 0.699999988), so
// that the schema, --help and the stage fingerprints read the value that was meant.
double shortestDecimal(float v);
}  // namespace param_binding_detail

template <class Options>
class BoundSchema {
 public:
  BoundSchema(std::string stage, std::string title) { schema_.stage = std::move(stage), schema_.title = std::move(title); }

  // The type of the member a field reaches.
  template <class Field>
  using FieldType = std::remove_cv_t<std::remove_reference_t<decltype(std::invoke(std::declval<Field&>(), std::declval<Options&>()))>>;

  // A number, flag or text kept in the member `field` reaches (a pointer to member, or member(...)).
  template <class Field>
  ParamSpec& add(Field field, std::string name, std::string label, std::string help) {
    using T = FieldType<Field>;
    const T& def = std::invoke(field, defaults_);
    ParamSpec& spec = push(std::move(name), std::move(label), std::move(help));
    if constexpr (std::is_same_v<T, bool>) {
      spec.type = ParamType::Bool, spec.def = def;
    } else if constexpr (std::is_integral_v<T>) {
      spec.type = ParamType::Int, spec.def = def;
    } else if constexpr (std::is_same_v<T, float>) {
      spec.type = ParamType::Float, spec.def = param_binding_detail::shortestDecimal(def);
    } else if constexpr (std::is_floating_point_v<T>) {
      spec.type = ParamType::Float, spec.def = def;
    } else {
      static_assert(std::is_same_v<T, std::string>, "a bound parameter is a number, a flag or text");
      spec.type = ParamType::Text, spec.def = def;
    }
    const std::string key = spec.name;
    readers_.push_back([field, key](const nlohmann::json& params, Options& o) { std::invoke(field, o) = params.at(key).get<T>(); });
    return spec;
  }

  // A choice kept in an enum member: its default is the name of the member's default value.
  template <class Field>
  ParamSpec& addChoice(Field field, std::string name, std::string label, std::string help, std::vector<ChoiceValue<FieldType<Field>>> values) {
    const FieldType<Field>& def = std::invoke(field, defaults_);
    ParamSpec& spec = push(std::move(name), std::move(label), std::move(help));
    spec.type = ParamType::Choice;
    for (const auto& v : values) {
      spec.choices.push_back(v.name);
      spec.choice_labels.push_back(v.label);
      if (v.value == def) spec.def = v.name;
    }
    if (spec.def.is_null()) throw Error(schema_.stage + "." + spec.name, "the options' default is none of the choices");
    const std::string key = spec.name;
    readers_.push_back([field, key, values](const nlohmann::json& params, Options& o) {
      const std::string chosen = params.at(key).get<std::string>();
      for (const auto& v : values)
        if (v.name == chosen) {
          std::invoke(field, o) = v.value;
          return;
        }
      throw Error(key + " '" + chosen + "'", "is none of the choices");
    });
    return spec;
  }

  // A choice kept as text in a std::string member.
  template <class Field>
  ParamSpec& addTextChoice(Field field, std::string name, std::string label, std::string help, const std::vector<ChoiceText>& values) {
    ParamSpec& spec = add(field, std::move(name), std::move(label), std::move(help));
    spec.type = ParamType::Choice;
    for (const auto& v : values) spec.choices.push_back(v.name), spec.choice_labels.push_back(v.label);
    if (spec.validate(spec.def) != "") throw Error(schema_.stage + "." + spec.name, "the options' default is none of the choices");
    return spec;
  }

  // Run after every parameter is read: a value that follows from others, or a check across
  // parameters (throw Error naming stage.param).
  void then(std::function<void(Options&)> finish) { finish_.push_back(std::move(finish)); }

  const StageSchema& schema() const { return schema_; }

  // The options for resolved parameters (StageSchema::resolve: every parameter present).
  Options read(const nlohmann::json& params) const {
    Options o;
    for (const auto& r : readers_) r(params, o);
    for (const auto& f : finish_) f(o);
    return o;
  }

 private:
  ParamSpec& push(std::string name, std::string label, std::string help) {
    ParamSpec spec;
    spec.name = std::move(name), spec.label = std::move(label), spec.help = std::move(help);
    schema_.params.push_back(std::move(spec));
    return schema_.params.back();
  }

  Options defaults_;  // where every declared parameter's default is read from
  StageSchema schema_;
  std::vector<std::function<void(const nlohmann::json&, Options&)>> readers_;
  std::vector<std::function<void(Options&)>> finish_;
};

}  // namespace parallax
