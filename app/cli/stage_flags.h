#pragma once
// Generates --<stage>.<param> flags from the stages' parameter schemas and collects the values
// the user gave into per-stage override objects.
#include <map>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "pipeline/pipeline.h"

namespace parallax::cli {

class StageFlags {
 public:
  // Adds flags for the named stages (all stages when empty) to app.
  void add(CLI::App& app, const Pipeline& pipeline, const std::vector<std::string>& stages = {});
  // Adds --<schema>.<param> flags for a schema that is not a stage's (the executor's "slurm").
  void addSchema(CLI::App& app, const StageSchema& schema);
  // Parsed and validated overrides per stage; throws Error naming the flag and the problem.
  std::map<std::string, nlohmann::json> overrides(const Pipeline& pipeline) const;

 private:
  struct Entry {
    const StageSchema* schema = nullptr;
    std::string param;
    std::shared_ptr<std::string> value;
    CLI::Option* option = nullptr;
  };
  std::vector<Entry> entries_;
};

}  // namespace parallax::cli
