#include <meltsim/studies/case_name.hpp>
#include <meltsim/studies/study.hpp>

#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/scene_geometry.hpp>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

namespace meltsim::studies {

using nlohmann::json;
using ordered = nlohmann::ordered_json;  // the grid's keys in the order the file gives them

namespace {

ordered read_study_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw StudyError(file.string() + ": cannot open the study file");
  try {
    return ordered::parse(in);
  } catch (const ordered::parse_error& e) {
    throw StudyError(file.string() + ": invalid JSON (byte " + std::to_string(e.byte) + ")");
  }
}

json plain(const ordered& v) { return json::parse(v.dump()); }

std::string assignment(const std::string& key, const json& value) { return key + "=" + value.dump(); }

// "grid" or "zip": key path -> non-empty list of values.
std::vector<Parameter> read_parameters(const ordered& section, const std::string& where, const std::string& origin) {
  if (!section.is_object()) throw StudyError(origin + ": " + where + ": expected an object of key paths and value lists");
  std::vector<Parameter> out;
  for (const auto& [key, values] : section.items()) {
    const std::string at = origin + ": " + where + "." + key;
    if (key.empty()) throw StudyError(origin + ": " + where + ": empty key path");
    if (!values.is_array()) throw StudyError(at + ": expected a list of values");
    if (values.empty()) throw StudyError(at + ": empty list of values");
    Parameter p{key, "", {}};
    for (const auto& v : values) p.values.push_back(plain(v));
    out.push_back(std::move(p));
  }
  return out;
}

// A material given as a file, or an STL part, made absolute against the base scene's folder.
void anchor(json& value, const std::filesystem::path& dir) {
  if (!value.is_string()) return;
  const std::filesystem::path p = value.get<std::string>();
  if (p.is_relative()) value = (dir / p).lexically_normal().string();
}

bool is_json_file(const json& v) {
  if (!v.is_string()) return false;
  const auto s = v.get<std::string>();
  return s.size() > 5 && s.substr(s.size() - 5) == ".json";
}

}  // namespace

Study load_study(const std::filesystem::path& path) {
  Study study;
  study.file = std::filesystem::absolute(path).lexically_normal();
  const std::string origin = path.string();
  const ordered doc = read_study_file(path);
  if (!doc.is_object()) throw StudyError(origin + ": a study must be a JSON object");
  static const std::set<std::string> known{"name", "description", "scene", "set", "grid", "zip", "labels"};
  for (const auto& [key, v] : doc.items())
    if (!known.count(key))
      throw StudyError(origin + ": " + key + ": unknown key (valid: name, description, scene, set, grid, zip, labels)");
  if (!doc.contains("scene") || !doc["scene"].is_string())
    throw StudyError(origin + ": scene: expected the base scene's file name (relative to the study file)");
  study.base_scene = (study.file.parent_path() / doc["scene"].get<std::string>()).lexically_normal();
  study.name = doc.value("name", path.stem().string());

  if (doc.contains("set")) {
    if (!doc["set"].is_object()) throw StudyError(origin + ": set: expected an object of key paths and values");
    for (const auto& [key, v] : doc["set"].items()) study.fixed.push_back(assignment(key, plain(v)));
  }
  std::vector<Parameter> grid, zip;
  if (doc.contains("grid")) grid = read_parameters(doc["grid"], "grid", origin);
  if (doc.contains("zip")) zip = read_parameters(doc["zip"], "zip", origin);
  if (grid.empty() && zip.empty()) throw StudyError(origin + ": grid: nothing to vary (give grid or zip, or both)");
  for (const auto& z : zip)
    if (z.values.size() != zip.front().values.size())
      throw StudyError(origin + ": zip." + z.key + ": " + std::to_string(z.values.size()) +
                       (z.values.size() == 1 ? " value" : " values") + ", but zip." +
                       zip.front().key + " has " + std::to_string(zip.front().values.size()) +
                       " (zip lists pair up: give them the same length)");
  study.parameters = grid;
  study.parameters.insert(study.parameters.end(), zip.begin(), zip.end());
  std::set<std::string> seen;
  for (const auto& p : study.parameters)
    if (!seen.insert(p.key).second) throw StudyError(origin + ": " + p.key + ": varied twice (in grid and zip)");

  std::vector<std::string> keys;
  for (const auto& p : study.parameters) keys.push_back(p.key);
  auto labels = default_labels(keys);
  if (doc.contains("labels")) {
    if (!doc["labels"].is_object()) throw StudyError(origin + ": labels: expected an object of key paths and names");
    for (const auto& [key, label] : doc["labels"].items()) {
      const auto it = std::find(keys.begin(), keys.end(), key);
      if (it == keys.end()) throw StudyError(origin + ": labels." + key + ": not a varied key");
      if (!label.is_string() || label.get<std::string>().empty()) throw StudyError(origin + ": labels." + key + ": expected a name");
      labels[std::size_t(it - keys.begin())] = label.get<std::string>();
    }
  }
  for (std::size_t k = 0; k < keys.size(); ++k) study.parameters[k].label = labels[k];

  // The product of the grid axes and the zip axis, the first grid key slowest.
  std::vector<std::size_t> sizes;
  for (const auto& p : grid) sizes.push_back(p.values.size());
  if (!zip.empty()) sizes.push_back(zip.front().values.size());
  std::size_t count = 1;
  for (auto s : sizes) count *= s;
  std::map<std::string, std::size_t> names;
  for (std::size_t i = 0; i < count; ++i) {
    Case c;
    c.index = i;
    std::size_t rest = i;
    std::vector<std::size_t> at(sizes.size());
    for (std::size_t a = sizes.size(); a-- > 0;) at[a] = rest % sizes[a], rest /= sizes[a];
    for (std::size_t k = 0; k < study.parameters.size(); ++k)
      c.values.push_back(study.parameters[k].values[at[std::min(k, sizes.size() - 1)]]);
    c.name = case_name(labels, c.values);
    c.overrides = study.fixed;
    for (std::size_t k = 0; k < keys.size(); ++k) c.overrides.push_back(assignment(keys[k], c.values[k]));
    if (const auto [it, fresh] = names.emplace(c.name, i); !fresh)
      throw StudyError(origin + ": cases " + std::to_string(it->second) + " and " + std::to_string(i) +
                       " get the same folder name '" + c.name + "' (values that differ only in spaces or signs?)");
    study.cases.push_back(std::move(c));
  }
  return study;
}

json case_scene(const Study& study, const Case& c) {
  std::ifstream in(study.base_scene);
  if (!in) throw StudyError(study.base_scene.string() + ": cannot open the base scene");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    throw StudyError(study.base_scene.string() + ": invalid JSON (byte " + std::to_string(e.byte) + ")");
  }
  try {
    for (const auto& o : c.overrides) solver::apply_override(doc, o);
  } catch (const solver::SceneError& e) {
    throw StudyError(study.file.filename().string() + ": case " + c.name + ": " + e.what());
  }
  const auto dir = study.base_scene.parent_path();
  if (doc.is_object() && doc.contains("material")) {
    json& m = doc["material"];
    if (is_json_file(m)) anchor(m, dir);
    if (m.is_object() && m.contains("base") && is_json_file(m["base"])) anchor(m["base"], dir);
  }
  if (doc.is_object() && doc.contains("geometry") && doc["geometry"].is_object() && doc["geometry"].contains("parts") &&
      doc["geometry"]["parts"].is_array())
    for (auto& part : doc["geometry"]["parts"])
      if (part.is_object() && part.contains("file")) anchor(part["file"], dir);
  return doc;
}

void validate_cases(const Study& study) {
  std::set<std::string> varied;
  for (const auto& p : study.parameters) varied.insert(p.key);
  for (const auto& c : study.cases) {
    try {
      solver::Scene scene = solver::resolve_scene(case_scene(study, c), study.base_scene.parent_path());
      scene.file = study.base_scene;
      solver::geometry_spec(scene);
    } catch (const solver::SceneError& e) {
      // A problem with a varied key names the case; anything else is the base scene's (or `set`'s).
      bool in_varied = false;
      for (const auto& k : varied)
        in_varied = in_varied || e.key == k || e.key.rfind(k + ".", 0) == 0 || k.rfind(e.key + ".", 0) == 0;
      if (in_varied) throw StudyError(study.file.filename().string() + ": case " + c.name + ": " + e.what());
      throw StudyError(study.base_scene.filename().string() + ": " + e.what() + " (the base scene of " +
                       study.file.filename().string() + (study.fixed.empty() ? "" : ", with its set") + ")");
    }
  }
}

json study_record(const Study& study) {
  json r = {{"name", study.name}, {"study_file", study.file.string()}, {"base_scene", study.base_scene.string()},
            {"set", study.fixed}, {"parameters", json::array()}, {"cases", json::array()}};
  for (const auto& p : study.parameters) r["parameters"].push_back({{"key", p.key}, {"label", p.label}, {"values", p.values}});
  for (const auto& c : study.cases) r["cases"].push_back({{"index", c.index}, {"name", c.name}, {"values", c.values}});
  return r;
}

}  // namespace meltsim::studies
