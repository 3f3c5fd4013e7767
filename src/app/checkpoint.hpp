#pragma once
// Checkpoints of `rainflood run`: everything the run needs to continue bit for bit (CPU backend),
// in one binary file written under a temporary name and renamed.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pipeline/flow_engine.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::app {

/// The first 8 bytes of a checkpoint: "RFCK" and the format's number.
inline constexpr std::string_view k_checkpoint_format_tag = "RFCK0005";

/// What a checkpoint belongs to: CRC-32s of the DEM the run stands on and of its scenario_as_run.toml.
struct CheckpointOwner {
  std::uint32_t dem_crc = 0;
  std::uint32_t scenario_crc = 0;
};

struct Checkpoint {
  CheckpointOwner owner;
  pipeline::EngineState engine;  ///< rain and the flow engine's own state
  std::vector<float> maps;
  double next_output_s = 0;
  double last_sample_s = 0;
  std::uint64_t slices = 0;
  double last_slice_s = 0;
  std::vector<std::string> balance_rows;
  double wall_s = 0;  ///< wall time spent before this checkpoint
};

/// The file: a format tag, the owner, the state, and a CRC-32 of everything after the tag.
void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c);
/// A ConfigError naming the file, before any state is restored, when it is missing, of another
/// version, truncated, damaged (its CRC does not match its bytes, or its arrays do not fit the file or
/// one another), or written for another DEM or scenario than `expected`.
Checkpoint read_checkpoint(const std::filesystem::path& path, const CheckpointOwner& expected);

/// CRC-32 (zlib's) of bytes, chained from `crc`.
std::uint32_t crc32_of(const void* data, std::size_t bytes, std::uint32_t crc = 0);
/// The DEM's fingerprint: CRC-32 of its size, cell size, elevations and validity mask.
std::uint32_t terrain_crc(const terrain::Terrain& t);

}  // namespace rainflood::app
