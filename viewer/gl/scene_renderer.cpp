#include "viewer/gl/scene_renderer.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/error.hpp"
#include "products/flood_products.hpp"
#include "report/palettes.hpp"
#include "report/colour_ramp.hpp"
#include "viewer/gl/gl.hpp"
#include "viewer/gl/overlay_font.hpp"
#include "viewer/gl/png_writer.hpp"
#include "viewer/shading/sprites.hpp"

namespace rainflood::viewer {

namespace {

/// [m/s] the fall speed a drawn streak's least length is reckoned with (a 2 mm drop's terminal speed).
constexpr double k_drawn_fall_speed_m_s = 6.5;
/// Texels a side of the sun's shadow map of the terrain.
constexpr int k_shadow_map_size = 2048;


// ---- Shaders (GLSL 3.30 core). Colours are linear; each shader writes gamma 2.2.
constexpr const char* k_common = R"(#version 330 core
const float PI = 3.14159265;
uniform sampler2D env_map;
vec3 env(vec3 d) {
  float u = atan(d.y, d.x) / (2.0 * PI) + 0.5;
  float v = acos(clamp(d.z, -1.0, 1.0)) / PI;
  return texture(env_map, vec2(u, v)).rgb;
}
vec4 to_screen(vec3 c, float a) { return vec4(pow(max(c, vec3(0.0)), vec3(1.0 / 2.2)), a); }
)";

constexpr const char* k_sky_vs = R"(#version 330 core
out vec2 ndc;
void main() {
  vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2) * 2.0 - 1.0;
  ndc = p;
  gl_Position = vec4(p, 0.9999, 1.0);
})";
constexpr const char* k_sky_fs = R"(
in vec2 ndc;
uniform mat4 inv_vp;
out vec4 colour;
void main() {
  vec4 a = inv_vp * vec4(ndc, -1.0, 1.0), b = inv_vp * vec4(ndc, 1.0, 1.0);
  vec3 d = normalize(b.xyz / b.w - a.xyz / a.w);
  colour = to_screen(env(d), 1.0);
})";

// The terrain: a grid mesh of position, normal and height (0..1 over the DEM's range).
constexpr const char* k_terrain_vs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in float height01;
uniform mat4 vp;
uniform mat4 light_vp;  // the sun's view of the terrain (the shadow map's)
uniform vec2 extent;  // the terrain's width and height [m]: the drape's texture coordinates
out vec3 n;
out float h;
out vec2 uv;
out vec4 light_pos;
void main() {
  n = normal;
  h = height01;
  uv = vec2(pos.x / extent.x, 1.0 - pos.y / extent.y);  // texture row 0 is the DEM's north row
  light_pos = light_vp * vec4(pos, 1.0);
  gl_Position = vp * vec4(pos, 1.0);
})";
// The shadow map's pass: the terrain's depth seen from the sun.
constexpr const char* k_shadow_vs = R"(#version 330 core
layout(location = 0) in vec3 pos;
uniform mat4 light_vp;
void main() { gl_Position = light_vp * vec4(pos, 1.0); })";
constexpr const char* k_shadow_fs = R"(#version 330 core
void main() {})";
constexpr const char* k_terrain_fs = R"(
in vec3 n;
in float h;
in vec2 uv;
in vec4 light_pos;
uniform int has_drape;
uniform sampler2D drape;  // sRGB per DEM cell
uniform sampler2DShadow shadow_map;
uniform float shadow_texel;  // 1 / the shadow map's size
// The share of the sun the fragment sees: 3 x 3 comparisons of the shadow map (each filtered).
float sunlit() {
  vec3 p = light_pos.xyz / light_pos.w * 0.5 + 0.5;
  if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0) return 1.0;
  float lit = 0.0;
  for (int b = -1; b <= 1; ++b)
    for (int a = -1; a <= 1; ++a) lit += texture(shadow_map, vec3(p.xy + vec2(a, b) * shadow_texel, p.z - 0.002));
  return lit / 9.0;
}
out vec4 colour;
vec3 ramp(float t) {
  vec3 c0 = vec3(0.20, 0.36, 0.16), c1 = vec3(0.45, 0.52, 0.25), c2 = vec3(0.52, 0.42, 0.28), c3 = vec3(0.82, 0.80, 0.76);
  if (t < 0.4) return mix(c0, c1, t / 0.4);
  if (t < 0.75) return mix(c1, c2, (t - 0.4) / 0.35);
  return mix(c2, c3, (t - 0.75) / 0.25);
}
uniform vec3 sun;  // unit, towards the sun (k_sun_direction)
void main() {
  // Hillshade against flat ground, squared for contrast (a slope of 10 degrees towards the sun is a
  // third brighter than the flat, one away a third darker), plus the sky's light, less on steep slopes.
  vec3 nn = normalize(n);
  float direct = max(dot(nn, sun), 0.0) / sun.z;
  float shade = 0.78 * direct * direct * sunlit() + 0.22 * (0.5 + 0.5 * nn.z);
  vec3 base = has_drape == 1 ? pow(texture(drape, uv).rgb, vec3(2.2)) : ramp(clamp(h, 0.0, 1.0));
  colour = to_screen(base * shade, 1.0);
})";

// The water mesh is displaced on the GPU: per frame only the depth texture changes. A dry vertex next
// to wet ones takes their level, below its own bed (so the shore is a clean line, not a ramp).
constexpr const char* k_water_vs = R"(#version 330 core
layout(location = 0) in vec4 vertex;  // world x, y [m]; mesh column, row
uniform mat4 vp;
uniform sampler2D bed;    // world z of the terrain at each mesh vertex
uniform sampler2D depth;  // water depth [m] at each mesh vertex
uniform sampler2D speed;  // flow speed [m/s] at each mesh vertex (the speed colours)
uniform float wet;
uniform float exaggeration;
uniform vec2 spacing;     // world metres between mesh vertices, east and north
out vec3 wpos;
out vec3 n;
out float h;
out float s;
float depth_at(ivec2 p) { return texelFetch(depth, clamp(p, ivec2(0), textureSize(depth, 0) - 1), 0).r; }
float bed_at(ivec2 p) { return texelFetch(bed, clamp(p, ivec2(0), textureSize(bed, 0) - 1), 0).r; }
float level(ivec2 p) {
  float d = depth_at(p), z = bed_at(p);
  if (d >= wet) return z + d * exaggeration;
  float best = -1e30;
  for (int b = -1; b <= 1; ++b)
    for (int a = -1; a <= 1; ++a) {
      ivec2 q = p + ivec2(a, b);
      float nd = depth_at(q);
      if (nd >= wet) best = max(best, bed_at(q) + nd * exaggeration);
    }
  return best > -1e29 ? min(best, z) : z;
}
void main() {
  ivec2 p = ivec2(vertex.zw);
  float gx = (level(p + ivec2(1, 0)) - level(p - ivec2(1, 0))) * 0.5 / spacing.x;
  float gy = -(level(p + ivec2(0, 1)) - level(p - ivec2(0, 1))) * 0.5 / spacing.y;  // rows run south
  n = normalize(vec3(-gx, -gy, 1.0));
  wpos = vec3(vertex.xy, level(p));
  h = depth_at(p);
  s = h >= wet ? texelFetch(speed, clamp(p, ivec2(0), textureSize(speed, 0) - 1), 0).r : 0.0;  // dry: 0, as in flood.nc
  gl_Position = vp * vec4(wpos, 1.0);
})";
constexpr const char* k_water_fs = R"(
in vec3 wpos;
in vec3 n;
in float h;  // the depth [m]
in float s;  // the speed [m/s]
uniform vec3 eye;
uniform float wet;
uniform int by_ramp;           // 0: the water's shading; 1: the depth ramp; 2: the speed ramp
uniform int ramp_n;            // stops of the ramp (at most 8)
uniform float ramp_at[8];      // [m] or [m/s], ascending
uniform vec3 ramp_srgb[8];     // the report's legend colours, sRGB 0..1
out vec4 colour;
vec3 ramp_colour(float d) {
  vec3 c = ramp_srgb[0];
  for (int k = 1; k < ramp_n; ++k)
    if (d > ramp_at[k - 1]) c = mix(ramp_srgb[k - 1], ramp_srgb[k], clamp((d - ramp_at[k - 1]) / (ramp_at[k] - ramp_at[k - 1]), 0.0, 1.0));
  return pow(c, vec3(2.2));
}
void main() {
  float d = h;
  if (d < wet) discard;
  // The shore: the water fades in over the first 1.5 thresholds of depth, so a lake's edge is soft.
  float shore = smoothstep(wet, 2.5 * wet, d);
  vec3 nn = normalize(n);
  vec3 v = normalize(wpos - eye);
  float c = clamp(-dot(v, nn), 0.0, 1.0);
  float fresnel = 0.02 + 0.98 * pow(1.0 - c, 5.0);           // Schlick, n = 1.333
  vec3 reflected = env(reflect(v, nn));
  // Below the surface: the bed's light comes through attenuated (Beer-Lambert over 0.4 m), and the
  // water scatters up the light refracted in from the environment, tinted blue-green.
  float transmitted = exp(-d / 0.4);
  vec3 scattered = vec3(0.02, 0.09, 0.14) + 0.3 * env(refract(v, nn, 1.0 / 1.333)) * vec3(0.25, 0.55, 0.65);
  vec3 src = fresnel * reflected + (1.0 - fresnel) * (1.0 - transmitted) * scattered;
  float alpha = 1.0 - (1.0 - fresnel) * transmitted;
  if (by_ramp != 0) {  // the legend's colour, lit a little by the sky's reflection
    src = ramp_colour(by_ramp == 1 ? d : s) * (0.85 + 0.15 * c) + 0.3 * fresnel * reflected;
    alpha = 1.0;
  }
  // Premultiplied: the framebuffer (the bed) keeps 1 - alpha of its light.
  colour = vec4(pow(max(src, vec3(0.0)), vec3(1.0 / 2.2)) * shore, alpha * shore);
})";

constexpr const char* k_particle_vs = R"(#version 330 core
layout(location = 0) in vec3 pos;
uniform mat4 vp;
uniform float size_scale;
void main() { gl_Position = vp * vec4(pos, 1.0); gl_PointSize = max(2.0, size_scale / gl_Position.w); })";
constexpr const char* k_particle_fs = R"(
out vec4 colour;
void main() {
  vec2 p = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(p, p);
  if (r2 > 1.0) discard;
  float shade = 0.35 + 0.65 * sqrt(1.0 - r2);
  colour = to_screen(vec3(0.15, 0.35, 0.75) * shade, 1.0);
})";

// Shared by the rain and splash vertex shaders: the unit vector across a strip along `axis` at `p`
// that faces the eye (east when the eye lies on the axis).
constexpr const char* k_strip_common = R"(#version 330 core
vec3 facing_side(vec3 axis, vec3 p, vec3 eye) {
  vec3 side = cross(axis, p - eye);
  return length(side) > 1e-8 ? normalize(side) : vec3(1.0, 0.0, 0.0);
}
)";

constexpr const char* k_rain_vs = R"(
layout(location = 0) in vec2 corner;     // x across -1..1, y along 0..1
layout(location = 1) in vec3 drop_pos;   // per drop
layout(location = 2) in vec3 drop_vel;
uniform mat4 vp;
uniform vec3 eye;
uniform float exposure;
uniform float width;
out vec2 uv;
out vec3 view_dir;
out float opacity;
void main() {
  float speed = length(drop_vel);
  vec3 axis = speed > 1e-4 ? drop_vel / speed : vec3(0.0, 0.0, -1.0);
  float len = max(speed * exposure, width);
  vec3 side = facing_side(axis, drop_pos, eye);
  vec3 p = drop_pos - axis * (corner.y * len) + side * (corner.x * 0.5 * width);
  uv = vec2(corner.x * 0.5 + 0.5, corner.y);
  view_dir = p - eye;
  opacity = clamp(width / len, 0.15, 1.0);  // the drop covers a pixel for this share of the exposure
  gl_Position = vp * vec4(p, 1.0);
})";
constexpr const char* k_rain_fs = R"(
in vec2 uv;
in vec3 view_dir;
in float opacity;
uniform sampler2D matte;
uniform vec3 sh_env[16];
uniform vec4 zonal;
out vec4 colour;
void main() {
  vec3 d = normalize(view_dir);
  float x = d.x, y = d.y, z = d.z, s = 1.0 / sqrt(PI);
  float b[16] = float[16](
    0.5 * s, 0.8660254 * s * y, 0.8660254 * s * z, 0.8660254 * s * x,
    1.9364917 * s * x * y, 1.9364917 * s * y * z, 0.5590170 * s * (3.0 * z * z - 1.0), 1.9364917 * s * x * z,
    0.9682458 * s * (x * x - y * y),
    1.0458250 * s * y * (3.0 * x * x - y * y), 5.1234754 * s * x * y * z, 0.8100925 * s * y * (5.0 * z * z - 1.0),
    0.6614378 * s * z * (5.0 * z * z - 3.0), 0.8100925 * s * x * (5.0 * z * z - 1.0), 2.5617377 * s * z * (x * x - y * y),
    1.0458250 * s * x * (x * x - 3.0 * y * y));
  // The RTF turned to the view direction: t_lm = sqrt(4 pi / (2 l + 1)) z_l y_lm(d).
  float k[4] = float[4](3.5449077 * zonal.x, 2.0466534 * zonal.y, 1.5853309 * zonal.z, 1.3398491 * zonal.w);
  vec3 radiance = vec3(0.0);
  for (int i = 0; i < 16; ++i) {
    int l = i < 1 ? 0 : (i < 4 ? 1 : (i < 9 ? 2 : 3));
    radiance += sh_env[i] * (k[l] * b[i]);
  }
  float a = texture(matte, uv).r * opacity;
  if (a < 0.004) discard;
  colour = to_screen(radiance, a);
})";

constexpr const char* k_splash_vs = R"(
layout(location = 0) in vec2 corner;        // x -1..1, y 0..1
layout(location = 1) in vec3 splash_pos;
layout(location = 2) in vec3 splash_normal;
layout(location = 3) in vec2 splash_layer;  // category, frame
uniform mat4 vp;
uniform vec3 eye;
uniform float size;
out vec3 tex;
void main() {
  vec3 up = normalize(splash_normal);
  vec3 side = facing_side(up, splash_pos, eye);
  vec3 p = splash_pos + side * (corner.x * size) + up * (corner.y * size);
  tex = vec3(corner.x * 0.5 + 0.5, corner.y, splash_layer.x * 6.0 + splash_layer.y);
  gl_Position = vp * vec4(p, 1.0);
})";
constexpr const char* k_splash_fs = R"(
in vec3 tex;
uniform sampler2DArray frames;
uniform vec3 ambient;
out vec4 colour;
void main() {
  float a = texture(frames, tex).a;
  if (a < 0.02) discard;
  colour = to_screen(mix(vec3(0.75, 0.88, 1.0), vec3(1.0), 0.5) * ambient, 0.8 * a);
})";

constexpr const char* k_overlay_vs = R"(#version 330 core
uniform vec4 rect;  // x0, y0, x1, y1 in NDC
out vec2 uv;
void main() {
  vec2 c = vec2(gl_VertexID & 1, (gl_VertexID >> 1) & 1);
  uv = vec2(c.x, 1.0 - c.y);
  gl_Position = vec4(mix(rect.xy, rect.zw, c), 0.0, 1.0);
})";
constexpr const char* k_overlay_fs = R"(#version 330 core
in vec2 uv;
uniform sampler2D text;
out vec4 colour;
void main() { colour = texture(text, uv); })";

GLuint compile(GLenum type, const std::string& source, const char* name) {
  const GLuint s = glCreateShader(type);
  const char* src = source.c_str();
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw Error(std::string("viewer: shader ") + name + " does not compile: " + log);
  }
  return s;
}

/// vs_prefix: prepended to the vertex shader (it then carries the #version line).
GLuint program(const char* vs, const char* fs, const char* name, bool fs_common = true, const char* vs_prefix = "") {
  const GLuint p = glCreateProgram();
  const GLuint v = compile(GL_VERTEX_SHADER, std::string(vs_prefix) + vs, name);
  const GLuint f = compile(GL_FRAGMENT_SHADER, fs_common ? std::string(k_common) + fs : std::string(fs), name);
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  glDeleteShader(v);
  glDeleteShader(f);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw Error(std::string("viewer: shader program ") + name + " does not link: " + log);
  }
  return p;
}

GLint at(GLuint p, const char* name) { return glGetUniformLocation(p, name); }

}  // namespace

struct SceneRenderer::Gl {
  GLuint sky = 0, terrain = 0, water = 0, particles = 0, rain = 0, splash = 0, overlay = 0;
  GLuint empty_vao = 0;
  GLuint terrain_vao = 0, terrain_vbo = 0, mesh_ibo = 0;
  GLsizei mesh_indices = 0;
  GLuint water_vao = 0, water_vbo = 0;
  GLuint bed_tex = 0, depth_tex = 0, speed_tex = 0;
  std::vector<float> depth_upload;
  GLuint particle_vao = 0, particle_vbo = 0;
  GLuint quad_vbo = 0;
  GLuint rain_vao = 0, rain_pos = 0, rain_vel = 0;
  GLuint splash_vao = 0, splash_vbo = 0;
  GLuint env_tex = 0, matte_tex = 0, splash_tex = 0, text_tex = 0, drape_tex = 0;
  int mesh_nx = 0, mesh_ny = 0;
  // The sun's shadow map of the terrain: drawn once (the terrain does not move), depth seen from the sun.
  GLuint shadow_program = 0, shadow_fbo = 0, shadow_tex = 0;
  Eigen::Matrix4f light_vp = Eigen::Matrix4f::Identity();

  ~Gl() {
    for (GLuint p : {sky, terrain, water, particles, rain, splash, overlay, shadow_program}) glDeleteProgram(p);
    glDeleteFramebuffers(1, &shadow_fbo);
    GLuint vaos[] = {empty_vao, terrain_vao, water_vao, particle_vao, rain_vao, splash_vao};
    glDeleteVertexArrays(6, vaos);
    GLuint bufs[] = {terrain_vbo, mesh_ibo, water_vbo, particle_vbo, quad_vbo, rain_pos, rain_vel, splash_vbo};
    glDeleteBuffers(8, bufs);
    GLuint tex[] = {env_tex, matte_tex, splash_tex, text_tex, bed_tex, depth_tex, speed_tex, drape_tex, shadow_tex};
    glDeleteTextures(static_cast<GLsizei>(std::size(tex)), tex);
  }
};

SceneRenderer::SceneRenderer(const terrain::Terrain& terrain, const EnvironmentMap& environment, const RenderOptions& options)
    : m_terrain(terrain), m_options(options), m_gl(std::make_unique<Gl>()) {
  Gl& g = *m_gl;
  g.sky = program(k_sky_vs, k_sky_fs, "sky");
  g.terrain = program(k_terrain_vs, k_terrain_fs, "terrain");
  g.water = program(k_water_vs, k_water_fs, "water");
  g.particles = program(k_particle_vs, k_particle_fs, "particles");
  g.rain = program(k_rain_vs, k_rain_fs, "rain", true, k_strip_common);
  g.splash = program(k_splash_vs, k_splash_fs, "splash", true, k_strip_common);
  g.overlay = program(k_overlay_vs, k_overlay_fs, "overlay", false);
  g.shadow_program = program(k_shadow_vs, k_shadow_fs, "shadow", false);
  glGenVertexArrays(1, &g.empty_vao);

  float lo = INFINITY, hi = -INFINITY;
  for (std::size_t c = 0; c < terrain.elevation.data.size(); ++c)
    if (terrain.valid.data[c]) {
      lo = std::min(lo, terrain.elevation.data[c]);
      hi = std::max(hi, terrain.elevation.data[c]);
    }
  m_base = std::isfinite(lo) ? lo : 0.0f;
  m_top = std::isfinite(hi) ? hi : m_base;
  m_stride = std::max(1, static_cast<int>(std::ceil(static_cast<double>(std::max(terrain.nx(), terrain.ny())) / std::max(2, options.max_mesh_side))));
  build_terrain();
  build_shadow_map();

  // The streak and splash quad: corners (across, along).
  const float quad[] = {-1, 0, 1, 0, -1, 1, 1, 1};
  glGenBuffers(1, &g.quad_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.quad_vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  glGenVertexArrays(1, &g.rain_vao);
  glBindVertexArray(g.rain_vao);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glGenBuffers(1, &g.rain_pos);
  glGenBuffers(1, &g.rain_vel);
  glBindBuffer(GL_ARRAY_BUFFER, g.rain_pos);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(1, 1);
  glBindBuffer(GL_ARRAY_BUFFER, g.rain_vel);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(2, 1);

  glGenVertexArrays(1, &g.splash_vao);
  glBindVertexArray(g.splash_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.quad_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glGenBuffers(1, &g.splash_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.splash_vbo);
  for (GLuint a = 1; a <= 3; ++a) {
    glEnableVertexAttribArray(a);
    glVertexAttribDivisor(a, 1);
  }
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), nullptr);
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glVertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(6 * sizeof(float)));

  glGenVertexArrays(1, &g.particle_vao);
  glBindVertexArray(g.particle_vao);
  glGenBuffers(1, &g.particle_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.particle_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);

  // Textures: the matte, the splash frames, the environment.
  const int matte_size = 64, splash_size = 64;
  const auto matte = drop_matte_texture(matte_size);
  glGenTextures(1, &g.matte_tex);
  glBindTexture(GL_TEXTURE_2D, g.matte_tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, matte_size, matte_size, 0, GL_RED, GL_UNSIGNED_BYTE, matte.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  const auto frames = splash_textures(splash_size);
  glGenTextures(1, &g.splash_tex);
  glBindTexture(GL_TEXTURE_2D_ARRAY, g.splash_tex);
  glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGBA8, splash_size, splash_size, k_splash_categories * k_splash_frames, 0, GL_RGBA,
               GL_UNSIGNED_BYTE, frames.data());
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glGenTextures(1, &g.text_tex);
  glGenTextures(1, &g.env_tex);
  set_environment(environment);
}

SceneRenderer::~SceneRenderer() = default;

Eigen::Vector3f SceneRenderer::world(double x_east, double y_south, double elevation) const {
  const double height = m_terrain.dy * m_terrain.ny();
  return {static_cast<float>(x_east), static_cast<float>(height - y_south),
          static_cast<float>((elevation - m_base) * m_options.vertical_exaggeration)};
}

Eigen::Vector3d SceneRenderer::centre() const {
  return {0.5 * m_terrain.dx * m_terrain.nx(), 0.5 * m_terrain.dy * m_terrain.ny(),
          0.5 * (m_top - m_base) * m_options.vertical_exaggeration};
}

Eigen::Vector3d SceneRenderer::half_extent() const {
  return {0.5 * m_terrain.dx * m_terrain.nx(), 0.5 * m_terrain.dy * m_terrain.ny(), 0.5 * (m_top - m_base) * m_options.vertical_exaggeration};
}

bool SceneRenderer::pick_cell(const OrbitCamera& camera, double ndc_x, double ndc_y, double aspect, int& ix, int& iy) const {
  const Eigen::Matrix4d inv = camera.view_projection(aspect).cast<double>().inverse();
  auto unproject = [&](double z) {
    const Eigen::Vector4d p = inv * Eigen::Vector4d(ndc_x, ndc_y, z, 1.0);
    return Eigen::Vector3d(p.head<3>() / p.w());
  };
  const Eigen::Vector3d a = unproject(-1.0), b = unproject(1.0);
  const double length = (b - a).norm();
  const Eigen::Vector3d dir = (b - a) / length;
  const double step = 0.25 * std::min(m_terrain.dx, m_terrain.dy);
  const double height = m_terrain.dy * m_terrain.ny();
  const double top = (m_top - m_base) * m_options.vertical_exaggeration;
  // Skip to where the ray comes down to the terrain's top, then march.
  double s = 0;
  if (a.z() > top && dir.z() < 0) s = (a.z() - top) / -dir.z();
  for (int k = 0; s < length && k < 4000000; ++k, s += step) {
    const Eigen::Vector3d q = a + s * dir;
    if (q.z() < -1e-3 && dir.z() < 0) return false;  // below the lowest terrain: it missed
    const int cx = static_cast<int>(std::floor(q.x() / m_terrain.dx));
    const int cy = static_cast<int>(std::floor((height - q.y()) / m_terrain.dy));  // rows run south
    if (cx < 0 || cy < 0 || cx >= m_terrain.nx() || cy >= m_terrain.ny() || !m_terrain.valid.at(cx, cy)) continue;
    const double z = (m_terrain.elevation.at(cx, cy) - m_base) * m_options.vertical_exaggeration;
    if (q.z() <= z) {
      ix = cx;
      iy = cy;
      return true;
    }
  }
  return false;
}

double SceneRenderer::radius() const { return 0.5 * std::hypot(m_terrain.dx * m_terrain.nx(), m_terrain.dy * m_terrain.ny()); }

void SceneRenderer::build_shadow_map() {
  Gl& g = *m_gl;
  constexpr int size = k_shadow_map_size;
  // The sun's orthographic view of the terrain's box, from beyond it along k_sun_direction.
  const Eigen::Vector3d c = centre(), half = half_extent();
  const double r = half.norm() + 1.0;
  const Eigen::Vector3d sun = k_sun_direction.normalized();
  const Eigen::Vector3d eye = c + 2.0 * r * sun;
  const Eigen::Matrix4d view = look_along(eye, -sun);
  Eigen::Matrix4d proj = Eigen::Matrix4d::Identity();
  const double near = r, far = 3.0 * r;
  proj(0, 0) = 1 / r;
  proj(1, 1) = 1 / r;
  proj(2, 2) = -2 / (far - near);
  proj(2, 3) = -(far + near) / (far - near);
  g.light_vp = (proj * view).cast<float>();
  glGenTextures(1, &g.shadow_tex);
  glBindTexture(GL_TEXTURE_2D, g.shadow_tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, size, size, 0, GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  GLint previous = 0;
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous);
  GLint viewport[4];
  glGetIntegerv(GL_VIEWPORT, viewport);
  glGenFramebuffers(1, &g.shadow_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, g.shadow_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, g.shadow_tex, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw Error("viewer: the shadow map's framebuffer is not complete");
  glViewport(0, 0, size, size);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(2.0f, 4.0f);  // against self-shadowing of the lit slopes
  glUseProgram(g.shadow_program);
  glUniformMatrix4fv(at(g.shadow_program, "light_vp"), 1, GL_FALSE, g.light_vp.data());
  glBindVertexArray(g.terrain_vao);
  glDrawElements(GL_TRIANGLES, g.mesh_indices, GL_UNSIGNED_INT, nullptr);
  glDisable(GL_POLYGON_OFFSET_FILL);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous));
  glViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
}

void SceneRenderer::set_drape(const std::vector<std::uint8_t>& rgb) {
  const std::size_t cells = m_terrain.elevation.size();
  if (rgb.size() != 3 * cells)
    throw Error("viewer: a drape of " + std::to_string(rgb.size()) + " bytes; expected 3 per DEM cell (" + std::to_string(3 * cells) + ")");
  Gl& g = *m_gl;
  if (g.drape_tex == 0) glGenTextures(1, &g.drape_tex);
  glBindTexture(GL_TEXTURE_2D, g.drape_tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, m_terrain.nx(), m_terrain.ny(), 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void SceneRenderer::set_environment(const EnvironmentMap& environment) {
  glBindTexture(GL_TEXTURE_2D, m_gl->env_tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, environment.width, environment.height, 0, GL_RGB, GL_FLOAT, environment.rgb.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  m_env_sh = project_environment(environment);
}

namespace {
/// Vertices of a decimated grid mesh: per vertex position, normal and one scalar (7 floats).
struct MeshBuilder {
  const terrain::Terrain& t;
  int stride, mx, my;
  [[nodiscard]] int cell_x(int i) const { return std::min(i * stride, t.nx() - 1); }
  [[nodiscard]] int cell_y(int j) const { return std::min(j * stride, t.ny() - 1); }
};
}  // namespace

void SceneRenderer::build_terrain() {
  Gl& g = *m_gl;
  const terrain::Terrain& t = m_terrain;
  const int mx = (t.nx() + m_stride - 1) / m_stride, my = (t.ny() + m_stride - 1) / m_stride;
  g.mesh_nx = mx;
  g.mesh_ny = my;
  const MeshBuilder mb{t, m_stride, mx, my};
  const float span = m_top > m_base ? m_top - m_base : 1.0f;
  auto elev = [&](int i, int j) { return t.elevation.at(mb.cell_x(std::clamp(i, 0, mx - 1)), mb.cell_y(std::clamp(j, 0, my - 1))); };
  std::vector<float> v(static_cast<std::size_t>(mx) * my * 7);
  const double sx = t.dx * m_stride, sy = t.dy * m_stride, ex = m_options.vertical_exaggeration;
  for (int j = 0; j < my; ++j)
    for (int i = 0; i < mx; ++i) {
      float* p = v.data() + (static_cast<std::size_t>(j) * mx + i) * 7;
      const int cx = mb.cell_x(i), cy = mb.cell_y(j);
      const Eigen::Vector3f w = world((cx + 0.5) * t.dx, (cy + 0.5) * t.dy, t.elevation.at(cx, cy));
      const Eigen::Vector3f n = height_field_normal(elev, i, j, ex / sx, ex / sy).cast<float>();
      p[0] = w.x();
      p[1] = w.y();
      p[2] = w.z();
      p[3] = n.x();
      p[4] = n.y();
      p[5] = n.z();
      p[6] = (t.elevation.at(cx, cy) - m_base) / span;
    }
  std::vector<unsigned> idx;
  idx.reserve(static_cast<std::size_t>(mx) * my * 6);
  for (int j = 0; j + 1 < my; ++j)
    for (int i = 0; i + 1 < mx; ++i) {
      const bool ok = t.valid.at(mb.cell_x(i), mb.cell_y(j)) && t.valid.at(mb.cell_x(i + 1), mb.cell_y(j)) &&
                      t.valid.at(mb.cell_x(i), mb.cell_y(j + 1)) && t.valid.at(mb.cell_x(i + 1), mb.cell_y(j + 1));
      if (!ok) continue;  // nodata leaves a hole
      const unsigned a = static_cast<unsigned>(j * mx + i), b = a + 1, c = a + static_cast<unsigned>(mx), d = c + 1;
      idx.insert(idx.end(), {a, c, b, b, c, d});
    }
  g.mesh_indices = static_cast<GLsizei>(idx.size());
  glGenVertexArrays(1, &g.terrain_vao);
  glBindVertexArray(g.terrain_vao);
  glGenBuffers(1, &g.terrain_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.terrain_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
  glGenBuffers(1, &g.mesh_ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.mesh_ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(unsigned)), idx.data(), GL_STATIC_DRAW);
  // Per vertex: position (3), normal (3), height 0..1 (1).
  for (GLuint a = 0; a < 3; ++a) glEnableVertexAttribArray(a);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float), nullptr);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, 7 * sizeof(float), reinterpret_cast<void*>(6 * sizeof(float)));
  // The water shares the index buffer; its vertices are (world x, y, column, row), fixed, and the bed's
  // world z is a texture: the vertex shader adds the depth texture of each frame.
  std::vector<float> wv(static_cast<std::size_t>(mx) * my * 4), bed(static_cast<std::size_t>(mx) * my);
  for (int j = 0; j < my; ++j)
    for (int i = 0; i < mx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * mx + i;
      const Eigen::Vector3f w = world((mb.cell_x(i) + 0.5) * t.dx, (mb.cell_y(j) + 0.5) * t.dy, t.elevation.at(mb.cell_x(i), mb.cell_y(j)));
      wv[4 * k] = w.x();
      wv[4 * k + 1] = w.y();
      wv[4 * k + 2] = static_cast<float>(i);
      wv[4 * k + 3] = static_cast<float>(j);
      bed[k] = w.z();
    }
  glGenVertexArrays(1, &g.water_vao);
  glBindVertexArray(g.water_vao);
  glGenBuffers(1, &g.water_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.water_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(wv.size() * sizeof(float)), wv.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.mesh_ibo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
  auto float_texture = [&](GLuint& tex, const float* data) {
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, mx, my, 0, GL_RED, GL_FLOAT, data);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  };
  float_texture(g.bed_tex, bed.data());
  g.depth_upload.assign(bed.size(), 0.0f);
  float_texture(g.depth_tex, g.depth_upload.data());
  float_texture(g.speed_tex, g.depth_upload.data());
}

void SceneRenderer::update_water(const core::Grid<float>& depth, const core::Grid<float>* speed) {
  Gl& g = *m_gl;
  const MeshBuilder mb{m_terrain, m_stride, g.mesh_nx, g.mesh_ny};
  auto upload = [&](const core::Grid<float>& grid, GLuint tex) {
    for (int j = 0; j < g.mesh_ny; ++j)
      for (int i = 0; i < g.mesh_nx; ++i) {
        const float v = grid.at(mb.cell_x(i), mb.cell_y(j));
        g.depth_upload[static_cast<std::size_t>(j) * g.mesh_nx + i] = std::isfinite(v) && v > 0 ? v : 0.0f;
      }
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g.mesh_nx, g.mesh_ny, GL_RED, GL_FLOAT, g.depth_upload.data());
  };
  if (speed && m_options.water_colours == WaterColours::Speed) upload(*speed, g.speed_tex);
  upload(depth, g.depth_tex);
}

void SceneRenderer::draw(const FrameData& f, const OrbitCamera& camera, int width, int height) {
  Gl& g = *m_gl;
  const double aspect = static_cast<double>(width) / std::max(1, height);
  const Eigen::Matrix4f vp = camera.view_projection(aspect);
  const Eigen::Matrix4f inv_vp = vp.inverse();
  const Eigen::Vector3f eye = camera.eye().cast<float>();
  glViewport(0, 0, width, height);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, g.env_tex);

  // Sky.
  glDisable(GL_DEPTH_TEST);
  if (m_options.sky) {
    glUseProgram(g.sky);
    glUniform1i(at(g.sky, "env_map"), 0);
    glUniformMatrix4fv(at(g.sky, "inv_vp"), 1, GL_FALSE, inv_vp.data());
    glBindVertexArray(g.empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }

  // Terrain.
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glUseProgram(g.terrain);
  glUniformMatrix4fv(at(g.terrain, "vp"), 1, GL_FALSE, vp.data());
  const Eigen::Vector3f sun = k_sun_direction.normalized().cast<float>();
  glUniform3fv(at(g.terrain, "sun"), 1, sun.data());
  glUniform2f(at(g.terrain, "extent"), static_cast<float>(m_terrain.dx * m_terrain.nx()), static_cast<float>(m_terrain.dy * m_terrain.ny()));
  glUniform1i(at(g.terrain, "has_drape"), g.drape_tex != 0 ? 1 : 0);
  glUniformMatrix4fv(at(g.terrain, "light_vp"), 1, GL_FALSE, g.light_vp.data());
  glUniform1f(at(g.terrain, "shadow_texel"), 1.0f / k_shadow_map_size);
  glActiveTexture(GL_TEXTURE5);
  glBindTexture(GL_TEXTURE_2D, g.shadow_tex);
  glUniform1i(at(g.terrain, "shadow_map"), 5);
  glActiveTexture(GL_TEXTURE0);
  if (g.drape_tex != 0) {
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_2D, g.drape_tex);
    glUniform1i(at(g.terrain, "drape"), 4);
    glActiveTexture(GL_TEXTURE0);
  }
  glBindVertexArray(g.terrain_vao);
  glDrawElements(GL_TRIANGLES, g.mesh_indices, GL_UNSIGNED_INT, nullptr);

  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  // Water: the carpet, or the SPH particles.
  if (m_options.show_particles && f.particle_xyz && !f.particle_xyz->empty()) {
    glEnable(GL_PROGRAM_POINT_SIZE);
    glUseProgram(g.particles);
    glUniformMatrix4fv(at(g.particles, "vp"), 1, GL_FALSE, vp.data());
    const double p11 = camera.fov_deg > 0 ? 1 / std::tan(0.5 * camera.fov_deg * std::numbers::pi / 180) : 1 / camera.distance;
    glUniform1f(at(g.particles, "size_scale"), static_cast<float>(f.particle_radius_m * p11 * height));
    glBindVertexArray(g.particle_vao);
    glBindBuffer(GL_ARRAY_BUFFER, g.particle_vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(f.particle_xyz->size() * sizeof(float)), f.particle_xyz->data(), GL_STREAM_DRAW);
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(f.particle_xyz->size() / 3));
  } else if (m_options.water && f.depth) {
    const bool by_speed = m_options.water_colours == WaterColours::Speed;
    if (by_speed && (!f.speed || f.speed->size() != f.depth->size()))
      throw Error("viewer: the speed colours need the speed on the depth's grid, and this frame has none");
    update_water(*f.depth, f.speed);
    // Only the legend colours need the tops: a scan of every cell.
    if (m_options.depth_top_m > 0) {
      m_depth_top = m_options.depth_top_m;
    } else if (m_options.water_colours == WaterColours::Depth) {
      m_depth_top = std::max(m_depth_top, report::nice_ceiling(std::max(0.1, products::largest_depth(m_terrain, *f.depth))));
    }
    if (m_options.speed_top_m_s > 0) {
      m_speed_top = m_options.speed_top_m_s;
    } else if (by_speed) {
      float fastest = 0.1f;
      for (std::size_t c = 0; c < f.speed->size(); ++c)
        if (f.depth->data[c] >= m_options.wet_threshold_m && std::isfinite(f.speed->data[c])) fastest = std::max(fastest, f.speed->data[c]);
      m_speed_top = std::max(m_speed_top, report::nice_ceiling(fastest));
    }
    glUseProgram(g.water);
    glUniform1i(at(g.water, "env_map"), 0);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, g.bed_tex);
    glUniform1i(at(g.water, "bed"), 2);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, g.depth_tex);
    glUniform1i(at(g.water, "depth"), 3);
    glActiveTexture(GL_TEXTURE6);
    glBindTexture(GL_TEXTURE_2D, g.speed_tex);
    glUniform1i(at(g.water, "speed"), 6);
    glActiveTexture(GL_TEXTURE0);
    glUniform1f(at(g.water, "exaggeration"), static_cast<float>(m_options.vertical_exaggeration));
    glUniform2f(at(g.water, "spacing"), static_cast<float>(m_terrain.dx * m_stride), static_cast<float>(m_terrain.dy * m_stride));
    glUniformMatrix4fv(at(g.water, "vp"), 1, GL_FALSE, vp.data());
    glUniform3fv(at(g.water, "eye"), 1, eye.data());
    glUniform1f(at(g.water, "wet"), static_cast<float>(m_options.wet_threshold_m));
    const std::vector<report::RampStop> ramp = by_speed ? report::scaled(report::speed_ramp(), 0.0, m_speed_top)
                                                        : report::scaled(report::depth_ramp(), 0.0, m_depth_top);
    const int stops = static_cast<int>(std::min<std::size_t>(ramp.size(), 8));
    std::vector<float> at_m(8, 0.0f), srgb(24, 0.0f);
    for (int k = 0; k < stops; ++k) {
      at_m[k] = static_cast<float>(ramp[k].value);
      srgb[3 * k] = static_cast<float>(ramp[k].colour.r);
      srgb[3 * k + 1] = static_cast<float>(ramp[k].colour.g);
      srgb[3 * k + 2] = static_cast<float>(ramp[k].colour.b);
    }
    glUniform1i(at(g.water, "by_ramp"), by_speed ? 2 : (m_options.water_colours == WaterColours::Depth ? 1 : 0));
    glUniform1i(at(g.water, "ramp_n"), stops);
    glUniform1fv(at(g.water, "ramp_at"), 8, at_m.data());
    glUniform3fv(at(g.water, "ramp_srgb"), 8, srgb.data());
    glBindVertexArray(g.water_vao);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDrawElements(GL_TRIANGLES, g.mesh_indices, GL_UNSIGNED_INT, nullptr);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  }

  glDepthMask(GL_FALSE);
  const Eigen::Vector3d ambient = m_env_sh.row(0).transpose() * (0.5 / std::sqrt(std::numbers::pi));  // the map's mean radiance
  // Splashes.
  if (m_options.splashes && f.splashes && !f.splashes->empty()) {
    std::vector<float> inst;
    inst.reserve(f.splashes->size() * 8);
    for (const Splash& s : *f.splashes) {
      const int age = f.frame - s.born_frame;
      if (age < 0 || age >= k_splash_frames) continue;
      inst.insert(inst.end(), {s.position.x(), s.position.y(), s.position.z(), s.normal.x(), s.normal.y(), s.normal.z(),
                               static_cast<float>(s.category), static_cast<float>(age)});
    }
    if (!inst.empty()) {
      glUseProgram(g.splash);
      glUniformMatrix4fv(at(g.splash, "vp"), 1, GL_FALSE, vp.data());
      glUniform3fv(at(g.splash, "eye"), 1, eye.data());
      glUniform1f(at(g.splash, "size"), static_cast<float>(0.35 * std::min(m_terrain.dx, m_terrain.dy)));
      const Eigen::Vector3f amb = ambient.cast<float>();
      glUniform3fv(at(g.splash, "ambient"), 1, amb.data());
      glActiveTexture(GL_TEXTURE1);
      glBindTexture(GL_TEXTURE_2D_ARRAY, g.splash_tex);
      glUniform1i(at(g.splash, "frames"), 1);
      glBindVertexArray(g.splash_vao);
      glBindBuffer(GL_ARRAY_BUFFER, g.splash_vbo);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(inst.size() * sizeof(float)), inst.data(), GL_STREAM_DRAW);
      glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(inst.size() / 8));
      glActiveTexture(GL_TEXTURE0);
    }
  }
  // Rain streaks, lit by PRT.
  m_drawn_drops = 0;
  if (m_options.rain && f.drop_xyz && f.drop_velocity && !f.drop_xyz->empty()) {
    glUseProgram(g.rain);
    glUniformMatrix4fv(at(g.rain, "vp"), 1, GL_FALSE, vp.data());
    glUniform3fv(at(g.rain, "eye"), 1, eye.data());
    // At landscape scale a streak of the drop's own size is far below a pixel: it is drawn at least
    // 0.8 pixels wide and 6 pixels long at the camera's target (metres per pixel there), so the rain
    // reads as a veil of streaks; near the camera they are larger, as rain is.
    const double metres_per_px = camera.fov_deg > 0 ? 2.0 * camera.distance * std::tan(0.5 * camera.fov_deg * std::numbers::pi / 180) / height
                                                    : 2.0 * camera.distance / height;
    const double streak_width = std::max(f.drop_diameter_m * m_options.drop_scale, 0.8 * metres_per_px);
    const double exposure = std::max(m_options.exposure_s, 6.0 * metres_per_px / k_drawn_fall_speed_m_s);
    glUniform1f(at(g.rain, "exposure"), static_cast<float>(exposure));
    glUniform1f(at(g.rain, "width"), static_cast<float>(streak_width));
    std::vector<float> sh(k_sh_count * 3);
    for (int k = 0; k < k_sh_count; ++k)
      for (int c = 0; c < 3; ++c) sh[static_cast<std::size_t>(3 * k + c)] = static_cast<float>(m_env_sh(k, c));
    glUniform3fv(at(g.rain, "sh_env"), k_sh_count, sh.data());
    const Eigen::Vector4f z = m_rtf.zonal().cast<float>();
    glUniform4fv(at(g.rain, "zonal"), 1, z.data());
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, g.matte_tex);
    glUniform1i(at(g.rain, "matte"), 1);
    // The streaks one frame can hold: a streak covers about width x length pixels at the target.
    const std::size_t drops = f.drop_xyz->size() / 3;
    const double streak_px = (streak_width / metres_per_px) * (exposure * k_drawn_fall_speed_m_s / metres_per_px);
    const double room = m_options.rain_coverage * width * height / std::max(1.0, streak_px);
    const std::vector<float>*xyz = f.drop_xyz, *velocity = f.drop_velocity;
    std::vector<float> thin_xyz, thin_velocity;
    if (m_options.rain_coverage > 0 && static_cast<double>(drops) > room) {
      // Drop i is drawn when a hash of i falls below the kept share: an even subset, the same each frame.
      const auto keep = static_cast<std::uint32_t>(std::min(1.0, room / static_cast<double>(drops)) * 4294967295.0);
      for (std::size_t i = 0; i < drops; ++i) {
        std::uint32_t x = static_cast<std::uint32_t>(i) * 2654435761u;
        x ^= x >> 16;
        x *= 2246822519u;
        x ^= x >> 13;
        if (x > keep) continue;
        thin_xyz.insert(thin_xyz.end(), xyz->begin() + 3 * i, xyz->begin() + 3 * i + 3);
        thin_velocity.insert(thin_velocity.end(), velocity->begin() + 3 * i, velocity->begin() + 3 * i + 3);
      }
      xyz = &thin_xyz;
      velocity = &thin_velocity;
    }
    m_drawn_drops = xyz->size() / 3;
    glBindVertexArray(g.rain_vao);
    glBindBuffer(GL_ARRAY_BUFFER, g.rain_pos);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(xyz->size() * sizeof(float)), xyz->data(), GL_STREAM_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, g.rain_vel);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(velocity->size() * sizeof(float)), velocity->data(), GL_STREAM_DRAW);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(xyz->size() / 3));
    glActiveTexture(GL_TEXTURE0);
  }
  glDepthMask(GL_TRUE);

  // Overlay, 8 pixels from the top left corner.
  if (!f.overlay.empty()) {
    const TextImage img = render_text(f.overlay, height >= 600 ? 2 : 1);
    draw_text(img, 8.0f, static_cast<float>(height - 8 - img.height), width, height);
  }
  if (m_options.water_colours != WaterColours::Shaded && m_options.water && !m_options.show_particles && !f.overlay.empty())
    draw_legend(width, height);
  glDisable(GL_BLEND);
  glBindVertexArray(0);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) throw Error("viewer: OpenGL error " + std::to_string(err) + " while drawing a frame");
}

/// The depth or speed colours' legend in the lower right corner: a bar of the ramp (drawn by scissored
/// clears) and its ticks in metres or metres per second.
void SceneRenderer::draw_legend(int width, int height) {
  const int scale = height >= 600 ? 2 : 1;
  const int bar_w = 14 * scale, bar_h = std::min(height / 3, 160 * scale), margin = 16;
  const int x0 = width - margin - bar_w - 60 * scale, y0 = margin + 10 * scale;
  const bool by_speed = m_options.water_colours == WaterColours::Speed;
  const double top = by_speed ? m_speed_top : m_depth_top;
  const std::vector<report::RampStop> ramp = by_speed ? report::scaled(report::speed_ramp(), 0.0, top)
                                                      : report::scaled(report::depth_ramp(), 0.0, top);
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0 - 4, y0 - 4, bar_w + 8, bar_h + 8);
  glClearColor(0.1f, 0.1f, 0.1f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  const int steps = 32;
  for (int k = 0; k < steps; ++k) {
    const report::Rgb c = report::ramp_colour(ramp, (k + 0.5) / steps * top);
    const int ya = y0 + bar_h * k / steps, yb = y0 + bar_h * (k + 1) / steps;
    glScissor(x0, ya, bar_w, yb - ya);
    glClearColor(static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  glDisable(GL_SCISSOR_TEST);
  glClearColor(0, 0, 0, 1);
  // Ticks at the top, the middle and zero, in metres.
  auto label = [&](const std::string& text, int x_px, int y_centre_px) {
    const TextImage img = render_text(text, scale);
    draw_text(img, static_cast<float>(x_px), static_cast<float>(y_centre_px) - 0.5f * static_cast<float>(img.height), width, height);
  };
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return std::string(text);
  };
  label(number(top) + (by_speed ? " m/s" : " m"), x0 + bar_w + 6, y0 + bar_h);
  label(number(0.5 * top), x0 + bar_w + 6, y0 + bar_h / 2);
  label("0", x0 + bar_w + 6, y0);
  label(by_speed ? "speed" : "depth", x0 - 2, y0 + bar_h + 14 * scale);
}

void SceneRenderer::draw_text(const TextImage& img, float x_px, float y_px, int width, int height) {
  Gl& g = *m_gl;
  glDisable(GL_DEPTH_TEST);
  glBindTexture(GL_TEXTURE_2D, g.text_tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, img.width, img.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glUseProgram(g.overlay);
  glUniform1i(at(g.overlay, "text"), 0);
  const auto fw = static_cast<float>(width), fh = static_cast<float>(height);
  const float x0 = -1 + 2.0f * x_px / fw, y0 = -1 + 2.0f * y_px / fh;
  glUniform4f(at(g.overlay, "rect"), x0, y0, x0 + 2.0f * static_cast<float>(img.width) / fw, y0 + 2.0f * static_cast<float>(img.height) / fh);
  glBindVertexArray(g.empty_vao);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glEnable(GL_DEPTH_TEST);
}

OffscreenTarget::OffscreenTarget(int width, int height) : m_width(width), m_height(height) {
  glGenFramebuffers(1, &m_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m_fbo);
  glGenRenderbuffers(1, &m_colour);
  glBindRenderbuffer(GL_RENDERBUFFER, m_colour);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m_colour);
  glGenRenderbuffers(1, &m_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, m_depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("viewer: an offscreen framebuffer of " + std::to_string(width) + " x " + std::to_string(height) +
                " pixels is not complete; expected a smaller size");
}

OffscreenTarget::~OffscreenTarget() {
  glDeleteFramebuffers(1, &m_fbo);
  glDeleteRenderbuffers(1, &m_colour);
  glDeleteRenderbuffers(1, &m_depth);
}

void OffscreenTarget::bind() const { glBindFramebuffer(GL_FRAMEBUFFER, m_fbo); }

std::vector<std::uint8_t> OffscreenTarget::read_rgba() const {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(m_width) * m_height * 4);
  bind();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, m_width, m_height, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
  flip_rows(px, m_width, m_height);  // GL's row 0 is the bottom
  return px;
}

}  // namespace rainflood::viewer
