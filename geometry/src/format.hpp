#pragma once
// Private: numbers with units for parameter error messages ("5.5 mm", "30 deg").
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

namespace meltsim::geometry::fmt_detail {

inline std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}
inline std::string mm(double metres) { return num(metres * 1e3) + " mm"; }
inline std::string deg(double radians) { return num(radians * 180.0 / std::numbers::pi) + " deg"; }

}  // namespace meltsim::geometry::fmt_detail
