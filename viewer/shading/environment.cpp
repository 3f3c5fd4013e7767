#include "viewer/shading/environment.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

#include "core/error.hpp"

namespace rainflood::viewer {

namespace {
constexpr double k_pi = std::numbers::pi;

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
}  // namespace

Eigen::Vector3d EnvironmentMap::sample(const Eigen::Vector3d& d) const {
  const double phi = std::atan2(d.y(), d.x());                // -pi..pi, 0 = east
  const double theta = std::acos(std::clamp(d.z(), -1.0, 1.0));  // 0 = zenith
  const double fu = (phi / (2 * k_pi) + 0.5) * width - 0.5;
  const double fv = std::clamp(theta / k_pi * height - 0.5, 0.0, height - 1.0);
  const int u0 = static_cast<int>(std::floor(fu));
  const int v0 = static_cast<int>(std::floor(fv));
  const double tu = fu - u0, tv = fv - v0;
  auto px = [&](int u, int v) {
    u = ((u % width) + width) % width;
    v = std::clamp(v, 0, height - 1);
    const float* p = rgb.data() + 3 * (static_cast<std::size_t>(v) * width + u);
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  return (px(u0, v0) * (1 - tu) + px(u0 + 1, v0) * tu) * (1 - tv) + (px(u0, v0 + 1) * (1 - tu) + px(u0 + 1, v0 + 1) * tu) * tv;
}

EnvironmentMap default_environment(int width, int height) {
  EnvironmentMap m{width, height, std::vector<float>(static_cast<std::size_t>(width) * height * 3)};
  const Eigen::Vector3d sun = k_sun_direction.normalized();
  const Eigen::Vector3d horizon(0.66, 0.70, 0.76), zenith(0.30, 0.40, 0.60);
  for (int v = 0; v < height; ++v) {
    const double elevation = k_pi / 2 - (v + 0.5) / height * k_pi;  // +pi/2 zenith
    for (int u = 0; u < width; ++u) {
      const double azimuth = ((u + 0.5) / width - 0.5) * 2 * k_pi;  // as sample(): 0 = east
      const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      Eigen::Vector3d c;
      if (elevation >= 0) {
        // Rain clouds, bluer above, brighter towards the sun behind them (a halo and a bright core).
        const double t = std::sqrt(std::sin(elevation));
        const double angle = std::acos(std::clamp(d.dot(sun), -1.0, 1.0));
        c = horizon * (1 - t) + zenith * t + Eigen::Vector3d(1.0, 0.92, 0.78) * (0.35 * std::exp(-angle * angle / 0.18) + 1.2 * std::exp(-angle * angle / 0.004));
      } else {
        // Distant land, hazy at the horizon, darker below.
        const double t = std::min(1.0, -std::sin(elevation) * 6);
        c = horizon * 0.8 * (1 - t) + Eigen::Vector3d(0.12, 0.14, 0.09) * t;
      }
      for (int k = 0; k < 3; ++k) m.rgb[3 * (static_cast<std::size_t>(v) * width + u) + k] = static_cast<float>(c(k));
    }
  }
  return m;
}

EnvironmentMap uniform_environment(const Eigen::Vector3d& rgb, int width, int height) {
  EnvironmentMap m{width, height, std::vector<float>(static_cast<std::size_t>(width) * height * 3)};
  for (std::size_t i = 0; i < m.rgb.size(); ++i) m.rgb[i] = static_cast<float>(rgb(static_cast<int>(i % 3)));
  return m;
}

EnvironmentMap read_environment_png(const std::string& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw Error("environment map " + path + ": " + image.message + "; expected a readable PNG file");
  image.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> bytes(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, bytes.data(), 0, nullptr)) {
    png_image_free(&image);
    throw Error("environment map " + path + ": " + image.message + "; expected a readable PNG file");
  }
  const int w = static_cast<int>(image.width), h = static_cast<int>(image.height);
  if (w < 4 || h < 2 || std::abs(w - 2 * h) > 1)
    throw Error("environment map " + path + ": " + std::to_string(w) + " x " + std::to_string(h) +
                " pixels; expected an equirectangular image twice as wide as high");
  EnvironmentMap m{w, h, std::vector<float>(bytes.size())};
  for (std::size_t i = 0; i < bytes.size(); ++i) m.rgb[i] = static_cast<float>(srgb_to_linear(bytes[i] / 255.0));
  return m;
}

ShColour project_environment(const EnvironmentMap& map) {
  ShColour c;
  for (int k = 0; k < 3; ++k) c.col(k) = sh_project([&](const Eigen::Vector3d& d) { return map.sample(d)(k); }, 48, 96);
  return c;
}

}  // namespace rainflood::viewer
