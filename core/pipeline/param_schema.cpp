#include "pipeline/param_schema.h"

#include <cctype>
#include <cmath>
#include <sstream>

#include "base/error.h"

namespace parallax {

Preset presetFromName(const std::string& name) {
  if (name == "fast") return Preset::Fast;
  if (name == "balanced") return Preset::Balanced;
  if (name == "high") return Preset::High;
  throw Error("preset '" + name + "'", "unknown (use fast, balanced or high)");
}

std::string presetName(Preset p) {
  switch (p) {
    case Preset::Fast: return "fast";
    case Preset::Balanced: return "balanced";
    case Preset::High: return "high";
  }
  return "balanced";
}

nlohmann::json ParamSpec::presetValue(Preset p) const {
  if (p == Preset::Fast && !fast.is_null()) return fast;
  if (p == Preset::High && !high.is_null()) return high;
  return def;
}

std::string ParamSpec::helpSentence() const {
  std::string h = help;
  if (!h.empty()) h[0] = char(std::toupper(static_cast<unsigned char>(h[0])));
  return h;
}

std::string ParamSpec::typeName() const {
  switch (type) {
    case ParamType::Int: return "integer";
    case ParamType::Float: return "number";
    case ParamType::Bool: return "true/false";
    case ParamType::Choice: return "one of a list";
    case ParamType::Text: return "text";
  }
  return "";
}

namespace {
std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

std::string ParamSpec::validate(const nlohmann::json& v) const {
  switch (type) {
    case ParamType::Int: {
      if (!v.is_number_integer()) return "must be a whole number";
      const double d = v.get<double>();
      if (d < min || d > max) return "must be between " + num(min) + " and " + num(max);
      return "";
    }
    case ParamType::Float: {
      if (!v.is_number()) return "must be a number";
      const double d = v.get<double>();
      if (!std::isfinite(d)) return "must be a finite number";
      if (d < min || d > max) return "must be between " + num(min) + " and " + num(max);
      return "";
    }
    case ParamType::Bool:
      return v.is_boolean() ? "" : "must be true or false";
    case ParamType::Choice: {
      if (!v.is_string()) return "must be a name";
      for (const auto& c : choices)
        if (c == v.get<std::string>()) return "";
      std::string list;
      for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
      return "must be one of: " + list;
    }
    case ParamType::Text: {
      if (!v.is_string()) return "must be text";
      const std::string t = v.get<std::string>();
      if (t.size() > 200) return "is longer than 200 characters";
      for (unsigned char c : t)
        if (c < 0x20 || c == 0x7f) return "must not contain control characters";
      return "";
    }
  }
  return "";
}

nlohmann::json ParamSpec::parse(const std::string& text) const {
  nlohmann::json v;
  switch (type) {
    case ParamType::Int: {
      size_t pos = 0;
      long long x = 0;
      try {
        x = std::stoll(text, &pos);
      } catch (...) {
        pos = 0;
      }
      if (pos != text.size() || text.empty()) throw Error(name, "'" + text + "' is not a whole number");
      v = x;
      break;
    }
    case ParamType::Float: {
      size_t pos = 0;
      double x = 0;
      try {
        x = std::stod(text, &pos);
      } catch (...) {
        pos = 0;
      }
      if (pos != text.size() || text.empty()) throw Error(name, "'" + text + "' is not a number");
      v = x;
      break;
    }
    case ParamType::Bool:
      if (text == "true" || text == "1" || text == "yes" || text == "on") v = true;
      else if (text == "false" || text == "0" || text == "no" || text == "off") v = false;
      else throw Error(name, "'" + text + "' is not true or false");
      break;
    case ParamType::Choice:
    case ParamType::Text:
      v = text;
      break;
  }
  const std::string why = validate(v);
  if (!why.empty()) throw Error(name, why);
  return v;
}

const ParamSpec* StageSchema::find(const std::string& name) const {
  for (const auto& p : params)
    if (p.name == name) return &p;
  return nullptr;
}

nlohmann::json StageSchema::resolve(Preset preset, const nlohmann::json& overrides) const {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& p : params) out[p.name] = p.presetValue(preset);
  if (overrides.is_object()) {
    for (auto it = overrides.begin(); it != overrides.end(); ++it) {
      const ParamSpec* p = find(it.key());
      if (!p) throw Error(stage + "." + it.key(), "unknown parameter");
      nlohmann::json v = it.value();
      if (p->type == ParamType::Float && v.is_number_integer()) v = v.get<double>();
      const std::string why = p->validate(v);
      if (!why.empty()) throw Error(stage + "." + it.key(), why);
      out[p->name] = v;
    }
  }
  return out;
}

std::string valueToText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

}  // namespace parallax
