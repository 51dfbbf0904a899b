// meltsim materials [NAME]: the shipped material library, with each value's source.
#include "cli.hpp"

#include <meltsim/solver/materials.hpp>

#include <iostream>

namespace meltsim::app {

Command add_materials_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("materials", "List the shipped materials, or show one with its sources");
  auto name = std::make_shared<std::string>();
  cmd->add_option("name", *name, "A material to show");
  return {cmd, [name] {
            if (name->empty()) {
              for (const auto& n : solver::shipped_material_names()) {
                const auto m = solver::shipped_material(n);
                std::cout << n << "  " << m.value("description", "").substr(0, 100) << "\n";
              }
              return int(kOk);
            }
            const auto m = solver::shipped_material(*name);
            std::cout << *name << "\n" << m.value("description", "") << "\n\n";
            const auto sources = m.value("sources", nlohmann::json::object());
            for (const auto& [key, value] : m.items()) {
              if (key == "name" || key == "description" || key == "sources") continue;
              std::string v = value.is_string() ? value.get<std::string>() : value.dump();
              std::cout << "  " << key << std::string(key.size() < 22 ? 22 - key.size() : 1, ' ') << v;
              if (sources.contains(key)) std::cout << "   [" << sources[key].get<std::string>() << "]";
              std::cout << "\n";
            }
            return int(kOk);
          }};
}

}  // namespace meltsim::app
