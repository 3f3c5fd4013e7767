// libFuzzer's entry for one target, chosen at compile time (RAINFLOOD_FUZZ_TARGET, tests/fuzz/CMakeLists.txt).
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rainflood::fuzz::RAINFLOOD_FUZZ_TARGET(data, size);
}
