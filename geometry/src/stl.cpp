#include <meltsim/geometry/stl.hpp>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <string_view>
#include <vector>

namespace meltsim::geometry {

namespace {

constexpr std::size_t header_bytes = 80, preamble_bytes = 84, triangle_bytes = 50;

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& position,
                       const std::string& what) {
  throw StlError(file.string() + ": " + position + ": " + what);
}
std::string byte_at(std::size_t offset) { return "byte " + std::to_string(offset); }

// Byte-wise little-endian decoding: independent of the host's byte order and alignment.
std::uint32_t get_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(p[i]);
  return v;
}
void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(v >> (8 * i) & 0xff));
}
void put_f32(std::string& out, double v) { put_u32(out, std::bit_cast<std::uint32_t>(static_cast<float>(v))); }

// ASCII STL is text: control bytes (NUL in particular, present in almost every binary file as
// the attribute word or small counts) mean binary even when the header starts with "solid".
bool looks_ascii(std::string_view data) {
  if (!data.starts_with("solid")) return false;
  return std::none_of(data.begin(), data.end(), [](char c) {
    auto u = static_cast<unsigned char>(c);
    return (u < 0x20 && std::string_view("\t\n\v\f\r").find(c) == std::string_view::npos) || u == 0x7f;
  });
}

// A coordinate beyond `range` cannot be welded (TriangleMesh::weld); no real part is that large.
std::string out_of_range(double v, double range) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "coordinate %g is out of range (beyond +-%.3g, too far to weld vertices at %.3g)", v,
                range, 0x1p62 / range);
  return buf;
}

TriangleMesh parse_binary(const std::filesystem::path& file, std::string_view data, double range) {
  const std::size_t size = data.size();
  if (size < preamble_bytes)
    fail(file, byte_at(size),
         "file ends inside the " + std::to_string(preamble_bytes) + "-byte header (binary STL)");
  const std::uint64_t count = get_u32(data.data() + header_bytes);
  const std::uint64_t expected = preamble_bytes + triangle_bytes * count;
  if (count == 0) fail(file, byte_at(header_bytes), "no triangles");
  // Checked before allocating anything, so a corrupt count cannot trigger a huge allocation.
  if (expected > size && (size - preamble_bytes) % triangle_bytes != 0)
    fail(file, byte_at(size),
         "file ends inside triangle " + std::to_string((size - preamble_bytes) / triangle_bytes + 1) +
             " of " + std::to_string(count));
  if (expected != size)
    fail(file, byte_at(header_bytes),
         "header says " + std::to_string(count) + " triangles (" + std::to_string(expected) +
             " bytes), but the file has " + std::to_string(size) + " bytes");
  if (count > std::numeric_limits<std::uint32_t>::max() / 3)  // vertex indices must fit 32 bits
    fail(file, byte_at(header_bytes), "too many triangles: " + std::to_string(count));
  TriangleMesh mesh;
  mesh.vertices.reserve(3 * count);
  mesh.triangles.reserve(count);
  for (std::size_t t = 0; t < count; ++t) {
    const std::size_t at = preamble_bytes + triangle_bytes * t + 12;  // skip the stored normal
    for (std::size_t v = 0; v < 3; ++v) {
      Vec3 p;
      for (int c = 0; c < 3; ++c) {
        const std::size_t offset = at + 12 * v + 4 * c;
        p[c] = std::bit_cast<float>(get_u32(data.data() + offset));
        if (!std::isfinite(p[c]))
          fail(file, byte_at(offset), "non-finite coordinate in triangle " + std::to_string(t + 1));
        if (std::abs(p[c]) > range)
          fail(file, byte_at(offset), out_of_range(p[c], range) + " in triangle " + std::to_string(t + 1));
      }
      mesh.vertices.push_back(p);
    }
    const auto i = static_cast<std::uint32_t>(3 * t);
    mesh.triangles.push_back({i, i + 1, i + 2});
  }
  return mesh;
}

// Line-oriented: every exporter writes one keyword per line, and a line number plus the offending
// line makes a useful message.
class AsciiParser {
 public:
  AsciiParser(const std::filesystem::path& file, std::string_view data, double range)
      : file_(file), rest_(data), range_(range) {}

  TriangleMesh parse() {
    TriangleMesh mesh;
    // Several solids in one file (multi-body exports) become one mesh.
    for (next(); !eof_; next()) {
      if (!line_.starts_with("solid")) expected("solid name");
      for (next(); !eof_ && !line_.starts_with("endsolid"); next()) facet(mesh);
      if (eof_) fail(file_, at(), "file ends before 'endsolid'");
    }
    if (mesh.triangles.empty()) fail(file_, at(), "no triangles");
    return mesh;
  }

 private:
  void facet(TriangleMesh& mesh) {
    if (words_.size() != 5 || words_[0] != "facet" || words_[1] != "normal") expected("facet normal nx ny nz");
    for (int c = 0; c < 3; ++c) number(words_[2 + c], false);  // recomputed when needed, so not checked
    next();
    if (words_.size() != 2 || words_[0] != "outer" || words_[1] != "loop") expected("outer loop");
    for (int v = 0; v < 3; ++v) {
      next();
      if (!words_.empty() && (words_[0] == "endloop" || words_[0] == "endfacet"))
        fail(file_, at(), "loop has " + std::to_string(v) + " vertices, a triangle needs 3");
      if (words_.size() != 4 || words_[0] != "vertex") expected("vertex x y z");
      mesh.vertices.emplace_back(number(words_[1], true), number(words_[2], true), number(words_[3], true));
    }
    next();
    if (!words_.empty() && words_[0] == "vertex") fail(file_, at(), "loop has more than 3 vertices");
    if (words_.size() != 1 || words_[0] != "endloop") expected("endloop");
    next();
    if (words_.size() != 1 || words_[0] != "endfacet") expected("endfacet");
    if (mesh.vertices.size() > std::numeric_limits<std::uint32_t>::max()) fail(file_, at(), "too many triangles");
    const auto i = static_cast<std::uint32_t>(mesh.vertices.size() - 3);
    mesh.triangles.push_back({i, i + 1, i + 2});
  }

  // Advances to the next non-blank line; at the end sets eof_ and leaves the number on the last line.
  void next() {
    while (!rest_.empty()) {
      const std::size_t end = std::min(rest_.find('\n'), rest_.size());
      line_ = rest_.substr(0, end);
      rest_.remove_prefix(std::min(end + 1, rest_.size()));
      ++number_;
      split();
      if (!words_.empty()) return;
    }
    eof_ = true;
    line_ = {};
    words_.clear();
  }
  void split() {
    words_.clear();
    constexpr std::string_view space = " \t\r\v\f";
    for (std::size_t b = line_.find_first_not_of(space); b != std::string_view::npos;) {
      const std::size_t e = std::min(line_.find_first_of(space, b), line_.size());
      words_.push_back(line_.substr(b, e - b));
      b = line_.find_first_not_of(space, e);
    }
    // The quoted line in messages: without surrounding blanks.
    if (!words_.empty()) line_ = line_.substr(words_.front().data() - line_.data(),
                                              words_.back().data() + words_.back().size() - words_.front().data());
  }
  std::string at() const { return "line " + std::to_string(number_); }
  [[noreturn]] void expected(const std::string& what) const {
    fail(file_, at(), "expected '" + what + "', got " + (eof_ ? "end of file" : "'" + std::string(line_) + "'"));
  }
  double number(std::string_view word, bool finite) const {
    if (word.size() > 1 && word[0] == '+') word.remove_prefix(1);  // from_chars rejects a leading '+'
    double v = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc{} || end != word.data() + word.size())
      fail(file_, at(), "bad number '" + std::string(word) + "' in '" + std::string(line_) + "'");
    if (finite && !std::isfinite(v)) fail(file_, at(), "non-finite coordinate '" + std::string(word) + "'");
    if (finite && std::abs(v) > range_) fail(file_, at(), out_of_range(v, range_));
    return v;
  }

  const std::filesystem::path& file_;
  std::string_view rest_, line_;
  std::vector<std::string_view> words_;
  std::size_t number_ = 0;
  bool eof_ = false;
  double range_;
};

std::string encode_binary(const TriangleMesh& mesh, const std::string& solid_name) {
  std::string out;
  out.reserve(preamble_bytes + triangle_bytes * mesh.size());
  // Never "solid..." in a binary header: other readers take that for ASCII.
  std::string header = "binary STL " + solid_name;
  header.resize(header_bytes, '\0');
  out += header;
  put_u32(out, static_cast<std::uint32_t>(mesh.size()));
  for (std::size_t t = 0; t < mesh.size(); ++t) {
    const Vec3 n = mesh.normal(t);
    for (int c = 0; c < 3; ++c) put_f32(out, n[c]);
    for (auto v : mesh.triangles[t])
      for (int c = 0; c < 3; ++c) put_f32(out, mesh.vertices[v][c]);
    out.append(2, '\0');  // attribute byte count
  }
  return out;
}

std::string encode_ascii(const TriangleMesh& mesh, const std::string& solid_name) {
  // One word, or the name would spill into the next keyword for some readers.
  std::string name = solid_name;
  std::replace_if(name.begin(), name.end(), [](unsigned char c) { return c <= ' ' || c == 0x7f; }, '_');
  const std::string solid = name.empty() ? "solid" : "solid " + name;
  std::string out = solid + "\n";
  // Shortest round-trip form: lossless, locale-independent and deterministic.
  auto put = [&out](const Vec3& p) {
    for (int c = 0; c < 3; ++c) {
      char buffer[32];
      const auto r = std::to_chars(buffer, buffer + sizeof buffer, p[c] == 0 ? 0.0 : p[c]);  // no "-0"
      out += ' ';
      out.append(buffer, r.ptr);
    }
    out += '\n';
  };
  for (std::size_t t = 0; t < mesh.size(); ++t) {
    out += "  facet normal";
    put(mesh.normal(t));
    out += "    outer loop\n";
    for (auto v : mesh.triangles[t]) {
      out += "      vertex";
      put(mesh.vertices[v]);
    }
    out += "    endloop\n  endfacet\n";
  }
  out += "end" + solid + "\n";
  return out;
}

}  // namespace

TriangleMesh read_stl(const std::filesystem::path& file, double weld_tolerance) {
  std::ifstream in(file, std::ios::binary);
  std::error_code ec;
  if (!in) fail(file, byte_at(0), std::filesystem::exists(file, ec) ? "cannot open file" : "file not found");
  const std::string data{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) fail(file, byte_at(data.size()), "read error");
  return parse_stl(data, file, weld_tolerance);
}

TriangleMesh parse_stl(std::string_view data, const std::filesystem::path& file, double weld_tolerance) {
  if (data.empty()) fail(file, byte_at(0), "file is empty");

  // Size first: many binary files start with "solid" too, but an ASCII file matching
  // 84 + 50 n bytes exactly with n in bytes 80..83 does not happen in practice.
  const bool binary_size = data.size() >= preamble_bytes &&
      preamble_bytes + triangle_bytes * std::uint64_t(get_u32(data.data() + header_bytes)) == data.size();
  const bool ascii = !binary_size && looks_ascii(data);
  const double range = weld_range(weld_tolerance);
  TriangleMesh mesh = ascii ? AsciiParser(file, data, range).parse() : parse_binary(file, data, range);
  const std::size_t triangles = mesh.size();
  mesh.weld(weld_tolerance);
  if (mesh.triangles.empty())
    fail(file, ascii ? "line 1" : byte_at(preamble_bytes),
         "all " + std::to_string(triangles) + " triangles are degenerate");
  return mesh;
}

void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh, StlFormat format,
               const std::string& solid_name) {
  if (mesh.size() > std::numeric_limits<std::uint32_t>::max())
    throw std::runtime_error(file.string() + ": too many triangles for STL");
  const std::string data = format == StlFormat::binary ? encode_binary(mesh, solid_name)
                                                       : encode_ascii(mesh, solid_name);
  // Readers never see a half-written file: write beside it, then rename (atomic on POSIX).
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  auto give_up = [&](const std::string& why) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(file.string() + ": cannot write STL (" + why + ")");
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) give_up("cannot create " + tmp.string());
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    out.close();
    if (!out) give_up("write error on " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) give_up("rename " + tmp.string() + ": " + ec.message());
}

}  // namespace meltsim::geometry
