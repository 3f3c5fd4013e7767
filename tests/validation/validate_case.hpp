#pragma once
// What the cases of validate_sph share: the command line's options and the CSV helpers.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace rainflood::validation {

struct CaseOptions {
  std::string case_name, out, backend = "cpu";
  std::string data_dir;  ///< ../shared/benchmarks (the published benchmark data)
  bool full = false;
  double spacing = 0;  ///< > 0: overrides the case's spacing [m]
  double alpha = -1;   ///< >= 0: overrides the case's artificial viscosity
  double end_s = 0;    ///< > 0: overrides the simulated time of the channel cases [s]
};

/// The case's spacing: --spacing if given, else its full or reduced one [m].
inline double spacing_of(const CaseOptions& o, double reduced, double full) {
  return o.spacing > 0 ? o.spacing : (o.full ? full : reduced);
}

/// "%.9g"
std::string num(double v);
/// DIR/meta.csv: key,value rows for compare.py.
void write_meta(const std::filesystem::path& dir, const std::vector<std::pair<std::string, std::string>>& rows);

/// MacDonald's long channel (SWASHES; the itzi test data): the steady profile. Writes profiles.csv
/// (t_s, x_m, bed_m, depth_m, discharge_m2_s per DEM cell) and meta.csv.
int macdonald_channel(const CaseOptions& o, bool with_rain);

}  // namespace rainflood::validation
