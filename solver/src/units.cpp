#include <meltsim/solver/units.hpp>

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace meltsim::units {

namespace {
constexpr double pi = std::numbers::pi;
constexpr double rpm = 2 * pi / 60;  // rad/s

// Exponents over the base dimensions (kg, m, s, K, rad). Angle is a dimension of its own so that
// a rotational speed (rad/s) is not mistaken for a frequency (1/s).
struct Dim {
  std::array<int, 5> e{};
  friend bool operator==(const Dim&, const Dim&) = default;
};
constexpr Dim dim(int kg, int m, int s, int K, int rad) { return {{kg, m, s, K, rad}}; }

// A unit: the factor from it to SI, and its dimension.
struct Unit {
  double factor = 1;
  Dim dim;
};

Unit power(Unit u, int n) {
  for (int& x : u.dim.e) x *= n;
  return {std::pow(u.factor, n), u.dim};
}

Unit operator*(Unit a, const Unit& b) {
  for (std::size_t i = 0; i < a.dim.e.size(); ++i) a.dim.e[i] += b.dim.e[i];
  return {a.factor * b.factor, a.dim};
}

Unit operator/(const Unit& a, const Unit& b) { return a * power(b, -1); }

struct QuantityInfo {
  std::string_view name, description, canonical;
  Dim dim;
};

// Indexed by Quantity: same order as the enum.
constexpr std::array<QuantityInfo, 24> quantities{{
    {"dimensionless", "a dimensionless number", "1", dim(0, 0, 0, 0, 0)},
    {"length", "a length", "m", dim(0, 1, 0, 0, 0)},
    {"area", "an area", "m^2", dim(0, 2, 0, 0, 0)},
    {"volume", "a volume", "m^3", dim(0, 3, 0, 0, 0)},
    {"mass", "a mass", "kg", dim(1, 0, 0, 0, 0)},
    {"time", "a time", "s", dim(0, 0, 1, 0, 0)},
    {"temperature", "a temperature", "K", dim(0, 0, 0, 1, 0)},
    {"temperature_difference", "a temperature difference", "K", dim(0, 0, 0, 1, 0)},
    {"angle", "an angle", "rad", dim(0, 0, 0, 0, 1)},
    {"rotational_speed", "a rotational speed", "rpm", dim(0, 0, -1, 0, 1)},
    {"velocity", "a velocity", "m/s", dim(0, 1, -1, 0, 0)},
    {"acceleration", "an acceleration", "m/s^2", dim(0, 1, -2, 0, 0)},
    {"force", "a force", "N", dim(1, 1, -2, 0, 0)},
    {"pressure", "a pressure", "Pa", dim(1, -1, -2, 0, 0)},
    {"density", "a density", "kg/m^3", dim(1, -3, 0, 0, 0)},
    {"energy", "an energy", "J", dim(1, 2, -2, 0, 0)},
    {"power", "a power", "W", dim(1, 2, -3, 0, 0)},
    {"specific_energy", "a specific energy", "J/kg", dim(0, 2, -2, 0, 0)},
    {"specific_heat", "a specific heat", "J/(kg K)", dim(0, 2, -2, -1, 0)},
    {"thermal_conductivity", "a thermal conductivity", "W/(m K)", dim(1, 1, -3, -1, 0)},
    {"heat_transfer_coefficient", "a heat transfer coefficient", "W/(m^2 K)", dim(1, 0, -3, -1, 0)},
    {"viscosity", "a viscosity", "Pa s", dim(1, -1, -1, 0, 0)},
    {"surface_tension", "a surface tension", "N/m", dim(1, 0, -2, 0, 0)},
    {"frequency", "a frequency", "Hz", dim(0, 0, -1, 0, 0)},
}};
static_assert(quantities.size() == static_cast<std::size_t>(Quantity::frequency) + 1);

const QuantityInfo& info(Quantity q) { return quantities[static_cast<std::size_t>(q)]; }

struct Symbol {
  std::string_view name;
  Unit unit;
  bool prefixable;
};

// Temperature symbols here are differences; absolute scales are handled in parse().
constexpr std::array symbols{
    Symbol{"m", {1, dim(0, 1, 0, 0, 0)}, true},
    Symbol{"in", {0.0254, dim(0, 1, 0, 0, 0)}, false},
    Symbol{"L", {1e-3, dim(0, 3, 0, 0, 0)}, true},
    Symbol{"l", {1e-3, dim(0, 3, 0, 0, 0)}, true},
    Symbol{"g", {1e-3, dim(1, 0, 0, 0, 0)}, true},
    Symbol{"s", {1, dim(0, 0, 1, 0, 0)}, true},
    Symbol{"min", {60, dim(0, 0, 1, 0, 0)}, false},
    Symbol{"h", {3600, dim(0, 0, 1, 0, 0)}, false},
    Symbol{"Hz", {1, dim(0, 0, -1, 0, 0)}, true},
    Symbol{"K", {1, dim(0, 0, 0, 1, 0)}, false},
    Symbol{"degC", {1, dim(0, 0, 0, 1, 0)}, false},
    Symbol{"°C", {1, dim(0, 0, 0, 1, 0)}, false},
    Symbol{"degF", {5.0 / 9.0, dim(0, 0, 0, 1, 0)}, false},
    Symbol{"°F", {5.0 / 9.0, dim(0, 0, 0, 1, 0)}, false},
    Symbol{"rad", {1, dim(0, 0, 0, 0, 1)}, true},
    Symbol{"deg", {pi / 180, dim(0, 0, 0, 0, 1)}, false},
    Symbol{"°", {pi / 180, dim(0, 0, 0, 0, 1)}, false},
    Symbol{"rev", {2 * pi, dim(0, 0, 0, 0, 1)}, false},
    Symbol{"rpm", {rpm, dim(0, 0, -1, 0, 1)}, false},
    Symbol{"N", {1, dim(1, 1, -2, 0, 0)}, true},
    Symbol{"Pa", {1, dim(1, -1, -2, 0, 0)}, true},
    Symbol{"bar", {1e5, dim(1, -1, -2, 0, 0)}, true},
    Symbol{"J", {1, dim(1, 2, -2, 0, 0)}, true},
    Symbol{"W", {1, dim(1, 2, -3, 0, 0)}, true},
};

struct Prefix {
  std::string_view name;
  double factor;
};
// Micro is accepted as "u", the micro sign U+00B5 and the Greek mu U+03BC (keyboards differ).
constexpr std::array<Prefix, 9> prefixes{{{"n", 1e-9},
                                          {"u", 1e-6},
                                          {"µ", 1e-6},
                                          {"μ", 1e-6},
                                          {"m", 1e-3},
                                          {"c", 1e-2},
                                          {"k", 1e3},
                                          {"M", 1e6},
                                          {"G", 1e9}}};

std::optional<Unit> lookup(std::string_view name) {
  // Whole symbols first: one is never split into prefix + symbol ("min" is a minute, not m·in).
  for (const Symbol& s : symbols)
    if (s.name == name) return s.unit;
  for (const Prefix& p : prefixes) {
    if (!name.starts_with(p.name)) continue;
    for (const Symbol& s : symbols)
      if (s.prefixable && s.name == name.substr(p.name.size()))
        return Unit{p.factor * s.unit.factor, s.unit.dim};
  }
  return std::nullopt;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::string quoted(std::string_view s) { return "\"" + std::string(s) + "\""; }

// "kg m^-1 s^-2"
std::string to_string(const Dim& d) {
  static constexpr std::array<std::string_view, 5> base{"kg", "m", "s", "K", "rad"};
  std::string out;
  for (std::size_t i = 0; i < base.size(); ++i) {
    if (d.e[i] == 0) continue;
    if (!out.empty()) out += ' ';
    out += base[i];
    if (d.e[i] != 1) out += "^" + std::to_string(d.e[i]);
  }
  return out;
}

// "a mass", or the bare dimension when no quantity has it.
std::string what_is(const Dim& d) {
  for (const QuantityInfo& q : quantities)
    if (q.dim == d) return std::string(q.description);
  return to_string(d);
}

// Recursive descent over
//   expression := ["/"] factor { ("*" | "·" | "/" | juxtaposition) factor }
//   factor     := atom [ "^" integer ]
//   atom       := "(" expression ")" | "1" | symbol [digits]
// Following ISO 80000-1, a "/" must be the last operator of its level: "J/kg K" and "m/s/s" are
// rejected rather than guessed at; write "J/(kg K)".
class UnitParser {
 public:
  UnitParser(std::string_view unit, std::string_view text) : s_(unit), text_(text) {}

  Unit parse() {
    const Unit u = expression();
    if (pos_ < s_.size()) malformed("unmatched \")\"");
    return u;
  }

 private:
  std::string_view s_;     // the unit expression
  std::string_view text_;  // the whole text, for messages
  std::size_t pos_ = 0;

  [[noreturn]] void malformed(std::string_view why) const {
    throw UnitError("malformed unit " + quoted(s_) + " in " + quoted(text_) + " (" +
                    std::string(why) + ")");
  }

  bool done() const { return pos_ >= s_.size(); }
  bool accept(std::string_view token) {
    if (!s_.substr(pos_).starts_with(token)) return false;
    pos_ += token.size();
    return true;
  }
  void skip_spaces() {
    while (!done() && is_space(s_[pos_])) ++pos_;
  }
  bool at_delimiter() const {
    static constexpr std::string_view delimiters = " \t\r\n*/()^+-0123456789";
    return delimiters.find(s_[pos_]) != std::string_view::npos || s_.substr(pos_).starts_with("·");
  }

  Unit expression() {
    Unit u;
    bool after_division = false;
    skip_spaces();
    if (!s_.substr(pos_).starts_with("/")) u = factor();  // "/s" alone reads as "1/s"
    for (;;) {
      skip_spaces();
      if (done() || s_[pos_] == ')') return u;
      const bool divide = accept("/");
      if (!divide && !accept("*")) accept("·");  // otherwise juxtaposition: a product
      if (after_division)
        throw UnitError("ambiguous unit " + quoted(s_) + " in " + quoted(text_) +
                        " (put what follows \"/\" in parentheses, e.g. \"J/(kg K)\")");
      skip_spaces();
      const Unit f = factor();
      u = divide ? u / f : u * f;
      after_division = divide;
    }
  }

  Unit factor() {
    const Unit u = atom();
    const std::size_t before = pos_;
    skip_spaces();
    if (!accept("^")) {
      pos_ = before;
      return u;
    }
    skip_spaces();
    int sign = 1;
    if (accept("-"))
      sign = -1;
    else
      accept("+");
    return power(u, sign * integer());
  }

  Unit atom() {
    if (accept("(")) {
      const Unit u = expression();
      if (!accept(")")) malformed("missing \")\"");
      return u;
    }
    if (accept("1")) return {};
    const std::size_t start = pos_;
    while (!done() && !at_delimiter()) ++pos_;
    const std::string_view name = s_.substr(start, pos_ - start);
    if (name.empty()) malformed("expected a unit");
    const std::optional<Unit> u = lookup(name);
    if (!u) throw UnitError("unknown unit " + quoted(name) + " in " + quoted(text_));
    return !done() && is_digit(s_[pos_]) ? power(*u, integer()) : *u;  // "m3"
  }

  int integer() {
    int n = 0;
    const char* first = s_.data() + pos_;
    const auto [end, ec] = std::from_chars(first, s_.data() + s_.size(), n);
    // Bounded so that nested powers cannot overflow the dimension exponents.
    if (done() || !is_digit(*first) || ec != std::errc() || n > 99)
      malformed("expected an integer exponent");
    pos_ += end - first;
    return n;
  }
};

// A value in `unit` -> K, when `unit` is an absolute scale: T = (value + offset) * scale.
double absolute_temperature(double value, std::string_view unit, std::string_view text) {
  struct Scale {
    std::string_view name;
    double offset, scale;
  };
  static constexpr std::array<Scale, 5> scales{{{"K", 0, 1},
                                                {"degC", 273.15, 1},
                                                {"°C", 273.15, 1},
                                                {"degF", 459.67, 5.0 / 9.0},
                                                {"°F", 459.67, 5.0 / 9.0}}};
  for (const Scale& s : scales)
    if (s.name == unit) return (value + s.offset) * s.scale;
  throw UnitError(quoted(text) + " is not an absolute temperature (use K, degC or degF)");
}
}  // namespace

double parse(Quantity q, const std::string& text) {
  const std::string_view t = trim(text);
  const QuantityInfo& want = info(q);

  // The number. from_chars is locale independent but rejects a leading '+'.
  const char* first = t.data();
  const char* const last = t.data() + t.size();
  if (t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+') ++first;
  double value = 0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::invalid_argument) {
    const bool bare = q == Quantity::dimensionless;
    throw UnitError(std::string(bare ? "expected a number" : "expected a number with a unit") +
                    ", got " + quoted(t));
  }
  if (ec == std::errc::result_out_of_range) {
    const std::string_view number(first, end - first);
    const bool underflow = number.find("e-") != number.npos || number.find("E-") != number.npos;
    throw UnitError(quoted(t) +
                    (underflow ? " is too small to represent" : " is not a finite number"));
  }
  if (!std::isfinite(value)) throw UnitError(quoted(t) + " is not a finite number");
  if (end != last && (*end == '.' || *end == ','))
    throw UnitError("malformed number in " + quoted(t));

  // The unit.
  const std::string_view unit = trim(std::string_view(end, last - end));
  if (unit.empty()) {
    if (q == Quantity::dimensionless) return value;
    throw UnitError(quoted(t) + " has no unit: give " + std::string(want.description) + ", e.g. " +
                    quoted(std::string(t) + " " + std::string(want.canonical)));
  }
  const Unit u = UnitParser(unit, t).parse();
  if (u.dim != want.dim) {
    const bool hz_for_rpm =
        q == Quantity::rotational_speed && u.dim == info(Quantity::frequency).dim;
    throw UnitError(quoted(t) + " is " + what_is(u.dim) + ", not " + std::string(want.description) +
                    (hz_for_rpm ? " (use rpm, rev/s or rad/s)" : ""));
  }
  if (q == Quantity::temperature) return absolute_temperature(value, unit, t);
  return q == Quantity::rotational_speed ? value * u.factor / rpm : value * u.factor;
}

double parse(Quantity, double bare_number) {
  if (std::isfinite(bare_number)) return bare_number;
  const char* shown = std::isnan(bare_number) ? "nan" : bare_number > 0 ? "inf" : "-inf";
  throw UnitError(std::string(shown) + " is not a finite number");
}

std::string_view describe(Quantity q) { return info(q).description; }

std::string_view canonical_unit(Quantity q) { return info(q).canonical; }

std::optional<Quantity> quantity_from_name(std::string_view name) {
  for (std::size_t i = 0; i < quantities.size(); ++i)
    if (quantities[i].name == name) return static_cast<Quantity>(i);
  return std::nullopt;
}

}  // namespace meltsim::units
