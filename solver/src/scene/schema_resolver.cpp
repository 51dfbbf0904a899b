#include "schema_resolver.hpp"

#include "suggest.hpp"

#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/units.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>

namespace meltsim::solver::detail {

using nlohmann::json;

namespace {

std::string child(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

std::vector<std::string> types_of(const json& s) {
  if (!s.contains("type")) return {};
  if (s["type"].is_string()) return {s["type"].get<std::string>()};
  return s["type"].get<std::vector<std::string>>();
}

bool has_type(const std::vector<std::string>& types, const std::string& t) {
  return std::find(types.begin(), types.end(), t) != types.end();
}

// Does `value`'s JSON type fit the schema's "type" (an absent "type" fits anything)?
bool type_fits(const json& s, const json& value) {
  const auto types = types_of(s);
  if (types.empty()) {
    if (s.contains("properties")) return value.is_object();
    if (s.contains("const")) return value.type() == s["const"].type();
    if (s.contains("enum")) return value.is_string() || value.is_number();
    return true;
  }
  for (const auto& t : types) {
    if (t == "number" && value.is_number()) return true;
    if (t == "integer" && value.is_number()) return true;  // integrality is checked later
    if (t == "string" && value.is_string()) return true;
    if (t == "boolean" && value.is_boolean()) return true;
    if (t == "object" && value.is_object()) return true;
    if (t == "array" && value.is_array()) return true;
    if (t == "null" && value.is_null()) return true;
  }
  return false;
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// A bound in the quantity's canonical unit, angles in degrees (what people write).
std::string bound(double v, const std::optional<units::Quantity>& q) {
  if (!q || *q == units::Quantity::dimensionless) return number(v);
  if (*q == units::Quantity::angle) return number(v * 180 / std::numbers::pi) + " deg";
  if (v == 0 && *q != units::Quantity::temperature) return "0";
  return number(v) + " " + std::string(units::canonical_unit(*q));
}

}  // namespace

std::string show(const json& value) {
  std::string s = value.dump(-1, ' ', false, json::error_handler_t::replace);  // never throws for odd bytes
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

const json& SchemaResolver::definition(const std::string& name) const { return root_.at("$defs").at(name); }

json SchemaResolver::merged(const json& schema) const {
  if (!schema.contains("$ref")) return schema;
  const std::string ref = schema["$ref"];
  const std::string prefix = "#/$defs/";
  if (ref.rfind(prefix, 0) != 0) throw std::logic_error("scene schema: unsupported $ref " + ref);
  json out = merged(definition(ref.substr(prefix.size())));
  for (const auto& [k, v] : schema.items())
    if (k != "$ref") out[k] = v;
  return out;
}

std::string SchemaResolver::expected(const json& s0) const {
  const json s = merged(s0);
  if (s.contains("x-quantity")) return std::string(units::describe(*units::quantity_from_name(s["x-quantity"].get<std::string>())));
  if (s.contains("const")) return show(s["const"]);
  if (s.contains("enum")) {
    std::vector<std::string> v;
    for (const auto& e : s["enum"]) v.push_back(show(e));
    return "one of " + join(v);
  }
  if (s.contains("oneOf")) {
    std::vector<std::string> v;
    for (const auto& alt : s["oneOf"]) v.push_back(expected(alt));
    return join(v, " or ");
  }
  const auto types = types_of(s);
  if (has_type(types, "integer")) return "a whole number";
  if (has_type(types, "number")) return "a number";
  if (has_type(types, "boolean")) return "true or false";
  if (has_type(types, "string")) return "a string";
  if (has_type(types, "array")) return "a list";
  if (has_type(types, "object") || s.contains("properties")) return "an object";
  return "a value";
}

const json& SchemaResolver::choose(const json& one_of, const json& value, const std::string& path) const {
  // Objects told apart by a "kind" constant (the geometry kinds).
  std::vector<std::string> kinds;
  for (const auto& alt : one_of) {
    const json m = merged(alt);
    if (m.contains("properties") && m["properties"].contains("kind") && m["properties"]["kind"].contains("const"))
      kinds.push_back(m["properties"]["kind"]["const"]);
  }
  if (!kinds.empty() && value.is_object()) {
    if (!value.contains("kind")) throw SceneError(child(path, "kind"), "missing; one of " + join(kinds));
    const json& kind = value["kind"];
    for (const auto& alt : one_of) {
      const json m = merged(alt);
      if (m["properties"]["kind"]["const"] == kind) return alt;
    }
    std::string msg = "unknown " + path + " kind " + show(kind) + ". Valid: " + join(kinds);
    if (kind.is_string()) {
      const std::string near = closest(kind.get<std::string>(), kinds);
      if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    }
    throw SceneError(child(path, "kind"), msg);
  }
  // A constant that matches wins ("auto"); then the alternatives whose type fits, and among
  // objects the one whose required keys are all present.
  for (const auto& alt : one_of) {
    const json m = merged(alt);
    if (m.contains("const") && m["const"] == value) return alt;
  }
  const json* fallback = nullptr;
  for (const auto& alt : one_of) {
    const json m = merged(alt);
    if (m.contains("const") || !type_fits(m, value)) continue;
    if (value.is_object() && m.contains("required")) {
      bool all = true;
      for (const auto& r : m["required"]) all = all && value.contains(r.get<std::string>());
      if (all) return alt;
      if (!fallback) fallback = &alt;
      continue;
    }
    return alt;
  }
  if (fallback) return *fallback;
  json s;
  s["oneOf"] = one_of;
  throw SceneError(path, "expected " + expected(s) + ", got " + show(value));
}

json SchemaResolver::resolve(const json& schema, const json* value, const std::string& path) const {
  json s = merged(schema);
  if (!value) {
    if (s.contains("default")) {
      const json d = s["default"];
      s.erase("default");
      return resolve(s, &d, path);
    }
    return json(json::value_t::discarded);  // absent and optional: objects that should always
                                            // exist carry "default": {} in the schema
  }
  if (s.contains("oneOf")) return resolve(choose(s["oneOf"], *value, path), value, path);
  if (s.contains("const") && *value != s["const"])
    throw SceneError(path, "expected " + show(s["const"]) + ", got " + show(*value));
  if (s.contains("enum")) {
    for (const auto& e : s["enum"])
      if (e == *value) return *value;
    std::vector<std::string> names;
    for (const auto& e : s["enum"]) names.push_back(e.is_string() ? e.get<std::string>() : e.dump(-1, ' ', false, json::error_handler_t::replace));
    std::string msg = "unknown value " + show(*value) + ". Valid: " + join(names);
    if (value->is_string()) {
      const std::string near = closest(value->get<std::string>(), names);
      if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    }
    throw SceneError(path, msg);
  }
  if (!type_fits(s, *value)) throw SceneError(path, "expected " + expected(s) + ", got " + show(*value));
  if (value->is_object()) return resolve_object(s, *value, path);
  if (value->is_array()) {
    const std::size_t n = value->size();
    if (s.contains("minItems") && n < s["minItems"].get<std::size_t>())
      throw SceneError(path, "expected at least " + std::to_string(s["minItems"].get<std::size_t>()) + " items, got " + std::to_string(n));
    if (s.contains("maxItems") && n > s["maxItems"].get<std::size_t>())
      throw SceneError(path, "expected at most " + std::to_string(s["maxItems"].get<std::size_t>()) + " items, got " + std::to_string(n));
    json out = json::array();
    // prefixItems: a schema per position (a row of a table: [diameter, mass fraction]), then items
    const std::size_t fixed = s.contains("prefixItems") ? s["prefixItems"].size() : 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::string at = path + "[" + std::to_string(i) + "]";
      out.push_back(i < fixed             ? resolve(s["prefixItems"][i], &(*value)[i], at)
                    : s.contains("items") ? resolve(s["items"], &(*value)[i], at)
                                          : (*value)[i]);
    }
    return out;
  }
  return resolve_scalar(s, *value, path);
}

json SchemaResolver::resolve_object(const json& s, const json& value, const std::string& path) const {
  const json props = s.value("properties", json::object());
  const json additional = s.value("additionalProperties", json(true));
  json out = json::object();
  for (const auto& [key, v] : value.items()) {
    if (props.contains(key)) {
      json r = resolve(props[key], &v, child(path, key));
      if (!r.is_discarded()) out[key] = std::move(r);
    } else if (additional.is_object()) {
      out[key] = resolve(additional, &v, child(path, key));
    } else if (additional == json(false)) {
      std::vector<std::string> names;
      for (const auto& [k, unused] : props.items()) names.push_back(k);
      std::string msg = "unknown key";
      const std::string near = closest(key, names);
      if (!near.empty()) msg += "; did you mean '" + near + "'?";
      else msg += "; valid keys here: " + join(names);
      throw SceneError(child(path, key), msg);
    } else {
      out[key] = v;
    }
  }
  if (s.contains("required"))
    for (const auto& r : s["required"])
      if (!value.contains(r.get<std::string>())) throw SceneError(child(path, r.get<std::string>()), "missing (required)");
  for (const auto& [key, sub] : props.items()) {
    if (value.contains(key)) continue;
    json r = resolve(sub, nullptr, child(path, key));
    if (!r.is_discarded()) out[key] = std::move(r);
  }
  return out;
}

json SchemaResolver::resolve_scalar(const json& s, const json& value, const std::string& path) const {
  // Strings without a quantity and booleans: the type check was enough.
  if (!value.is_number() && !(value.is_string() && s.contains("x-quantity"))) return value;
  std::optional<units::Quantity> q;
  if (s.contains("x-quantity")) q = units::quantity_from_name(s["x-quantity"].get<std::string>());
  double v = 0;
  try {
    if (value.is_string()) v = units::parse(q.value_or(units::Quantity::dimensionless), value.get<std::string>());
    else v = units::parse(q.value_or(units::Quantity::dimensionless), value.get<double>());
  } catch (const units::UnitError& e) {
    throw SceneError(path, e.what());
  }
  const bool whole = has_type(types_of(s), "integer") && !has_type(types_of(s), "number");
  if (whole && v != std::floor(v)) throw SceneError(path, "expected a whole number, got " + show(value));
  // Whole numbers become counts and seeds: beyond 2^53 a double is no longer exact, and converting
  // 1e300 to a C++ integer is undefined. Each key's own maximum (the type it is read into) follows.
  if (whole && std::abs(v) > 0x1p53)
    throw SceneError(path, "expected a whole number of at most 2^53 (9.0072e+15), got " + show(value));
  const std::string what = q ? std::string(units::describe(*q)) : has_type(types_of(s), "integer") ? "a whole number" : "a number";
  // Bare numbers are SI: say so where that surprises (angles in radians, temperatures in kelvin).
  const std::string hint = !value.is_number() || !q ? ""
                           : *q == units::Quantity::angle ? " (a bare number is in radians: write \"" + show(value).substr(0, 12) + " deg\")"
                           : *q == units::Quantity::temperature ? " (a bare number is in kelvin: write \"" + show(value).substr(0, 12) + " degC\")"
                                                                : "";
  if (s.contains("minimum") && v < s["minimum"].get<double>())
    throw SceneError(path, "expected " + what + " >= " + bound(s["minimum"], q) + ", got " + show(value) + hint);
  if (s.contains("exclusiveMinimum") && v <= s["exclusiveMinimum"].get<double>())
    throw SceneError(path, "expected " + what + " > " + bound(s["exclusiveMinimum"], q) + ", got " + show(value) + hint);
  if (s.contains("maximum") && v > s["maximum"].get<double>())
    throw SceneError(path, "expected " + what + " <= " + bound(s["maximum"], q) + ", got " + show(value) + hint);
  if (s.contains("exclusiveMaximum") && v >= s["exclusiveMaximum"].get<double>())
    throw SceneError(path, "expected " + what + " < " + bound(s["exclusiveMaximum"], q) + ", got " + show(value) + hint);
  if (value.is_number_integer() && has_type(types_of(s), "integer")) return value;
  if (whole) return json(static_cast<std::int64_t>(v));  // "1e3" or 1e3 for a count: read as one
  return v;
}

}  // namespace meltsim::solver::detail
