#include <meltsim/studies/case_name.hpp>

#include <sstream>

namespace meltsim::studies {

namespace {
std::vector<std::string> split(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream s(key);
  for (std::string p; std::getline(s, p, '.');) parts.push_back(p);
  return parts;
}

std::string tail(const std::vector<std::string>& parts, std::size_t n) {
  std::string out;
  for (std::size_t i = parts.size() - std::min(n, parts.size()); i < parts.size(); ++i) out += (out.empty() ? "" : ".") + parts[i];
  return out;
}
}  // namespace

std::vector<std::string> default_labels(const std::vector<std::string>& keys) {
  std::vector<std::vector<std::string>> parts;
  for (const auto& k : keys) parts.push_back(split(k));
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    for (std::size_t n = 1;; ++n) {
      const std::string mine = tail(parts[i], n);
      bool unique = true;
      for (std::size_t j = 0; j < keys.size(); ++j) unique = unique && (j == i || tail(parts[j], n) != mine);
      if (unique || n >= parts[i].size()) {
        labels.push_back(mine);
        break;
      }
    }
  }
  return labels;
}

std::string value_text(const nlohmann::json& value) {
  const std::string raw = value.is_string() ? value.get<std::string>() : value.dump();
  std::string out;
  for (char c : raw) {
    if (c == ' ' || c == '"') continue;
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '+' || c == '-';
    out += plain ? c : '_';
  }
  return out.empty() ? "_" : out;
}

std::string case_name(const std::vector<std::string>& labels, const std::vector<nlohmann::json>& values) {
  std::string name;
  for (std::size_t k = 0; k < labels.size() && k < values.size(); ++k)
    name += (name.empty() ? "" : "_") + labels[k] + "-" + value_text(values[k]);
  return name;
}

}  // namespace meltsim::studies
