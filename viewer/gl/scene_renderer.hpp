#pragma once
// The preview's picture (DESIGN.md §5, paper Figs. 5, 7 and 9): the terrain as a hillshaded mesh with
// an elevation ramp; the carpet water with environment-mapped Fresnel reflection and refraction,
// tinted by depth (or the SPH particles instead); rain streaks lit by PRT; splash sprites; the sky
// from the environment map; a text overlay. It only reads the frame's data; it owns GL objects, so a
// context must be current for its whole life.
//
// World frame [m]: x east from the DEM's west edge, y north from its south edge, z = (elevation -
// lowest terrain) x vertical exaggeration.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "terrain/terrain.hpp"
#include "viewer/gl/camera.hpp"
#include "viewer/shading/drop_transfer.hpp"
#include "viewer/shading/environment.hpp"

namespace rainflood::viewer {

struct TextImage;  // viewer/gl/overlay_font.hpp

/// How the water is coloured: shaded as water, or in the report's legend colours of its depth or speed.
enum class WaterColours { Shaded, Depth, Speed };

struct RenderOptions {
  double vertical_exaggeration = 1.0;
  double drop_scale = 40;         ///< streak width = drop diameter x this (a 2 mm drop is far below a pixel at landscape scale)
  double exposure_s = 1.0 / 30;   ///< streak length = speed x exposure (the virtual camera's shutter)
  /// The share of the frame's pixels the streaks may cover at the target's scale: more drops than that
  /// are thinned to an even, fixed subset (the same drops every frame), so that a landscape's rain is a
  /// veil and not a wall; 0 = every drop.
  double rain_coverage = 0.2;
  bool show_particles = false;    ///< the SPH particles instead of the carpet water (paper Fig. 7a against 7b)
  bool water = true;
  bool rain = true;
  bool splashes = true;
  bool sky = true;                ///< the environment map as the background (else black)
  int max_mesh_side = 1024;       ///< terrain and water meshes are decimated to at most this many vertices a side
  double wet_threshold_m = 0.02;  ///< water thinner than this is not drawn (a film of a few particles on a slope)
  WaterColours water_colours = WaterColours::Shaded;  ///< Depth, Speed: the report's colours and a legend
  double depth_top_m = 0;         ///< the depth colours' top [m]; 0 = a round ceiling of the deepest water drawn so far
  double speed_top_m_s = 0;       ///< the speed colours' top [m/s]; 0 = a round ceiling of the fastest wet cell so far
};

/// One splash: where a drop hit, the surface normal there, and the frame it started in.
struct Splash {
  Eigen::Vector3f position;  ///< world frame
  Eigen::Vector3f normal;    ///< unit, of the water or terrain surface
  int category = 0;          ///< splash_category of the slope
  int born_frame = 0;
};

struct FrameData {
  const core::Grid<float>* depth = nullptr;           ///< [m] per DEM cell (the carpet); null = no water
  const core::Grid<float>* speed = nullptr;           ///< [m/s] per DEM cell; the speed colours need it (else 0)
  const std::vector<float>* particle_xyz = nullptr;   ///< world frame, 3 per particle
  float particle_radius_m = 0;
  const std::vector<float>* drop_xyz = nullptr;       ///< world frame, 3 per drop
  const std::vector<float>* drop_velocity = nullptr;  ///< [m/s], 3 per drop (east, north, up)
  float drop_diameter_m = 0.002f;
  const std::vector<Splash>* splashes = nullptr;
  int frame = 0;
  std::string overlay;                                ///< text in the top-left corner; empty = none
};

/// The unit world normal of a height field z(i, j) [m] on a grid whose rows run south, by central
/// differences at (i, j); scale_x = vertical exaggeration / grid spacing east [1/m], scale_y the same
/// north. z must accept the neighbours' indices (clamp them at the edges).
template <class Z>
Eigen::Vector3d height_field_normal(const Z& z, int i, int j, double scale_x, double scale_y) {
  const double gx = (z(i + 1, j) - z(i - 1, j)) * 0.5 * scale_x;
  const double gy = -(z(i, j + 1) - z(i, j - 1)) * 0.5 * scale_y;  // north = -row
  return Eigen::Vector3d(-gx, -gy, 1).normalized();
}

class SceneRenderer {
public:
  SceneRenderer(const terrain::Terrain& terrain, const EnvironmentMap& environment, const RenderOptions& options);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// World position of a point at elevation z [m] at local (x east, y south from the north edge) [m].
  [[nodiscard]] Eigen::Vector3f world(double x_east, double y_south, double elevation) const;
  /// The terrain's centre and half-diagonal in the world frame (for the camera).
  [[nodiscard]] Eigen::Vector3d centre() const;
  [[nodiscard]] double radius() const;
  /// Half the terrain's box in the world frame (east, north, up) [m]: centre() +- this holds it.
  [[nodiscard]] Eigen::Vector3d half_extent() const;
  [[nodiscard]] const RenderOptions& options() const { return m_options; }
  RenderOptions& options() { return m_options; }
  /// Drapes an image over the terrain instead of the elevation ramp: RGB bytes (sRGB) per DEM cell, rows
  /// from the north (gis::read_drape). Throws rainflood::Error when the size is not 3 x the cells.
  void set_drape(const std::vector<std::uint8_t>& rgb);
  /// Replaces the environment map (the water's reflections, the sky and the rain's SH lighting).
  void set_environment(const EnvironmentMap& environment);
  [[nodiscard]] const ShColour& environment_sh() const { return m_env_sh; }
  [[nodiscard]] const DropTransfer& drop_transfer() const { return m_rtf; }
  /// The depth colours' top [m] of the last frame drawn.
  [[nodiscard]] double depth_top() const { return m_depth_top; }
  /// The speed colours' top [m/s] of the last frame drawn.
  [[nodiscard]] double speed_top() const { return m_speed_top; }
  /// The rain streaks the last frame drew (after thinning, RenderOptions::rain_coverage).
  [[nodiscard]] std::size_t drawn_drops() const { return m_drawn_drops; }
  /// The DEM cell under a pixel: the first valid cell whose drawn terrain the ray through normalised
  /// device coordinates (ndc_x, ndc_y), -1..1, meets, marched in steps of a quarter cell; false when
  /// the ray misses the terrain. aspect = width / height.
  bool pick_cell(const OrbitCamera& camera, double ndc_x, double ndc_y, double aspect, int& ix, int& iy) const;
  /// Draws into the bound framebuffer of width x height pixels.
  void draw(const FrameData& frame, const OrbitCamera& camera, int width, int height);

private:
  struct Gl;
  void build_terrain();
  void update_water(const core::Grid<float>& depth, const core::Grid<float>* speed);
  /// The legend of the depth or speed colours in the lower right corner.
  void draw_legend(int width, int height);
  /// A text image with its bottom left corner at (x_px, y_px) of the bound width x height framebuffer.
  void draw_text(const TextImage& img, float x_px, float y_px, int width, int height);
  void build_shadow_map();

  const terrain::Terrain& m_terrain;
  RenderOptions m_options;
  DropTransfer m_rtf;
  ShColour m_env_sh;
  float m_base = 0;  ///< lowest valid elevation [m]: world z = 0
  float m_top = 0;   ///< highest valid elevation [m]
  int m_stride = 1;
  double m_depth_top = 0;  ///< [m] the depth colours' top
  double m_speed_top = 0;  ///< [m/s] the speed colours' top
  std::size_t m_drawn_drops = 0;
  std::unique_ptr<Gl> m_gl;
};

/// A colour + depth framebuffer to draw into without a window.
class OffscreenTarget {
public:
  OffscreenTarget(int width, int height);
  ~OffscreenTarget();
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;
  void bind() const;
  /// The pixels, RGBA, row 0 at the top.
  [[nodiscard]] std::vector<std::uint8_t> read_rgba() const;
  [[nodiscard]] int width() const { return m_width; }
  [[nodiscard]] int height() const { return m_height; }

private:
  int m_width, m_height;
  unsigned m_fbo = 0, m_colour = 0, m_depth = 0;
};

}  // namespace rainflood::viewer
