// meshbits: headless rendering and comparison — "is my payload visible?" answered with a picture
// and a number (docs/render.md).
//
// render() traces one primary ray per pixel with Embree 3 (16-ray packets, TBB over tiles) through
// an auto-framed camera, supersamples the pixels on discontinuities (antialiasing), and shades the
// hit with smooth vertex normals, one directional light and an ambient term, optionally multiplied
// by per-vertex ambient occlusion or a base-colour texture. compare_images() and compare_geometry()
// measure what an encode changed.
//
// Conventions: right-handed world, +y up. Views are given as azimuth/elevation of the camera
// around the framed box: front = camera on +z looking at -z (azimuth 0, elevation 0), side =
// camera on +x (azimuth 90), top = camera on +y (elevation 90), iso = azimuth 45, elevation
// 35.26 (the (1,1,1) direction). Image row 0 is the top row; pixels are RGBA8, non-premultiplied,
// the colour values written as computed (no gamma curve).
//
// Implemented in src/render/ (Embree 3, TBB, stb for PNG); this header needs only the standard
// library. Every function returns Result<T> and never throws for bad data.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "meshbits/core/mesh.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

// ---- camera ------------------------------------------------------------------------------------

struct View {
  double azimuth_deg = 45;                    // rotation of the camera about +y, from +z towards +x
  double elevation_deg = 35.264389682754654;  // above the xz plane, -90..90
};

// Parses "iso", "front", "back", "side", "left", "top", "bottom" or "AZ,EL" (degrees, finite,
// |EL| <= 90). kInvalidArgument with a message naming the accepted forms otherwise.
Result<View> parse_view(std::string_view text);

// An axis-aligned box (min, max); empty when min > max on any axis.
struct Box {
  std::array<double, 3> min{0, 0, 0}, max{-1, -1, -1};
  bool empty() const { return min[0] > max[0] || min[1] > max[1] || min[2] > max[2]; }
  double diagonal() const;
};

enum class Projection { kPerspective, kOrthographic };

// Where the camera is: a pinhole (perspective) or a parallel projection (orthographic).
struct Camera {
  std::array<double, 3> eye{0, 0, 1};
  std::array<double, 3> forward{0, 0, -1};  // unit, towards the scene
  std::array<double, 3> right{1, 0, 0};     // unit, image +x
  std::array<double, 3> up{0, 1, 0};        // unit, image -row
  Projection projection = Projection::kPerspective;
  // Half extent of the image plane at distance 1 (perspective: tan(half vertical field of view))
  // or in world units (orthographic), vertically; horizontally times width/height.
  double half_height = 0.2679491924311227;  // tan(15 degrees)
};

// Frames `box` for a width x height image: the camera looks at the box centre (or `target`) from
// the view's direction, far enough that the box's bounding sphere fits the shorter image side
// with a 5% margin; `zoom` > 1 narrows the image around the target by that factor (for close
// views), keeping the eye where zoom 1 puts it. Perspective: 30 degree vertical field of view
// (the shorter side's). Orthographic: the sphere's diameter x 1.05 spans the shorter side.
// A degenerate box (one point) frames a sphere of radius 1. Cost: O(1).
Camera frame_camera(const Box& box, const View& view, uint32_t width, uint32_t height,
                    Projection projection = Projection::kPerspective, double zoom = 1,
                    std::optional<std::array<double, 3>> target = std::nullopt);

// The primary ray of pixel (x, y) (through its centre): origin and unit direction in world space,
// exactly as render() traces it (float32). For tests and the benchmark's reference loop.
void camera_ray(const Camera& camera, uint32_t width, uint32_t height, uint32_t x, uint32_t y,
                float origin[3], float direction[3]);
// The ray through image point (px, py) in pixel units (pixel (x, y) covers [x, x+1) x [y, y+1);
// its centre is (x + 0.5, y + 0.5), where this gives exactly camera_ray()'s ray). Antialiasing
// samples use it.
void camera_ray_at(const Camera& camera, uint32_t width, uint32_t height, double px, double py,
                   float origin[3], float direction[3]);

// ---- images ------------------------------------------------------------------------------------

struct Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4 bytes, row 0 at the top
  bool empty() const { return width == 0 || height == 0; }
};

// PNG bytes of `image` (8-bit RGBA, stb_image_write; the same image always gives the same bytes).
// kInvalidArgument when the sizes do not match or the image is empty. Cost: O(pixels).
Result<std::vector<uint8_t>> encode_png(const Image& image);
// Decodes PNG or JPEG bytes (stb_image) into RGBA8. kParseError with stb's reason for bad data,
// kUnsupported above 16384 x 16384 pixels. Cost: O(pixels).
Result<Image> decode_image(std::span<const uint8_t> bytes);

// ---- scenes ------------------------------------------------------------------------------------

// One drawable triangle mesh. The spans are borrowed for the duration of render().
struct RenderMesh {
  std::span<const float> positions;     // x,y,z per vertex (finite)
  std::span<const uint32_t> triangles;  // 3 vertex numbers per triangle
  // Column-major local-to-world transform (glTF convention), applied before `offset`.
  std::array<float, 16> transform{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::array<float, 3> offset{0, 0, 0};             // world translation (exploded fragments)
  std::array<float, 3> color{0.80f, 0.80f, 0.78f};  // linear 0..1, surface faces
  // Optional, one per triangle: 1 = interior (a cut face), drawn flat in `interior_color`; 0 =
  // surface. Surface smooth normals come from surface faces only.
  std::span<const uint8_t> interior;
  std::array<float, 3> interior_color{0.93f, 0.62f, 0.35f};
  std::span<const float> vertex_ao;  // optional, one per vertex, 0..1: multiplies the shading
  // Optional texture: u,v per vertex (glTF TEXCOORD_n: v down, image row 0 at v = 0), and the
  // base-colour image it samples, which then replaces `color`: bilinear between the four nearest
  // texel centres, repeat wrapping, filtered in linear light (the texels are sRGB: decoded,
  // blended, encoded back), then times the shading like `color`.
  std::span<const float> uv;
  // Or per triangle corner: 6 values per triangle (u, v of its 3 corners), as a file's
  // SurfaceAttributes hold them (UV seams kept). Give uv or corner_uv, not both.
  std::span<const float> corner_uv;
  const Image* texture = nullptr;
  // Multiplies the texel in linear light (glTF baseColorFactor), before the sRGB encoding.
  std::array<float, 4> texture_factor{1, 1, 1, 1};
};

// A mesh file's textured look, ready for render(): its triangles split by instance and material,
// each part with its base colour texture (the corner UVs of the material's TEXCOORD_n) or, without
// one, its base colour factor as `color`. `meshes` borrows from the other members: keep the scene
// alive (it may be moved, not copied) while rendering.
struct TexturedScene {
  std::vector<Image> images;  // one per material (empty when it has no texture)
  std::vector<std::vector<uint32_t>> triangles;
  std::vector<std::vector<float>> corner_uv;
  std::vector<RenderMesh> meshes;  // the parts, per instance, materials ascending
  size_t textured = 0;             // parts drawn with a texture

  TexturedScene() = default;
  TexturedScene(TexturedScene&&) = default;
  TexturedScene& operator=(TexturedScene&&) = default;
  TexturedScene(const TexturedScene&) = delete;
  TexturedScene& operator=(const TexturedScene&) = delete;
};

// `mesh` (placed by its instances, with optional per-vertex AO as render_meshes() takes it) drawn
// with `attributes` and `materials` (MeshFile::surface_attributes() and materials() of its file).
// A material's texture is used when it has one (width x height x 4 bytes) and `attributes` has its
// TEXCOORD_n with 2 components per corner. Errors: kUnsupported when no material is drawn with a
// texture ("no material has a readable base colour texture with its texture coordinates");
// kInvalidMesh when an instance's range or `attributes.materials` does not match the triangles.
// Cost: O(triangles + texels) copies.
Result<TexturedScene> textured_scene(const Mesh& mesh, const SurfaceAttributes& attributes,
                                     std::span<const MaterialInfo> materials,
                                     std::span<const float> vertex_ao = {});

struct RenderOptions {
  uint32_t width = 1024, height = 1024;  // 1..16384 each
  View view{};
  Projection projection = Projection::kPerspective;
  double zoom = 1;                              // frame_camera(): > 1 magnifies around the target
  std::optional<std::array<double, 3>> target;  // look-at point (default: the framed box centre)
  // Box to frame (default: the scene's world box). compare() frames both inputs on the first's.
  std::optional<Box> frame;
  std::optional<Camera> camera;  // overrides the framing entirely
  // Direction towards the light in camera space (x right, y up, z towards the viewer).
  std::array<float, 3> light{-0.35f, 0.55f, 0.76f};
  float ambient = 0.25f;  // shade = ambient + (1 - ambient) * max(0, n . light)
  std::array<uint8_t, 4> background{242, 242, 242, 255};
  unsigned threads = 0;  // 0 = all available; never changes the pixels
  // Antialiasing (adaptive supersampling). A first pass traces one ray per pixel centre; a pixel
  // whose value is discontinuous with one of its 4 neighbours (one hits and the other misses, they
  // hit different drawables, their colours differ by more than 2/255 in a channel, or their depths
  // by more than 1%) is traced again with samples x samples stratified samples (one jittered
  // sample per cell of an N x N grid over the pixel, the jitter a fixed hash of the pixel and the
  // cell, so equal in every render) and set to their mean (a box filter). 1 = one sample per
  // pixel (no antialiasing). 1..32. The default, 32 (1024 rays on an edge pixel, so one ray that
  // changes sides moves the pixel by at most 0.19/255), is what the default-tolerance promise was
  // measured with (docs/render.md).
  uint32_t samples = 32;
  // Optional: width * height flags, nonzero = supersample this pixel too (whatever the first pass
  // finds). render_pair() passes the union of both inputs' masks, so both images are sampled at
  // the same points. Empty = none. Ignored when samples == 1.
  std::span<const uint8_t> supersample;
  // Wireframe: triangle edges drawn over the shading in `wire_color`, `wire_width` pixels wide on
  // the screen (the hit point, placed by Embree's barycentrics, and the triangle's corners are
  // projected to the image; a hit within wire_width / 2 pixels of a projected edge is on the
  // line), so the width is the same at every distance and angle. Off by default (the CLI's
  // --wireframe-free).
  bool wireframe = false;
  float wire_width = 1.0f;  // pixels, 0.25..16
  std::array<float, 3> wire_color{0.10f, 0.10f, 0.12f};
};

// Renders the meshes (two-sided, smooth-shaded) into a width x height RGBA8 image. Deterministic:
// the pixels depend only on the inputs and options (not on `threads` or scheduling): every pixel
// is computed once by one thread from its own rays. Cost: an Embree BVH build (~100 bytes per
// triangle, +36 for a scene of one mesh: its corner normals) plus one ray per pixel, traced and
// shaded 16 at a time (4x4 pixel blocks) in 32x32 tiles with TBB,
// plus samples^2 rays per discontinuity pixel (a few percent of the image for a framed mesh;
// 9 bytes per pixel for the first pass's hit records and the mask when samples > 1).
// Errors: kInvalidArgument (image size outside 1..16384, a NaN option, span sizes that do not
// match), kInvalidMesh (non-finite positions or transforms, indices out of range),
// kUnsupported (Embree could not start).
// Wall-clock milliseconds of render()'s phases, filled when a pointer is given.
struct RenderTimings {
  double build_ms = 0;      // world positions, normals, Embree BVH
  double trace_ms = 0;      // first pass: one ray per pixel, rtcIntersect16, shading, pixels
  double antialias_ms = 0;  // discontinuity mask and the supersampled pixels
  uint64_t supersampled_pixels = 0;  // pixels traced with samples x samples rays
  uint64_t rays = 0;                 // all primary rays traced
};
Result<Image> render(std::span<const RenderMesh> meshes, const RenderOptions& options = {},
                     RenderTimings* timings = nullptr);

// Renders two scenes under the same options (frame them with options.frame or options.camera, or
// both are framed on their own box) so that their images can be compared: each pixel that either
// render supersamples is supersampled in both, at the same sample points (the union of the two
// discontinuity masks, plus options.supersample). Without that, a pixel antialiased in one image
// only would differ by its filter, not by the geometry. Same guarantees and errors as render();
// cost: two renders plus one extra mask pass each.
Result<std::array<Image, 2>> render_pair(std::span<const RenderMesh> a,
                                         std::span<const RenderMesh> b,
                                         const RenderOptions& options = {});
Result<std::array<Image, 2>> render_pair(const Mesh& a, const Mesh& b,
                                         const RenderOptions& options = {});

// A Mesh as loaded (Mesh::instances placed; no instances: one identity instance over every
// triangle), optionally with per-vertex AO (one value per vertex of mesh.positions, or empty).
Result<Image> render(const Mesh& mesh, const RenderOptions& options = {},
                     std::span<const float> vertex_ao = {}, RenderTimings* timings = nullptr);

// render() into `image`, reusing its pixel buffer when it already has options.width x height
// (every pixel is overwritten): a loop rendering frames pays the page faults of a fresh buffer
// once instead of per frame (~20 ms of a 1024 x 1024 frame on a VM where a fresh MB costs ~5 ms).
// Same pixels, guarantees and errors as render(); on error `image` is unspecified.
Result<void> render_into(Image& image, std::span<const RenderMesh> meshes,
                         const RenderOptions& options = {}, RenderTimings* timings = nullptr);
Result<void> render_into(Image& image, const Mesh& mesh, const RenderOptions& options = {},
                         std::span<const float> vertex_ao = {}, RenderTimings* timings = nullptr);

namespace detail {
// Test hook: render() with the first pass shaded hit by hit by the scalar reference (the shading
// the supersampling pass uses), instead of 16 lanes at a time. Inputs, guarantees and errors as
// render(); output: the same bytes (render_test checks it in every shading mode). Cost: render()'s
// plus ~15 ns per pixel.
Result<Image> render_reference(std::span<const RenderMesh> meshes, const RenderOptions& options);
}  // namespace detail

// The world-space box of the meshes as render() places them (empty box when there are none).
Box scene_box(std::span<const RenderMesh> meshes);
Box scene_box(const Mesh& mesh);

// The meshes render(const Mesh&) draws: one RenderMesh per instance (transform set).
std::vector<RenderMesh> render_meshes(const Mesh& mesh, std::span<const float> vertex_ao = {});

// The sRGB encoding (IEC 61966-2-1) of a linear value, clamped to 0..1: what a texture's texels
// are blended back into, and how a file's linear base colour factor becomes a RenderMesh colour.
float linear_to_srgb(float linear);

// A distinct colour for fragment `i` (golden-angle hues), linear 0..1.
std::array<float, 3> fragment_color(size_t i);

// ---- comparison --------------------------------------------------------------------------------

struct ImageDiff {
  uint32_t max_abs = 0;        // largest |a - b| over every channel of every pixel, in 1/255
  double mean_abs = 0;         // mean |a - b| over the RGB channels of every pixel, in 1/255
  double psnr_db = 0;          // over RGB; +infinity when the images are equal
  double fraction_over_1 = 0;  // pixels with some channel differing by more than 1/255
  uint64_t pixels_over_1 = 0;
  uint64_t pixels_different = 0;  // pixels with any difference
  Image heat;  // per pixel: black-and-grey A where equal, blue -> red -> yellow with log2 |a - b|
};

// Compares two images of the same size. kInvalidArgument when the sizes differ or do not match
// their buffers. Cost: O(pixels), one image allocated (the heat map).
Result<ImageDiff> compare_images(const Image& a, const Image& b);

struct GeometryDiff {
  size_t vertices = 0;
  double diagonal = 0;          // of a's box
  double max_displacement = 0;  // max over vertices of |b - a| (Euclidean, mesh units)
  double rms_displacement = 0;
  size_t max_vertex = 0;                // the vertex of max_displacement
  double max_relative_to_diagonal = 0;  // max_displacement / diagonal
  double rms_relative_to_diagonal = 0;
  // |b - a| / (shortest edge of a's triangles at that vertex): vertices on no triangle skipped.
  double max_relative_to_edge = 0;
  double rms_relative_to_edge = 0;
  size_t max_edge_vertex = 0;
  // Largest angle between a triangle's normal in a and in b, degrees (0..180); triangles of zero
  // area in either are skipped. 0 when there are no triangles.
  double max_normal_change_deg = 0;
  size_t max_normal_triangle = 0;
};

// Compares two positions arrays of the same vertex set (same count and order), with the
// triangles of `a` (optional). kInvalidArgument when the sizes differ or an index is out of
// range; kInvalidMesh for non-finite coordinates. Cost: O(vertices + triangles), computed in
// double.
Result<GeometryDiff> compare_geometry(std::span<const float> a, std::span<const float> b,
                                      std::span<const uint32_t> triangles = {});

}  // namespace meshbits
