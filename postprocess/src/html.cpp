#include <meltsim/postprocess/html.hpp>

#include <fstream>
#include <sstream>

namespace meltsim::postprocess {

std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned b0 = (unsigned char)bytes[i], b1 = i + 1 < bytes.size() ? (unsigned char)bytes[i + 1] : 0,
                   b2 = i + 2 < bytes.size() ? (unsigned char)bytes[i + 2] : 0;
    const unsigned v = b0 << 16 | b1 << 8 | b2;
    out += table[v >> 18 & 63], out += table[v >> 12 & 63];
    out += i + 1 < bytes.size() ? table[v >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

}  // namespace meltsim::postprocess
