#include <meltsim/solver/units.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace {
using meltsim::units::Quantity;
using meltsim::units::UnitError;
namespace units = meltsim::units;
constexpr double pi = std::numbers::pi;

struct Case {
  Quantity q;
  std::string text;
  double expected;  // in the canonical unit, computed by hand
};

void expect_values(const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    double got = 0;
    ASSERT_NO_THROW(got = units::parse(c.q, c.text));
    EXPECT_NEAR(got, c.expected, 1e-12 * std::abs(c.expected));
  }
}

std::string error_of(Quantity q, const std::string& text) {
  try {
    units::parse(q, text);
  } catch (const UnitError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(UnitsConversion, LengthAreaVolume) {
  expect_values({
      {Quantity::length, "2 m", 2},
      {Quantity::length, "5.5 mm", 0.0055},
      {Quantity::length, "3 cm", 0.03},
      {Quantity::length, "250 um", 250e-6},
      {Quantity::length, "250 µm", 250e-6},  // micro sign U+00B5
      {Quantity::length, "250 μm", 250e-6},  // Greek mu U+03BC
      {Quantity::length, "2 in", 0.0508},
      {Quantity::area, "12 mm2", 12e-6},
      {Quantity::area, "12 mm^2", 12e-6},
      {Quantity::area, "3 m^2", 3},
      {Quantity::volume, "500 mm3", 5e-7},
      {Quantity::volume, "2 L", 2e-3},
      {Quantity::volume, "250 ml", 2.5e-4},
      {Quantity::volume, "1 cm3", 1e-6},
  });
}

TEST(UnitsConversion, MassTimeFrequency) {
  expect_values({
      {Quantity::mass, "5 g", 0.005},
      {Quantity::mass, "20 mg", 2e-5},
      {Quantity::mass, "1.5 kg", 1.5},
      {Quantity::time, "2 s", 2},
      {Quantity::time, "15 ms", 0.015},
      {Quantity::time, "40 us", 4e-5},
      {Quantity::time, "3 min", 180},
      {Quantity::time, "1.5 h", 5400},
      {Quantity::frequency, "50 Hz", 50},
      {Quantity::frequency, "50 1/s", 50},
      {Quantity::frequency, "2 kHz", 2000},
  });
}

TEST(UnitsConversion, Mechanics) {
  expect_values({
      {Quantity::velocity, "1.5 m/s", 1.5},
      {Quantity::velocity, "20 mm/s", 0.02},
      {Quantity::acceleration, "9.81 m/s^2", 9.81},
      {Quantity::acceleration, "9.81 m/s2", 9.81},
      {Quantity::force, "3 N", 3},
      {Quantity::force, "2.5 kN", 2500},
      {Quantity::pressure, "101325 Pa", 101325},
      {Quantity::pressure, "5 kPa", 5000},
      {Quantity::pressure, "1.2 MPa", 1.2e6},
      {Quantity::pressure, "2 GPa", 2e9},
      {Quantity::pressure, "1.5 bar", 1.5e5},
      {Quantity::density, "950 kg/m3", 950},
      {Quantity::density, "950 kg/m^3", 950},
      {Quantity::density, "0.95 g/cm3", 950},
      {Quantity::energy, "5 J", 5},
      {Quantity::energy, "2 kJ", 2000},
      {Quantity::energy, "3 N m", 3},
      {Quantity::power, "100 W", 100},
      {Quantity::power, "1.5 kW", 1500},
      {Quantity::viscosity, "300 Pa s", 300},
      {Quantity::viscosity, "300 Pa*s", 300},
      {Quantity::viscosity, "500 mPa s", 0.5},
      {Quantity::surface_tension, "0.03 N/m", 0.03},
      {Quantity::surface_tension, "30 mN/m", 0.03},
  });
}

TEST(UnitsConversion, Thermal) {
  expect_values({
      {Quantity::specific_energy, "2000 J/kg", 2000},
      {Quantity::specific_energy, "250 kJ/kg", 250000},
      {Quantity::specific_energy, "2.1 J/g", 2100},
      {Quantity::specific_heat, "1800 J/(kg K)", 1800},
      {Quantity::specific_heat, "1.8 kJ/(kg K)", 1800},
      {Quantity::thermal_conductivity, "0.2 W/(m K)", 0.2},
      {Quantity::thermal_conductivity, "0.2 W/(m·K)", 0.2},
      {Quantity::thermal_conductivity, "0.2 W/(m*K)", 0.2},
      {Quantity::heat_transfer_coefficient, "50 W/(m2 K)", 50},
      {Quantity::heat_transfer_coefficient, "50 W/(m^2 K)", 50},
  });
}

TEST(UnitsConversion, NumberForms) {
  expect_values({
      {Quantity::length, "5e-6 m", 5e-6},
      {Quantity::length, "-3 m", -3},
      {Quantity::length, "+2 m", 2},
      {Quantity::length, ".5 m", 0.5},
      {Quantity::length, "5. m", 5},
      {Quantity::length, "1.0E3 mm", 1},
      {Quantity::length, "1e3mm", 1},
  });
}

TEST(UnitsTemperature, AbsoluteScalesHaveOffsets) {
  expect_values({
      {Quantity::temperature, "300 K", 300},
      {Quantity::temperature, "200 degC", 473.15},
      {Quantity::temperature, "200 °C", 473.15},
      {Quantity::temperature, "-273.15 degC", 0},
      {Quantity::temperature, "32 degF", 273.15},
      {Quantity::temperature, "212 degF", 373.15},
      {Quantity::temperature, "-40 degF", 233.15},
  });
}

TEST(UnitsTemperature, DifferencesHaveNoOffset) {
  expect_values({
      {Quantity::temperature_difference, "10 K", 10},
      {Quantity::temperature_difference, "10 degC", 10},
      {Quantity::temperature_difference, "10 °C", 10},
      {Quantity::temperature_difference, "9 degF", 5},
      {Quantity::specific_heat, "1.8 kJ/(kg degC)", 1800},
      {Quantity::thermal_conductivity, "0.2 W/(m °C)", 0.2},
  });
}

TEST(UnitsTemperature, AbsoluteNeedsAPlainScale) {
  EXPECT_EQ(error_of(Quantity::temperature, "300 K^1"),
            "\"300 K^1\" is not an absolute temperature (use K, degC or degF)");
  EXPECT_EQ(error_of(Quantity::temperature, "300 degC m/m"),
            "\"300 degC m/m\" is not an absolute temperature (use K, degC or degF)");
  EXPECT_EQ(error_of(Quantity::temperature, "300 J"), "\"300 J\" is an energy, not a temperature");
  EXPECT_EQ(error_of(Quantity::temperature, "5 mK"), "unknown unit \"mK\" in \"5 mK\"");
}

TEST(UnitsAngle, AnglesAreRadians) {
  expect_values({
      {Quantity::angle, "1.5 rad", 1.5},
      {Quantity::angle, "90 deg", pi / 2},
      {Quantity::angle, "90 °", pi / 2},
      {Quantity::angle, "90°", pi / 2},
      {Quantity::angle, "0.5 rev", pi},
      {Quantity::angle, "20 mrad", 0.02},
  });
}

TEST(UnitsAngle, RotationalSpeedIsRpm) {
  expect_values({
      {Quantity::rotational_speed, "3 rpm", 3},
      {Quantity::rotational_speed, "30 rev/min", 30},
      {Quantity::rotational_speed, "0.5 rev/s", 30},
      {Quantity::rotational_speed, "6.283185307179586 rad/s", 60},
      {Quantity::rotational_speed, "360 deg/s", 60},
      {Quantity::rotational_speed, "360 °/s", 60},
  });
}

TEST(UnitsAngle, FrequencyIsNotARotationalSpeed) {
  EXPECT_EQ(error_of(Quantity::rotational_speed, "2 Hz"),
            "\"2 Hz\" is a frequency, not a rotational speed (use rpm, rev/s or rad/s)");
  EXPECT_EQ(error_of(Quantity::rotational_speed, "2 1/s"),
            "\"2 1/s\" is a frequency, not a rotational speed (use rpm, rev/s or rad/s)");
  EXPECT_EQ(error_of(Quantity::frequency, "3 rpm"),
            "\"3 rpm\" is a rotational speed, not a frequency");
  EXPECT_EQ(error_of(Quantity::angle, "3 rpm"), "\"3 rpm\" is a rotational speed, not an angle");
}

TEST(UnitsErrors, DimensionMismatch) {
  EXPECT_EQ(error_of(Quantity::length, "5 kg"), "\"5 kg\" is a mass, not a length");
  EXPECT_EQ(error_of(Quantity::force, "1 Pa"), "\"1 Pa\" is a pressure, not a force");
  EXPECT_EQ(error_of(Quantity::length, "5 m/m"),
            "\"5 m/m\" is a dimensionless number, not a length");
  EXPECT_EQ(error_of(Quantity::length, "5 kg/m"), "\"5 kg/m\" is kg m^-1, not a length");
  EXPECT_EQ(error_of(Quantity::temperature, "300 degC/s"),
            "\"300 degC/s\" is s^-1 K, not a temperature");
  EXPECT_EQ(error_of(Quantity::specific_heat, "1.8 kJ/kg"),
            "\"1.8 kJ/kg\" is a specific energy, not a specific heat");
  EXPECT_EQ(error_of(Quantity::dimensionless, "0.4 m"),
            "\"0.4 m\" is a length, not a dimensionless number");
}

TEST(UnitsErrors, UnknownUnits) {
  EXPECT_EQ(error_of(Quantity::length, "5 mmm"), "unknown unit \"mmm\" in \"5 mmm\"");
  EXPECT_EQ(error_of(Quantity::length, "5 furlong"), "unknown unit \"furlong\" in \"5 furlong\"");
  EXPECT_EQ(error_of(Quantity::energy, "5 Nm"), "unknown unit \"Nm\" in \"5 Nm\"");
  // "in" takes no prefix.
  EXPECT_EQ(error_of(Quantity::length, "5 kin"), "unknown unit \"kin\" in \"5 kin\"");
  EXPECT_EQ(error_of(Quantity::thermal_conductivity, "1 W/(m degK)"),
            "unknown unit \"degK\" in \"1 W/(m degK)\"");
  EXPECT_EQ(error_of(Quantity::dimensionless, "50 %"), "unknown unit \"%\" in \"50 %\"");
}

TEST(UnitsErrors, MalformedNumbers) {
  EXPECT_EQ(error_of(Quantity::length, "mm"), "expected a number with a unit, got \"mm\"");
  EXPECT_EQ(error_of(Quantity::length, ""), "expected a number with a unit, got \"\"");
  EXPECT_EQ(error_of(Quantity::length, "   "), "expected a number with a unit, got \"\"");
  EXPECT_EQ(error_of(Quantity::length, "in"), "expected a number with a unit, got \"in\"");
  EXPECT_EQ(error_of(Quantity::dimensionless, "abc"), "expected a number, got \"abc\"");
  EXPECT_EQ(error_of(Quantity::length, "--5 mm"), "expected a number with a unit, got \"--5 mm\"");
  EXPECT_EQ(error_of(Quantity::length, "+-5 mm"), "expected a number with a unit, got \"+-5 mm\"");
  EXPECT_EQ(error_of(Quantity::length, "5,5 mm"), "malformed number in \"5,5 mm\"");
  EXPECT_EQ(error_of(Quantity::length, "1.2.3 mm"), "malformed number in \"1.2.3 mm\"");
  EXPECT_THROW(units::parse(Quantity::length, "0x10 m"), UnitError);
  EXPECT_THROW(units::parse(Quantity::length, "1e m"), UnitError);
}

TEST(UnitsErrors, NonFiniteNumbers) {
  EXPECT_EQ(error_of(Quantity::length, "1e999 m"), "\"1e999 m\" is not a finite number");
  EXPECT_EQ(error_of(Quantity::length, "-1e999 m"), "\"-1e999 m\" is not a finite number");
  EXPECT_EQ(error_of(Quantity::length, "nan m"), "\"nan m\" is not a finite number");
  EXPECT_EQ(error_of(Quantity::length, "inf m"), "\"inf m\" is not a finite number");
  EXPECT_EQ(error_of(Quantity::length, "-infinity m"), "\"-infinity m\" is not a finite number");
  EXPECT_EQ(error_of(Quantity::dimensionless, "nan"), "\"nan\" is not a finite number");
  EXPECT_EQ(error_of(Quantity::length, "1e-999 m"), "\"1e-999 m\" is too small to represent");
}

TEST(UnitsErrors, MissingUnit) {
  EXPECT_EQ(error_of(Quantity::length, "5"), "\"5\" has no unit: give a length, e.g. \"5 m\"");
  EXPECT_EQ(error_of(Quantity::rotational_speed, " 3 "),
            "\"3\" has no unit: give a rotational speed, e.g. \"3 rpm\"");
}

TEST(UnitsErrors, MalformedUnits) {
  EXPECT_EQ(error_of(Quantity::area, "5 m^"),
            "malformed unit \"m^\" in \"5 m^\" (expected an integer exponent)");
  EXPECT_EQ(error_of(Quantity::area, "5 m^x"),
            "malformed unit \"m^x\" in \"5 m^x\" (expected an integer exponent)");
  EXPECT_EQ(error_of(Quantity::area, "5 m^--2"),
            "malformed unit \"m^--2\" in \"5 m^--2\" (expected an integer exponent)");
  EXPECT_EQ(error_of(Quantity::area, "5 m^100"),
            "malformed unit \"m^100\" in \"5 m^100\" (expected an integer exponent)");
  EXPECT_EQ(error_of(Quantity::velocity, "5 m/"),
            "malformed unit \"m/\" in \"5 m/\" (expected a unit)");
  EXPECT_EQ(error_of(Quantity::velocity, "5 m//s"),
            "malformed unit \"m//s\" in \"5 m//s\" (expected a unit)");
  EXPECT_EQ(error_of(Quantity::area, "5 m*"),
            "malformed unit \"m*\" in \"5 m*\" (expected a unit)");
  EXPECT_EQ(error_of(Quantity::area, "5 m-2"),
            "malformed unit \"m-2\" in \"5 m-2\" (expected a unit)");
  EXPECT_EQ(error_of(Quantity::thermal_conductivity, "1 W/(m K"),
            "malformed unit \"W/(m K\" in \"1 W/(m K\" (missing \")\")");
  EXPECT_EQ(error_of(Quantity::length, "1 m)"),
            "malformed unit \"m)\" in \"1 m)\" (unmatched \")\")");
  EXPECT_EQ(error_of(Quantity::length, "1 ()"),
            "malformed unit \"()\" in \"1 ()\" (expected a unit)");
}

TEST(UnitsErrors, SolidusMustBeLast) {
  // "J/kg K" could mean J/(kg K) or J K/kg: refuse to guess.
  EXPECT_EQ(error_of(Quantity::specific_heat, "1 J/kg K"),
            "ambiguous unit \"J/kg K\" in \"1 J/kg K\" (put what follows \"/\" in parentheses, "
            "e.g. \"J/(kg K)\")");
  EXPECT_THROW(units::parse(Quantity::acceleration, "1 m/s/s"), UnitError);
  EXPECT_THROW(units::parse(Quantity::specific_heat, "1 J/kg*K"), UnitError);
}

TEST(UnitsSyntax, Whitespace) {
  expect_values({
      {Quantity::length, "  5.5 mm  ", 0.0055},
      {Quantity::length, "5.5mm", 0.0055},
      {Quantity::length, "\t5.5\tmm\n", 0.0055},
      {Quantity::acceleration, "9.81 m / s ^ 2", 9.81},
      {Quantity::specific_heat, "1800 J / ( kg  K )", 1800},
      {Quantity::density, "950 kg  m^-3", 950},
      {Quantity::dimensionless, " 0.4 ", 0.4},
  });
  // Messages quote the trimmed text.
  EXPECT_EQ(error_of(Quantity::length, "  5 kg \t"), "\"5 kg\" is a mass, not a length");
}

TEST(UnitsSyntax, ExponentFormsAreEquivalent) {
  expect_values({
      {Quantity::density, "950 kg/m3", 950},
      {Quantity::density, "950 kg/m^3", 950},
      {Quantity::density, "950 kg m^-3", 950},
      {Quantity::density, "950 kg*m^-3", 950},
      {Quantity::density, "950 kg·m^-3", 950},
      {Quantity::density, "950 kg/(m m m)", 950},
      {Quantity::density, "950 kg/(m^+3)", 950},
      {Quantity::density, "0.95 g cm^-3", 950},
      {Quantity::acceleration, "2 m s^-2", 2},
      {Quantity::heat_transfer_coefficient, "50 W m^-2 K^-1", 50},
      {Quantity::frequency, "50 s^-1", 50},
      {Quantity::frequency, "50 /s", 50},
      {Quantity::area, "1 (mm)^2", 1e-6},
      {Quantity::dimensionless, "0.4 m/m", 0.4},
      {Quantity::dimensionless, "0.4 1", 0.4},
  });
}

TEST(UnitsBareNumber, IsAlreadyCanonical) {
  EXPECT_EQ(units::parse(Quantity::length, 0.25), 0.25);
  EXPECT_EQ(units::parse(Quantity::temperature, 300.0), 300.0);   // K, no offset
  EXPECT_EQ(units::parse(Quantity::rotational_speed, 3.0), 3.0);  // rpm
  EXPECT_EQ(units::parse(Quantity::dimensionless, -1.5), -1.5);
  EXPECT_EQ(units::parse(Quantity::dimensionless, std::string("0.4")), 0.4);
}

TEST(UnitsBareNumber, MustBeFinite) {
  const auto bare_error = [](double x) {
    try {
      units::parse(Quantity::length, x);
    } catch (const UnitError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(bare_error(std::numeric_limits<double>::quiet_NaN()), "nan is not a finite number");
  EXPECT_EQ(bare_error(std::numeric_limits<double>::infinity()), "inf is not a finite number");
  EXPECT_EQ(bare_error(-std::numeric_limits<double>::infinity()), "-inf is not a finite number");
}

const std::vector<std::pair<Quantity, std::string>> all_quantities = {
    {Quantity::dimensionless, "dimensionless"},
    {Quantity::length, "length"},
    {Quantity::area, "area"},
    {Quantity::volume, "volume"},
    {Quantity::mass, "mass"},
    {Quantity::time, "time"},
    {Quantity::temperature, "temperature"},
    {Quantity::temperature_difference, "temperature_difference"},
    {Quantity::angle, "angle"},
    {Quantity::rotational_speed, "rotational_speed"},
    {Quantity::velocity, "velocity"},
    {Quantity::acceleration, "acceleration"},
    {Quantity::force, "force"},
    {Quantity::pressure, "pressure"},
    {Quantity::density, "density"},
    {Quantity::energy, "energy"},
    {Quantity::power, "power"},
    {Quantity::specific_energy, "specific_energy"},
    {Quantity::specific_heat, "specific_heat"},
    {Quantity::thermal_conductivity, "thermal_conductivity"},
    {Quantity::heat_transfer_coefficient, "heat_transfer_coefficient"},
    {Quantity::viscosity, "viscosity"},
    {Quantity::surface_tension, "surface_tension"},
    {Quantity::frequency, "frequency"},
};

TEST(UnitsNames, QuantityFromNameRoundTrip) {
  EXPECT_EQ(all_quantities.size(), static_cast<std::size_t>(Quantity::frequency) + 1);
  for (const auto& [q, name] : all_quantities) {
    SCOPED_TRACE(name);
    EXPECT_EQ(units::quantity_from_name(name), q);
  }
  EXPECT_EQ(units::quantity_from_name("Length"), std::nullopt);
  EXPECT_EQ(units::quantity_from_name("rpm"), std::nullopt);
  EXPECT_EQ(units::quantity_from_name(""), std::nullopt);
}

TEST(UnitsNames, CanonicalUnitParsesToOne) {
  for (const auto& [q, name] : all_quantities) {
    SCOPED_TRACE(name);
    EXPECT_FALSE(units::describe(q).empty());
    EXPECT_NEAR(units::parse(q, "1 " + std::string(units::canonical_unit(q))), 1.0, 1e-12);
  }
}

TEST(UnitsNames, DescriptionsAndCanonicalUnits) {
  EXPECT_EQ(units::describe(Quantity::length), "a length");
  EXPECT_EQ(units::describe(Quantity::temperature), "a temperature");
  EXPECT_EQ(units::describe(Quantity::rotational_speed), "a rotational speed");
  EXPECT_EQ(units::describe(Quantity::area), "an area");
  EXPECT_EQ(units::canonical_unit(Quantity::length), "m");
  EXPECT_EQ(units::canonical_unit(Quantity::temperature), "K");
  EXPECT_EQ(units::canonical_unit(Quantity::rotational_speed), "rpm");
  EXPECT_EQ(units::canonical_unit(Quantity::thermal_conductivity), "W/(m K)");
  EXPECT_EQ(units::canonical_unit(Quantity::viscosity), "Pa s");
}

}  // namespace
