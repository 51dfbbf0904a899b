#pragma once
// Case folder names from parameter values: "grooves-8_rpm-2" (label-value, joined by '_').
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace meltsim::studies {

// Default labels for key paths: the shortest tail of each path that no other path shares
// ("geometry.ring.rpm" -> "rpm"; ring.temperature and stamp.temperature keep one more part).
std::vector<std::string> default_labels(const std::vector<std::string>& keys);

// A value as a file-name part: numbers as written, units without the space ("2 rpm" -> "2rpm"),
// anything but letters, digits, '.', '+' and '-' replaced by '_'.
std::string value_text(const nlohmann::json& value);

std::string case_name(const std::vector<std::string>& labels, const std::vector<nlohmann::json>& values);

}  // namespace meltsim::studies
