// The checkpoint reader. Bytes that begin with the format tag "RFCK" are read as they are, which tries
// the tag, size and CRC checks; any other bytes are taken as a checkpoint's body and given the tag and
// a matching CRC, so that the fuzzer reaches the fields behind the CRC. A checkpoint that is taken
// must hold arrays of one length per particle set and grids whose size matches their cells.
#include <cstring>
#include <stdexcept>
#include <string>

#include "app/checkpoint.hpp"
#include "core/error.hpp"
#include "fuzz_targets.hpp"

namespace rainflood::fuzz {

int checkpoint(const std::uint8_t* data, std::size_t size) {
  std::string file;
  if (size >= 4 && std::memcmp(data, "RFCK", 4) == 0) {
    file.assign(reinterpret_cast<const char*>(data), size);
  } else {
    file = app::k_checkpoint_format_tag;
    file.append(reinterpret_cast<const char*>(data), size);
    const std::uint32_t crc = app::crc32_of(data, size);
    file.append(reinterpret_cast<const char*>(&crc), sizeof(crc));
  }
  const auto path = scratch_file("checkpoint.bin", reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  try {
    // The owner the bytes name, so that a checkpoint that is otherwise sound is taken and checked below.
    app::CheckpointOwner owner;
    if (file.size() >= 16) {
      std::memcpy(&owner.dem_crc, file.data() + 8, 4);
      std::memcpy(&owner.scenario_crc, file.data() + 12, 4);
    }
    const app::Checkpoint c = app::read_checkpoint(path, owner);
    const auto& p = c.engine.shallow.particles;
    for (const auto* a : {&p.y, &p.u, &p.v, &p.d, &p.h})
      if (a->size() != p.x.size()) throw std::logic_error("read_checkpoint took particle arrays of different lengths");
    if (p.volume.size() != p.x.size()) throw std::logic_error("read_checkpoint took particle volumes of another length");
    const auto& g = c.engine.rain.matrix.hits;
    if (g.data.size() != std::size_t(std::max(g.nx, 0)) * std::size_t(std::max(g.ny, 0)))
      throw std::logic_error("read_checkpoint took a grid whose cells do not match its size");
  } catch (const Error& e) {
    require_one_line(e.what());
  }
  return 0;
}

}  // namespace rainflood::fuzz
