#include "stage_flags.h"

#include "base/error.h"

namespace parallax::cli {

void StageFlags::add(CLI::App& app, const Pipeline& pipeline, const std::vector<std::string>& stages) {
  for (const auto& stage : pipeline.stages()) {
    if (!stages.empty() && std::find(stages.begin(), stages.end(), stage->name()) == stages.end()) continue;
    addSchema(app, stage->schema());
  }
}

void StageFlags::addSchema(CLI::App& app, const StageSchema& schema) {
  {
    for (const auto& p : schema.params) {
      Entry e{&schema, p.name, std::make_shared<std::string>(), nullptr};
      std::string help = p.help + " [" + p.typeName();
      if (!p.choices.empty()) {
        help += ":";
        for (const auto& c : p.choices) help += " " + c;
      }
      if (p.type == ParamType::Int || p.type == ParamType::Float) {
        std::ostringstream range;
        range << ", " << p.min << ".." << p.max;
        help += range.str();
      }
      if (!p.unit.empty()) help += ", " + p.unit;
      help += ", default " + valueToText(p.def) + "]";
      e.option = app.add_option("--" + schema.stage + "." + p.name, *e.value, help)->group(schema.title + " (" + schema.stage + ")");
      entries_.push_back(e);
    }
  }
}

std::map<std::string, nlohmann::json> StageFlags::overrides(const Pipeline&) const {
  std::map<std::string, nlohmann::json> out;
  for (const auto& e : entries_) {
    if (e.option->count() == 0) continue;
    const ParamSpec* spec = e.schema->find(e.param);
    try {
      out[e.schema->stage][e.param] = spec->parse(*e.value);
    } catch (const Error& err) {
      throw Error("--" + e.schema->stage + "." + e.param, std::string(err.what()).substr(e.param.size() + 2));
    }
  }
  return out;
}

}  // namespace parallax::cli
