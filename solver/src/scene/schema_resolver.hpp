#pragma once
// Private: validates a document against the subset of JSON Schema the scene schema uses
// (type, properties, additionalProperties, required, enum, const, default, items, minItems,
// maxItems, minimum, maximum, exclusiveMinimum, exclusiveMaximum, oneOf, $ref) plus x-quantity
// (a number in the quantity's canonical unit or a string with a unit). Returns the resolved
// value: units converted, defaults filled. Errors are SceneErrors naming the key path.
#include <nlohmann/json.hpp>

#include <string>

namespace meltsim::solver::detail {

class SchemaResolver {
 public:
  explicit SchemaResolver(const nlohmann::json& root) : root_(root) {}
  // `value` is null when the key is absent; returns a discarded json when absent without default.
  nlohmann::json resolve(const nlohmann::json& schema, const nlohmann::json* value, const std::string& path) const;
  // The schema at "#/$defs/<name>".
  const nlohmann::json& definition(const std::string& name) const;

 private:
  nlohmann::json merged(const nlohmann::json& schema) const;  // $ref expanded, siblings overlaid
  const nlohmann::json& choose(const nlohmann::json& one_of, const nlohmann::json& value, const std::string& path) const;
  nlohmann::json resolve_object(const nlohmann::json& s, const nlohmann::json& value, const std::string& path) const;
  nlohmann::json resolve_scalar(const nlohmann::json& s, const nlohmann::json& value, const std::string& path) const;
  std::string expected(const nlohmann::json& s) const;  // "a length", "true or false", ...
  const nlohmann::json& root_;
};

std::string show(const nlohmann::json& value);  // how a value is quoted in messages

}  // namespace meltsim::solver::detail
