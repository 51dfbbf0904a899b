#pragma once
// Small helpers for the self-contained HTML reports.
#include <filesystem>
#include <string>

namespace meltsim::postprocess {

std::string html_escape(const std::string& text);
std::string base64(const std::string& bytes);
std::string read_bytes(const std::filesystem::path& file);  // empty when unreadable

}  // namespace meltsim::postprocess
