#include "app/scenario_file.hpp"

#include <toml++/toml.h>

#include <sstream>

#include "core/error.hpp"

namespace rainflood::app {
namespace {

scenario::Value to_value(const toml::node& n, const std::string& where, const std::string& key) {
  if (const auto* b = n.as_boolean()) return b->get();
  if (const auto* i = n.as_integer()) return static_cast<std::int64_t>(i->get());
  if (const auto* d = n.as_floating_point()) return d->get();
  if (const auto* s = n.as_string()) return s->get();
  std::ostringstream type;
  type << n.type();
  throw ConfigError(where + ": " + key + " is a TOML " + type.str() + "; expected a number, true/false or a quoted text");
}

std::string resolve(const std::filesystem::path& base, const std::string& file) {
  if (file.empty()) return file;
  const std::filesystem::path p(file);
  // Absolute, so that scenario_as_run.toml, written elsewhere, runs again from any folder.
  return p.is_absolute() ? file : std::filesystem::absolute(base / p).lexically_normal().string();
}

double number_of(const toml::table& t, const char* key, const std::string& where, double fallback, bool required) {
  const auto* n = t.get(key);
  if (!n) {
    if (required) throw ConfigError(where + ": " + key + " is missing; expected a number");
    return fallback;
  }
  if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
  if (const auto* d = n->as_floating_point()) return d->get();
  throw ConfigError(where + ": " + key + " is not a number");
}

}  // namespace

void read_scenario_file(const std::filesystem::path& path, scenario::Scenario& s) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(where + ": no such scenario file");
  toml::table root;
  try {
    root = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << where << " line " << e.source().begin.line << ": " << e.description();
    throw ConfigError(msg.str());
  }
  const std::filesystem::path base = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  for (const auto& [section_key, section] : root) {
    const std::string section_name(section_key.str());
    if (section_name == "inflow") {
      const auto* arr = section.as_array();
      if (!arr) throw ConfigError(where + ": inflow must be an array of tables ([[inflow]])");
      int k = 0;
      for (const auto& item : *arr) {
        ++k;
        const auto* t = item.as_table();
        const std::string at = where + ": inflow " + std::to_string(k);
        if (!t) throw ConfigError(at + " is not a table");
        for (const auto& [key, _] : *t) {
          const std::string name(key.str());
          if (name != "name" && name != "x" && name != "y" && name != "x_end" && name != "y_end" && name != "hydrograph" &&
              name != "interpolation")
            throw ConfigError(at + ": unknown key '" + name + "'; expected name, x, y, x_end, y_end, hydrograph, interpolation");
        }
        scenario::InflowEntry e;
        e.name = t->get_as<std::string>("name") ? t->get_as<std::string>("name")->get() : "inflow " + std::to_string(k);
        e.x = number_of(*t, "x", at, 0, true);
        e.y = number_of(*t, "y", at, 0, true);
        e.x_end = number_of(*t, "x_end", at, e.x, false);
        e.y_end = number_of(*t, "y_end", at, e.y, false);
        if (const auto* h = t->get_as<std::string>("hydrograph")) e.hydrograph = resolve(base, h->get());
        if (const auto* i = t->get_as<std::string>("interpolation")) e.interpolation = i->get();
        if (e.interpolation != "step" && e.interpolation != "linear")
          throw ConfigError(at + ": interpolation = \"" + e.interpolation + "\": expected step or linear");
        s.inflows.push_back(e);
      }
      continue;
    }
    const auto* table = section.as_table();
    if (!table) throw ConfigError(where + ": '" + section_name + "' is not a [section]; expected dem, run, rain, sph, carpet, products or [[inflow]]");
    for (const auto& [key, value] : *table) {
      const std::string full = section_name + "." + std::string(key.str());
      const scenario::Parameter* p = scenario::find(full);
      if (!p) throw ConfigError(where + ": unknown key '" + full + "' (rainflood scenario-doc lists the keys)");
      scenario::Value v = to_value(value, where, full);
      if (p->kind == "file")
        if (const auto* text = std::get_if<std::string>(&v)) v = resolve(base, *text);
      p->set(s, v, where);
    }
  }
}

}  // namespace rainflood::app
