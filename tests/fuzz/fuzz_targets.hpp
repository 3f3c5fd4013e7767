#pragma once
// The fuzz targets, one per reader that takes a user's file. Each takes arbitrary bytes and returns 0.
// A reader may refuse the bytes only with a rainflood::Error whose message is one non-empty line; any
// other exception, a crash, a leak or undefined behaviour is a finding. The same functions run under
// libFuzzer (build preset "fuzz", scripts/fuzz.sh) and over the saved inputs in tests/fuzz/corpus/
// (the ctest cases Fuzz.*), so that every finding stays a regression input.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "terrain/terrain.hpp"

namespace rainflood::fuzz {

using Target = int (*)(const std::uint8_t* data, std::size_t size);

int dem(const std::uint8_t* data, std::size_t size);           ///< gis::read_dem through /vsimem/
int scenario(const std::uint8_t* data, std::size_t size);      ///< a scenario TOML file, then its round trip
int set_value(const std::uint8_t* data, std::size_t size);     ///< `--set key=value` for any registered key
int csv(const std::uint8_t* data, std::size_t size);           ///< hyetograph, hydrograph, camera path, land cover, raster list
int storm_netcdf(const std::uint8_t* data, std::size_t size);  ///< a CF-NetCDF rain series
int checkpoint(const std::uint8_t* data, std::size_t size);    ///< a checkpoint file (CRC made to match, or raw)

struct NamedTarget {
  const char* name;  ///< also the folder of its inputs under tests/fuzz/corpus/
  Target run;
};
inline const std::vector<NamedTarget>& all_targets() {
  static const std::vector<NamedTarget> t = {{"dem", dem},   {"scenario", scenario},         {"set_value", set_value},
                                             {"csv", csv},   {"storm_netcdf", storm_netcdf}, {"checkpoint", checkpoint}};
  return t;
}

/// Throws std::logic_error (a finding) unless `message` is one non-empty line. With RAINFLOOD_FUZZ_SAY
/// set, prints it to stderr (to see how far the seeds reach).
void require_one_line(const std::string& message);

/// `toml` (a scenario's to_toml) written, read and validated again: that scenario's to_toml. A refusal
/// is a finding (std::logic_error naming `what`).
std::string read_back(const std::string& toml, const std::string& what);

/// 4 x 4 cells of 8 m in UTM 33N, north-west corner (500000, 5200000): the grid that the rain readers
/// resample onto.
const terrain::Terrain& utm33n_terrain();

/// A file of this process under the temporary directory, rewritten by each call; its folder stays.
std::filesystem::path scratch_file(const std::string& name, const std::uint8_t* data, std::size_t size);

}  // namespace rainflood::fuzz
