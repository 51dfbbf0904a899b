#pragma once
// Physical quantities with units, as written in scene files: "5.5 mm", "200 degC", "3 rpm",
// "0.2 W/(m K)". parse() checks the unit's dimension against the expected quantity and converts
// to that quantity's canonical unit (SI, except rotational speed in rpm). Errors are UnitError with
// a one-line message that quotes the text but not the key: the scene loader prefixes the key path.
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace meltsim::units {

enum class Quantity { dimensionless, length, area, volume, mass, time, temperature, temperature_difference,
  angle, rotational_speed, velocity, acceleration, force, pressure, density, energy, power,
  specific_energy, specific_heat, thermal_conductivity, heat_transfer_coefficient, viscosity,
  surface_tension, frequency };

struct UnitError : std::runtime_error { using std::runtime_error::runtime_error; };

// "<number> <unit>" -> value in canonical_unit(q). A number without a unit is accepted only for
// Quantity::dimensionless. For Quantity::temperature the unit is an absolute scale (K, degC, degF);
// inside compound units and for temperature_difference, K and degC are differences.
double parse(Quantity q, const std::string& text);

// A bare number (e.g. a YAML float) is taken as already canonical: returned as is if finite.
double parse(Quantity q, double bare_number);

std::string_view describe(Quantity q);        // "a length", "a rotational speed", ...
std::string_view canonical_unit(Quantity q);  // "m", "K", "rpm", "W/(m K)", ...

// The enum's name ("length", "rotational_speed", ...), or nullopt.
std::optional<Quantity> quantity_from_name(std::string_view name);

}  // namespace meltsim::units
