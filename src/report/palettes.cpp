#include "report/palettes.hpp"

#include <limits>

namespace rainflood::report {
namespace {
Rgb hex(unsigned v) { return {((v >> 16) & 255) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0}; }
}  // namespace

std::vector<RampStop> depth_ramp() {
  return {{0.0, hex(0xc6dbef)}, {0.25, hex(0x6baed6)}, {0.6, hex(0x2171b5)}, {1.0, hex(0x08306b)}};
}

std::vector<RampStop> speed_ramp() {
  return {{0.0, hex(0xffffb2)}, {0.35, hex(0xfecc5c)}, {0.7, hex(0xf03b20)}, {1.0, hex(0x8c0018)}};
}

std::vector<RampStop> time_ramp() {
  return {{0.0, hex(0xb2182b)}, {0.25, hex(0xef8a62)}, {0.5, hex(0xfddbc7)}, {0.75, hex(0x67a9cf)}, {1.0, hex(0x2166ac)}};
}

std::vector<ColourClass> hazard_classes() {
  return {{0.75, "HR < 0.75: low (caution)", hex(0xa6d96a)},
          {1.25, "0.75 - 1.25: moderate (danger for some)", hex(0xfee08b)},
          {2.0, "1.25 - 2.0: significant (danger for most)", hex(0xfc8d59)},
          {std::numeric_limits<double>::infinity(), "HR > 2.0: extreme (danger for all)", hex(0xd73027)}};
}

std::vector<RampStop> scaled(const std::vector<RampStop>& ramp, double lo, double hi) {
  std::vector<RampStop> out = ramp;
  for (auto& s : out) s.value = lo + s.value * (hi - lo);
  return out;
}

}  // namespace rainflood::report
