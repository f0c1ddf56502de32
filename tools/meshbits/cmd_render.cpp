// meshbits render FILE -o IMAGE.png [--view V] [--size WxH] [--samples N] [--ao[=bake]]
//   [--fragments [--explode D] [--surface]] [--texture] [--wireframe [--wire-width W] | --wireframe-free] ...
// meshbits compare A B [-o DIFF.png] [--json] [--view V] [--size WxH] [--max-pixel-diff N]
// parse -> call (render(), compare_images(), compare_geometry(): render/render.hpp) -> print.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iostream>
#include <limits>
#include <sstream>

#include "cmd_render.hpp"
#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/ao/encode_ao.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/render/render.hpp"

namespace meshbits::cli {
namespace {

// compare: the images differ by more than --max-pixel-diff (docs/cli.md).
constexpr int kExitDiffers = 5;

struct ViewArgs {
  std::string view = "iso", size = "1024x1024";
  double zoom = 1;
  bool ortho = false;
  unsigned threads = 0;
  uint32_t samples = RenderOptions{}.samples;
};

void add_view_flags(CLI::App& cmd, ViewArgs& v) {
  cmd.add_option("--view", v.view, "iso, front, back, side, left, top, bottom, or AZ,EL degrees")
      ->capture_default_str();
  cmd.add_option("--size", v.size, "Image size WxH (or N for NxN), 1..16384")
      ->capture_default_str();
  cmd.add_option("--zoom", v.zoom, "Magnify around the box centre (close views), > 0")
      ->capture_default_str();
  cmd.add_flag("--ortho", v.ortho, "Orthographic projection instead of a 30 degree perspective");
  cmd.add_option("--threads", v.threads, "Worker threads (0 = all); never changes the pixels");
  cmd.add_option("--samples", v.samples,
                 "Antialiasing: N x N samples on each edge pixel (1 = one sample per pixel)")
      ->check(CLI::Range(1, 32))
      ->capture_default_str();
}

bool parse_u32(std::string_view s, uint32_t& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

// The RenderOptions of the view flags, or the exit code of a usage error.
std::optional<RenderOptions> render_options(const ViewArgs& v, int& code) {
  RenderOptions o;
  Result<View> view = parse_view(v.view);
  if (!view) {
    code = usage_error("--view: " + view.error().message);
    return std::nullopt;
  }
  o.view = *view;
  const size_t x = v.size.find('x');
  uint32_t w = 0, h = 0;
  const bool ok = x == std::string::npos ? parse_u32(v.size, w) && (h = w, true)
                                         : parse_u32(std::string_view(v.size).substr(0, x), w) &&
                                               parse_u32(std::string_view(v.size).substr(x + 1), h);
  if (!ok || w < 1 || h < 1 || w > 16384 || h > 16384) {
    code = usage_error("--size must be WxH (or N) with 1..16384 pixels per side, got '" + v.size +
                       "'");
    return std::nullopt;
  }
  if (!std::isfinite(v.zoom) || !(v.zoom > 0) || v.zoom > 1e6) {
    code = usage_error("--zoom must be a positive number (at most 1e6)");
    return std::nullopt;
  }
  o.width = w;
  o.height = h;
  o.zoom = v.zoom;
  o.projection = v.ortho ? Projection::kOrthographic : Projection::kPerspective;
  o.threads = v.threads;
  o.samples = v.samples;
  return o;
}

// Writes the PNG of `image` to `out` atomically; never over one of `inputs`.
int write_png(const std::string& out, const Image& image,
              const std::vector<std::filesystem::path>& inputs) {
  Result<std::vector<uint8_t>> png = encode_png(image);
  if (!png) return fail(out, png.error());
  if (Result<void> w = write_file_atomically(out, *png, write_options(inputs)); !w)
    return fail(out, w.error());
  return kExitOk;
}

std::vector<std::filesystem::path> all_inputs(const std::vector<const MeshFile*>& files) {
  std::vector<std::filesystem::path> out;
  for (const MeshFile* f : files)
    for (const std::filesystem::path& p : f->input_files()) out.push_back(p);
  return out;
}

// ---------------------------------------------------------------------------------------------
// render

struct RenderArgs {
  std::string input, output, ao, name;
  ViewArgs view;
  double explode = 0;
  float wire_width = 1;
  bool fragments = false, surface = false, wireframe = false, wireframe_free = false, texture = false,
       json = false, quiet = false;
};

int run_render(const RenderArgs& a) {
  int code = kExitOk;
  std::optional<RenderOptions> o = render_options(a.view, code);
  if (!o) return code;
  if (!a.ao.empty() && a.ao != "decode" && a.ao != "bake")
    return usage_error("--ao takes no value (decode the AO record) or =bake, got '" + a.ao + "'");
  if (a.fragments && !a.ao.empty()) return usage_error("--ao and --fragments cannot be combined");
  if (!std::isfinite(a.explode) || std::fabs(a.explode) > 1000)
    return usage_error("--explode must be a finite factor of the mesh's diagonal, at most 1000");
  if (a.explode != 0 && !a.fragments) return usage_error("--explode needs --fragments");
  if (a.surface && !a.fragments) return usage_error("--surface needs --fragments");
  if (a.texture && a.fragments) return usage_error("--texture and --fragments cannot be combined");
  if (a.wireframe && a.wireframe_free)
    return usage_error("--wireframe and --wireframe-free cannot be combined");
  if (!(a.wire_width >= 0.25f && a.wire_width <= 16))
    return usage_error("--wire-width must be 0.25..16 pixels");
  o->wireframe = a.wireframe;
  o->wire_width = a.wire_width;
  if (std::filesystem::path(a.output).extension() != ".png" && a.output != "-" &&
      a.output.rfind("/dev/", 0) != 0)
    return usage_error("-o must name a .png file, got '" + a.output + "'");
  if (auto refused = refuse_output_over_input(a.output, {a.input}, false)) return *refused;
  std::optional<MeshFile> file = load_mesh(a.input, code);
  if (!file) return code;
  if (!check_finite(a.input, file->mesh().positions, code)) return code;
  const Mesh& mesh = file->mesh();

  Result<Image> image = Error{Status::kInvalidArgument, "nothing rendered"};
  std::string what = "shaded";
  if (a.fragments) {
    DecodeFractureOptions fo;
    fo.name = a.name;
    fo.explode = a.explode;
    fo.surface = a.surface;
    fo.fracture.threads = a.view.threads;
    FractureFailure failure;
    Result<DecodedFracture> d =
        decode_fracture(mesh.positions, mesh.triangles, cgal_boolean_engine(), fo, &failure);
    if (!d) {
      const std::string hint = d.status() == Status::kNoPayload
                                   ? "encode a recipe with 'meshbits encode-fracture'"
                                   : "check the fracture record with 'meshbits info'";
      return fail(a.input, d.error(), hint);
    }
    std::vector<RenderMesh> meshes;
    for (size_t i = 0; i < d->fragments.size(); ++i) {
      const FragmentMesh& f = d->fragments[i];
      RenderMesh r;
      r.positions = f.positions;
      r.triangles = f.triangles;
      r.interior = f.interior;
      r.offset = f.offset;
      r.color = fragment_color(i);
      meshes.push_back(r);
    }
    image = render(meshes, *o);
    what = std::to_string(d->fragments.size()) + " fragments";
  } else {
    std::vector<float> ao;
    if (a.ao == "decode") {
      Result<std::vector<float>> dec = decode_ao(mesh.positions, a.name);
      if (!dec) {
        return fail(a.input, dec.error(),
                    dec.status() == Status::kNoPayload || dec.status() == Status::kNotFound
                        ? "add AO with 'meshbits encode-ao', or render --ao=bake"
                        : "");
      }
      ao = std::move(*dec);
      what = "shaded x decoded AO";
    } else if (a.ao == "bake") {
      AoOptions ao_options;
      ao_options.threads = a.view.threads;
      Result<std::vector<float>> baked = bake_ao(mesh, ao_options);
      if (!baked) return fail(a.input, baked.error());
      ao = std::move(*baked);
      what = "shaded x baked float AO";
    }
    if (a.texture) {
      Result<std::vector<MaterialInfo>> mats = file->materials();
      if (!mats) return fail(a.input, mats.error());
      Result<SurfaceAttributes> attrs = file->surface_attributes();
      if (!attrs) return fail(a.input, attrs.error());
      Result<TexturedScene> scene = textured_scene(mesh, *attrs, *mats, ao);
      if (!scene)
        return fail(a.input, scene.error(),
                    "--texture needs a glTF with a baseColorTexture and its TEXCOORD_n, or an OBJ "
                    "with vt and an MTL map_Kd");
      what += ", " + std::to_string(scene->textured) + " textured part" +
              (scene->textured == 1 ? "" : "s");
      image = render(scene->meshes, *o);
    } else {
      image = render(mesh, *o, ao);
    }
  }
  if (a.wireframe) what += ", wireframe";
  if (!image) return fail(a.input, image.error());
  if (int w = write_png(a.output, *image, file->input_files()); w != kExitOk) return w;
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"width", image->width},
                        {"height", image->height},
                        {"view", a.view.view},
                        {"content", what}};
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!a.quiet) {
    std::cout << "rendered " << a.input << " (" << what << ", view " << a.view.view << ") to "
              << a.output << ": " << image->width << "x" << image->height << "\n";
  }
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// compare

struct CompareArgs {
  std::string a, b, output;
  ViewArgs view;
  uint32_t max_pixel_diff = 255;
  bool json = false, quiet = false;
};

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

bool is_png(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".png";
}

std::optional<Image> load_image(const std::string& path, int& code) {
  Result<std::vector<uint8_t>> bytes = read_file(path);
  if (!bytes) {
    code = fail(path, bytes.error());
    return std::nullopt;
  }
  Result<Image> im = decode_image(*bytes);
  if (!im) {
    code = fail(path, im.error());
    return std::nullopt;
  }
  return std::move(*im);
}

int run_compare(const CompareArgs& c, const CLI::App& cmd) {
  int code = kExitOk;
  std::optional<RenderOptions> o = render_options(c.view, code);
  if (!o) return code;
  if (!c.output.empty()) {
    if (auto refused = refuse_output_over_input(c.output, {c.a, c.b}, false)) return *refused;
  }
  const bool images = is_png(c.a) && is_png(c.b);
  std::optional<MeshFile> fa, fb;
  std::optional<Image> ia, ib;
  if (images) {  // two renders already made: compare their pixels
    if (!(ia = load_image(c.a, code))) return code;
    if (!(ib = load_image(c.b, code))) return code;
    o->width = ia->width;
    o->height = ia->height;
  } else {
    if (!(fa = load_mesh(c.a, code))) return code;
    if (!(fb = load_mesh(c.b, code))) return code;
    if (!check_finite(c.a, fa->mesh().positions, code)) return code;
    if (!check_finite(c.b, fb->mesh().positions, code)) return code;
    // One camera for both: framed on A.
    o->frame = scene_box(fa->mesh());
    // Both antialiased at the same pixels and sample points (the union of their edge pixels).
    Result<std::array<Image, 2>> r = render_pair(fa->mesh(), fb->mesh(), *o);
    if (!r) return fail(c.a + " / " + c.b, r.error());
    ia = std::move((*r)[0]);
    ib = std::move((*r)[1]);
  }
  Result<ImageDiff> d = compare_images(*ia, *ib);
  if (!d) return fail(c.b, d.error());
  std::optional<GeometryDiff> g;
  if (!images && fa->mesh().positions.size() == fb->mesh().positions.size()) {
    // Normals only when B draws the same triangles (else they are not the same faces).
    const bool same_faces = fa->mesh().triangles == fb->mesh().triangles;
    Result<GeometryDiff> r = compare_geometry(
        fa->mesh().positions, fb->mesh().positions,
        same_faces ? std::span<const uint32_t>(fa->mesh().triangles) : std::span<const uint32_t>());
    if (r) g = *r;
  }
  if (!c.output.empty()) {
    const std::vector<std::filesystem::path> inputs =
        images ? std::vector<std::filesystem::path>{c.a, c.b} : all_inputs({&*fa, &*fb});
    if (int w = write_png(c.output, d->heat, inputs); w != kExitOk) return w;
  }
  const bool over = cmd.count("--max-pixel-diff") > 0 && d->max_abs > c.max_pixel_diff;
  if (c.json) {
    nlohmann::json j = {{"a", c.a},
                        {"b", c.b},
                        {"width", o->width},
                        {"height", o->height},
                        {"view", c.view.view},
                        {"max_pixel_diff", d->max_abs},
                        {"mean_pixel_diff", d->mean_abs},
                        {"psnr_db", number_or_null(d->psnr_db)},
                        {"pixels_different", d->pixels_different},
                        {"pixels_over_1", d->pixels_over_1},
                        {"fraction_over_1", d->fraction_over_1}};
    if (!c.output.empty()) j["diff_image"] = c.output;
    if (g) {
      j["geometry"] = {{"vertices", g->vertices},
                       {"diagonal", g->diagonal},
                       {"max_displacement", g->max_displacement},
                       {"rms_displacement", g->rms_displacement},
                       {"max_vertex", g->max_vertex},
                       {"max_relative_to_diagonal", g->max_relative_to_diagonal},
                       {"rms_relative_to_diagonal", g->rms_relative_to_diagonal},
                       {"max_relative_to_edge", g->max_relative_to_edge},
                       {"rms_relative_to_edge", g->rms_relative_to_edge},
                       {"max_normal_change_deg", g->max_normal_change_deg}};
    } else {
      j["geometry"] = nullptr;
    }
    if (cmd.count("--max-pixel-diff")) {
      j["threshold"] = c.max_pixel_diff;
      j["pass"] = !over;
    }
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!c.quiet) {
    std::ostringstream s;
    s << (images ? "images (" : "pixels (") << o->width << "x" << o->height << ", view "
      << c.view.view << "): max " << d->max_abs << "/255, mean " << format_number(d->mean_abs)
      << "/255, PSNR "
      << (std::isfinite(d->psnr_db) ? format_number(d->psnr_db) + " dB" : std::string("inf"))
      << ", " << d->pixels_over_1 << " pixels (" << format_number(100 * d->fraction_over_1)
      << "%) differ by more than 1/255\n";
    if (g) {
      s << "geometry (" << g->vertices << " vertices): max displacement "
        << format_number(g->max_displacement) << " (" << format_number(g->max_relative_to_diagonal)
        << " of the diagonal, " << format_number(g->max_relative_to_edge)
        << " of the shortest edge), RMS " << format_number(g->rms_displacement) << " ("
        << format_number(g->rms_relative_to_diagonal) << ", "
        << format_number(g->rms_relative_to_edge) << "); largest face-normal change "
        << format_number(g->max_normal_change_deg) << " degrees\n";
    } else if (!images) {
      s << "geometry: not compared (the vertex counts differ)\n";
    }
    if (!c.output.empty()) s << "diff heat map: " << c.output << "\n";
    std::cout << s.str();
  }
  if (over) {
    std::cerr << "meshbits: " << c.b << ": max pixel difference " << d->max_abs
              << "/255 is above --max-pixel-diff " << c.max_pixel_diff << "\n";
    return kExitDiffers;
  }
  return kExitOk;
}

}  // namespace

void add_render(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand(
      "render", "Render a mesh headless to a PNG (Embree primary rays; deterministic pixels)");
  add_input_flags(*cmd);
  auto a = std::make_shared<RenderArgs>();
  cmd->add_option("FILE", a->input, "Mesh to render (.glb, .gltf, .obj)")->required();
  cmd->add_option("-o,--output", a->output, "Output image (.png; never an input)")->required();
  add_view_flags(*cmd, a->view);
  cmd->add_flag("--ao{decode}", a->ao,
                "Multiply by the decoded AO record (--ao), or by freshly baked float AO "
                "(--ao=bake)");
  cmd->add_flag("--fragments", a->fragments,
                "Render the fracture record's fragments in distinct colours (cut faces apart)");
  cmd->add_option("--explode", a->explode,
                  "With --fragments: explode factor of the diagonal, as in meshbits fracture");
  cmd->add_flag("--surface", a->surface,
                "With --fragments: cut parts that are not closed solids as open surfaces, as "
                "'meshbits fracture --surface'");
  cmd->add_option("--name", a->name, "AO or fracture record to use (default: the only one)");
  cmd->add_flag("--texture", a->texture,
                "Draw the base colour textures (glTF baseColorTexture, OBJ map_Kd) at their UVs");
  cmd->add_flag("--wireframe", a->wireframe, "Draw the triangle edges over the shading");
  cmd->add_option("--wire-width", a->wire_width, "With --wireframe: line width in pixels")
      ->capture_default_str();
  cmd->add_flag("--wireframe-free", a->wireframe_free,
                "Shaded surfaces only, no edges (the default)");
  cmd->add_flag("--json", a->json, "Print the report as JSON on stdout");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  out.push_back({cmd, [a] { return run_render(*a); }});
}

void add_compare(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand(
      "compare", "Render two meshes under one camera and report pixel and geometry differences");
  add_input_flags(*cmd);
  auto c = std::make_shared<CompareArgs>();
  cmd->add_option("A", c->a, "Reference mesh (frames the camera), or a PNG")->required();
  cmd->add_option("B", c->b, "Mesh to compare with A (a PNG when A is one)")->required();
  cmd->add_option("-o,--output", c->output, "Write the difference heat map here (.png)");
  add_view_flags(*cmd, c->view);
  cmd->add_option("--max-pixel-diff", c->max_pixel_diff,
                  "Exit 5 when some channel differs by more than N/255")
      ->check(CLI::Range(0, 255));
  cmd->add_flag("--json", c->json, "Print the report as JSON on stdout");
  cmd->add_flag("-q,--quiet", c->quiet, "Print nothing but errors");
  cmd->footer("Exit codes: 0 ok (or within --max-pixel-diff), 5 above --max-pixel-diff.");
  out.push_back({cmd, [c, cmd] { return run_compare(*c, *cmd); }});
}

}  // namespace meshbits::cli
