// meshbits encode-fracture FILE RECIPE.json -o OUT [--report] [--json] [--name NAME] [--surface]
// meshbits fracture FILE -o FRAGMENTS.glb|.gltf|.obj [--explode D] [--name NAME] [--json]
//                   [--threads N] [--surface] [--interior-material NAME]
//
// encode-fracture stores a recipe as a fracture record in the mesh's bits; fracture decodes it and
// rebuilds the sealed fragments (docs/cli-fracture.md, docs/fracture.md "End to end"). Both are
// parse -> call (encode_fracture(), decode_fracture(): fracture/encode_fracture.hpp) -> print.
#include "cmd_fracture.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"

namespace meshbits::cli {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Recipe, mesh and geometry problems are data errors (exit 2), also when the library reports
// them as kInvalidArgument (which for options means a usage error).
int fail_data(const std::string& where, const Error& e, const std::string& hint = {}) {
  fail(where, e, hint);
  return e.status == Status::kDoesNotFit ? kExitDoesNotFit : kExitIo;
}

std::string box_string(const BoundingBox& b) {
  std::ostringstream o;
  o << std::setprecision(9) << "[" << b.min[0] << ", " << b.min[1] << ", " << b.min[2] << "] .. ["
    << b.max[0] << ", " << b.max[1] << ", " << b.max[2] << "]";
  return o.str();
}

// A mesh without triangles cannot be a solid (the same words before and after the payload).
int fail_no_triangles(const std::string& path) {
  return fail(path, Status::kInvalidMesh, "has no triangles",
              "fracture needs a closed triangle mesh");
}

// The mesh is not a closed solid (FractureStep::kMesh), or has no triangles.
int fail_mesh(const std::string& path, const MeshFile& file, const Error& e) {
  if (file.mesh().triangle_count() == 0) return fail_no_triangles(path);
  return fail(path, e, "fracture rebuilds sealed fragments, so the mesh must be a closed solid");
}

// What prepare_mesh() repaired, one line ("" when nothing), e.g. "removed 2 duplicate triangles;
// 3 parts (3 solids)".
std::string repair_summary(const MeshRepairReport& r) {
  std::string s;
  auto item = [&s](size_t n, const char* one, const char* many, const char* what) {
    if (n == 0) return;
    if (!s.empty()) s += ", ";
    s += std::to_string(n);
    s += " ";
    s += n == 1 ? one : many;
    s += what;
  };
  item(r.duplicate_triangles, "duplicate triangle", "duplicate triangles", " removed");
  item(r.degenerate_triangles, "repeated-vertex triangle", "repeated-vertex triangles",
       " removed");
  item(r.flipped_triangles, "triangle", "triangles",
       " flipped (consistent orientation, closed parts outward)");
  item(r.split_vertices, "vertex", "vertices",
       " copied where surface fans meet at a point (non-manifold)");
  if (r.parts > 1) {  // one part: the surface-mode warning says what it is
    if (!s.empty()) s += "; ";
    s += std::to_string(r.parts);
    s += " parts (";
    s += std::to_string(r.solid_parts);
    s += " solid, ";
    s += std::to_string(r.surface_parts);
    s += " surface), each cut on its own";
  }
  return s;
}

nlohmann::json repair_json(const MeshRepairReport& r) {
  nlohmann::json j = {{"duplicate_triangles", r.duplicate_triangles},
                      {"degenerate_triangles", r.degenerate_triangles},
                      {"flipped_triangles", r.flipped_triangles},
                      {"parts", r.parts},
                      {"solid_parts", r.solid_parts},
                      {"surface_parts", r.surface_parts},
                      {"split_vertices", r.split_vertices}};
  if (!r.surface_reason.empty()) j["surface_reason"] = r.surface_reason;
  return j;
}

// The repair line and the surface-mode warning on stderr (unless quiet).
void print_repair(const std::string& path, const MeshRepairReport& r, bool quiet) {
  if (quiet) return;
  std::ostringstream o;
  if (const std::string s = repair_summary(r); !s.empty())
    o << "meshbits: " << path << ": repaired: " << s << "\n";
  if (r.surface_parts != 0 && r.parts == 1)
    o << "meshbits: warning: " << path
      << ": the mesh is not a closed solid and is cut as an open surface, without caps ("
      << r.surface_reason << ")\n";
  else if (r.surface_parts != 0)
    o << "meshbits: warning: " << path << ": " << r.surface_parts << " of " << r.parts
      << (r.surface_parts == 1 ? " parts is not a closed solid and is cut as an open surface"
                               : " parts are not closed solids and are cut as open surfaces")
      << ", without caps (" << r.surface_reason << ")\n";
  std::cerr << o.str();
}

// ---------------------------------------------------------------------------------------------
// encode-fracture

struct EncodeArgs {
  std::string input, recipe, output, name = "fracture";
  double tolerance = std::nan("");  // a number: --tolerance given
  bool report = false, json = false, overwrite = false, quiet = false, surface = false;
};

// The message for a failed encode_fracture(): the file at fault and what to do.
int encode_error(const EncodeArgs& a, const MeshFile& file, const Error& e, FractureStep step) {
  switch (step) {
    case FractureStep::kMesh:
      return fail_mesh(a.input, file, e);
    case FractureStep::kPayload:
      return fail(a.input, e, "the file carries a damaged payload; repair or re-export it first");
    case FractureStep::kQuantize:
      return fail_data(a.recipe, e, "the record stores coordinates within the mesh's frame");
    case FractureStep::kRecipe:
    case FractureStep::kCutters:
      return fail_data(a.recipe, e);
    case FractureStep::kEmbed:
      if (e.status == Status::kDoesNotFit)
        return fail_data(a.input, e,
                         "the mesh is too small for this recipe: use fewer cutters, or a larger "
                         "--tolerance");
      if (e.status == Status::kInvalidArgument) return fail(a.input, e, "check --name and --tolerance");
      return fail_data(a.input, e);
    default:
      return fail(a.input, e);
  }
}

int run_encode(const EncodeArgs& a) {
  if (!a.overwrite && same_file(a.input, a.output))
    return fail(a.output, Status::kInvalidArgument, "is the input file",
                "choose another -o, or pass --overwrite to replace the input");
  if (auto refused = refuse_output_over_input(a.output, {a.recipe}, true)) return *refused;
  int code = kExitOk;
  std::optional<MeshFile> file = load_mesh(a.input, code);
  if (!file) return code;
  if (Result<void> w = file->check_writable(); !w) return fail(a.input, w.error());
  if (!check_finite(a.input, Reservoir(file->positions()), code)) return code;
  if (file->mesh().triangle_count() == 0) return fail_no_triangles(a.input);
  // A record in a skinned or morphed mesh is kept, but 'fracture' refuses such a mesh unless told
  // to cut its rest pose: say so now rather than when the file is used.
  if (!a.quiet && !file->check_static())
    std::cerr << "meshbits: warning: " << a.input
              << ": the mesh is skinned or has morph targets: a fracture cuts its rest pose, so "
                 "'meshbits fracture' refuses it unless --rest-pose (static pieces that do not "
                 "follow the skeleton or the targets)\n";
  RecipeJsonOptions ro;
  ro.source = a.recipe;  // encode_fracture() checks the cutters against the mesh's box
  Result<Recipe> recipe = read_recipe_json(a.recipe, ro);
  if (!recipe) return fail_data(a.recipe, recipe.error());

  EncodeFractureOptions options;
  options.name = a.name;
  options.surface = a.surface;
  if (!std::isnan(a.tolerance)) {
    Result<ReservoirSettings> s = tolerance_settings(analyse_positions(file->positions()), a.tolerance);
    if (!s) return fail(a.input, s.error());
    options.settings = *s;
  }
  FractureFailure failure;
  Result<EncodeFractureReport> rep =
      encode_fracture(file->ref(), *recipe, cgal_boolean_engine(), options, &failure);
  if (!rep) return encode_error(a, *file, rep.error(), failure.step);
  if (Result<void> saved = file->save(a.output, save_options({a.recipe}, a.overwrite)); !saved)
    return fail(a.output, saved.error());

  const Recipe& stored = rep->quantized;
  const BitReport& bits = rep->bits;
  const WriteReport& w = rep->write;
  const std::string settings = rep->settings.describe(rep->e_ref);
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"record", a.name},
                        {"bits", bits.bits},
                        {"bytes", bits.bytes},
                        {"paper_bits", bits.paper_bits},
                        {"planes", stored.planes.size()},
                        {"cylinders", stored.cylinders.size()},
                        {"volumes", stored.volumes.size()},
                        {"noises", stored.noises.size()},
                        {"container_bits", w.bits},
                        {"settings", settings},
                        {"frame", {{"min", rep->frame.min}, {"max", rep->frame.max}}},
                        {"max_displacement", w.bound.axis},
                        {"measured_displacement", w.measured_displacement},
                        {"cutter_triangles", rep->cutter_triangles},
                        {"cutters_ms", rep->cutters_ms},
                        {"repair", repair_json(rep->repair)}};
    j["elements"] = nlohmann::json::array();
    for (const BitReportEntry& e : bits.entries) {
      nlohmann::json x = {{"element", e.element}, {"bits", e.bits}, {"paper_bits", e.paper_bits}};
      if (!e.paper_expression.empty()) x["paper_expression"] = e.paper_expression;
      j["elements"].push_back(x);
    }
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return kExitOk;
  }
  print_repair(a.input, rep->repair, a.quiet);
  if (a.quiet) return kExitOk;
  std::ostringstream o;
  o << "encoded fracture record '" << a.name << "' (" << describe_recipe(stored) << "; "
    << bits.bits << " bits, the paper's format: " << bits.paper_bits << ") into " << a.output
    << ": container " << w.bits << " bits at " << settings << ", max displacement "
    << format_number(std::max(
           {w.measured_displacement[0], w.measured_displacement[1], w.measured_displacement[2]}))
    << " (bound " << format_number(w.bound.max()) << ")\n";
  if (a.report) {
    o << "  " << std::left << std::setw(16) << "element" << std::right << std::setw(8) << "bits"
      << std::setw(12) << "paper bits"
      << "  paper noise expression\n";
    for (const BitReportEntry& e : bits.entries)
      o << "  " << std::left << std::setw(16) << e.element << std::right << std::setw(8) << e.bits
        << std::setw(12) << e.paper_bits << "  " << e.paper_expression << "\n";
    o << "  " << std::left << std::setw(16) << "total" << std::right << std::setw(8) << bits.bits
      << std::setw(12) << bits.paper_bits << "  (" << rep->record_bytes
      << " bytes; container overhead not included)\n";
    o << "  frame " << box_string(rep->frame) << "; " << rep->cutter_triangles
      << " cutter triangles built in " << format_number(rep->cutters_ms) << " ms\n";
  }
  std::cout << o.str();
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// fracture

struct FractureArgs {
  std::string input, output, name, interior_material = "interior";
  double explode = 0;
  uint32_t threads = 0;
  bool json = false, quiet = false, overwrite = false, surface = false, rest_pose = false;
};

// The names of a fragment's attribute channels (--json).
nlohmann::json attribute_names(const FragmentMesh& f) {
  nlohmann::json names = nlohmann::json::array();
  for (const AttributeChannel& c : f.attributes) names.push_back(c.name);
  return names;
}

// `message` ends in "(records: ...)": the hint goes inside those parentheses.
std::string with_hint_in_parentheses(std::string message, const std::string& hint) {
  if (!message.empty() && message.back() == ')') {
    message.pop_back();
    message += "; ";
    message += hint;
    message += ")";
  } else {
    message += " (";
    message += hint;
    message += ")";
  }
  return message;
}

// The message for a failed decode_fracture(): what is wrong with the input and what to do.
int fracture_error(const FractureArgs& a, const MeshFile& file, const Error& e,
                   const FractureFailure& failure) {
  switch (failure.step) {
    case FractureStep::kPayload:
      return fail(a.input, e,
                  e.status == Status::kNoPayload ? "encode a recipe with 'meshbits encode-fracture'"
                                                 : "the payload cannot be trusted");
    case FractureStep::kRecord:
      if (e.status == Status::kInvalidArgument)  // "several fracture records (...): name one"
        return usage_error(a.input + " carries " + e.message + " with --name");
      if (a.name.empty())  // "no fracture record (records: ...)"
        return fail(a.input, e.status,
                    with_hint_in_parentheses(e.message, "add one with 'meshbits encode-fracture'"));
      return fail(a.input, e);
    case FractureStep::kDecode:
      return fail(a.input, e, "the fracture record cannot be trusted");
    case FractureStep::kMesh:
      return fail_mesh(a.input, file, e);
    case FractureStep::kCutters:
      return fail_data(a.input, e, "fracture record '" + escape_name(failure.record) + "'");
    default:
      return fail_data(a.input, e);
  }
}

int run_fracture(const FractureArgs& a) {
  if (!std::isfinite(a.explode) || std::fabs(a.explode) > 1000)
    return usage_error("--explode must be a finite factor of the mesh's diagonal, at most 1000");
  {
    std::string ext = std::filesystem::path(a.output).extension().string();
    for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (ext != ".glb" && ext != ".gltf" && ext != ".obj")
      return usage_error(
          "fragments are written as GLB, glTF or OBJ: name the output FILE.glb, FILE.gltf or "
          "FILE.obj");
  }
  if (a.interior_material.empty() ||
      a.interior_material.find_first_of("\n\r#") != std::string::npos)
    return usage_error("--interior-material needs a name without '#' or line breaks");
  if (auto refused = refuse_output_over_input(a.output, {a.input}, false)) return *refused;
  const auto t_start = Clock::now();
  int code = kExitOk;
  std::optional<MeshFile> file = load_mesh(a.input, code);
  if (!file) return code;
  const std::vector<std::filesystem::path> inputs = file->input_files();
  if (auto refused = refuse_output_over_input(a.output, inputs, false)) return *refused;
  if (!check_finite(a.input, Reservoir(file->positions()), code)) return code;
  // Skinned or morphed meshes: the pieces of the rest pose would not follow the skeleton, so only
  // with --rest-pose (static pieces; skin attributes and morph targets are not carried).
  if (Result<void> st = file->check_static(); !st) {
    if (!a.rest_pose)
      return fail(a.input, st.error(), "or pass --rest-pose to break the rest pose into static pieces");
    if (!a.quiet)
      std::cerr << "meshbits: " << a.input
                << ": skinned or morphed: the fragments are static pieces of the rest pose "
                   "(--rest-pose)\n";
  }
  // The surface's attributes and materials, carried into the fragments (issue 9).
  Result<SurfaceAttributes> attributes = file->surface_attributes();
  if (!attributes) return fail(a.input, attributes.error());
  const double load_ms = ms_since(t_start);
  if (!a.quiet && file->mesh().has_several_transforms())
    std::cerr << "meshbits: warning: " << a.input
              << ": the mesh is drawn by several nodes or with different transforms; the fragments "
                 "are placed with the first one's\n";

  DecodeFractureOptions options;
  options.name = a.name;
  options.fracture.threads = a.threads;
  options.explode = a.explode;
  options.surface = a.surface;
  options.attributes = &*attributes;
  FractureFailure failure;
  Result<DecodedFracture> d = decode_fracture(file->positions(), file->mesh().triangles,
                                              cgal_boolean_engine(), options, &failure);
  if (!d) return fracture_error(a, *file, d.error(), failure);
  const auto t0 = Clock::now();
  FragmentWriteOptions wo;
  wo.interior_material = a.interior_material;
  wo.write = write_options(inputs);
  if (Result<void> w = write_fragments(*file, a.output, d->fragments, wo); !w)
    return fail_data(a.output, w.error());
  const double write_ms = d->ms.convert + ms_since(t0);
  const double total_ms = ms_since(t_start);
  double volume_sum = 0;
  for (double v : d->volumes) volume_sum += v;
  const double rel = d->input_volume != 0
                         ? std::fabs(volume_sum - d->input_volume) / std::fabs(d->input_volume)
                         : 0;
  const std::vector<FragmentMesh>& out = d->fragments;

  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"record", escape_name(d->record)},
                        {"recipe",
                         {{"planes", d->recipe.planes.size()},
                          {"cylinders", d->recipe.cylinders.size()},
                          {"volumes", d->recipe.volumes.size()},
                          {"noises", d->recipe.noises.size()}}},
                        {"mesh_triangles", d->mesh_triangles},
                        {"cutter_triangles", d->cutter_triangles},
                        {"input_volume", d->input_volume},
                        {"volume_sum", volume_sum},
                        {"volume_relative_error", rel},
                        {"threads", a.threads},
                        {"explode", a.explode},
                        {"repair", repair_json(d->repair)},
                        {"time_ms",
                         {{"load", load_ms},
                          {"decode", d->ms.decode},
                          {"check_mesh", d->ms.check_mesh},
                          {"cutters", d->ms.cutters},
                          {"fracture", d->ms.fracture},
                          {"write", write_ms},
                          {"total", total_ms}}}};
    j["fragments"] = nlohmann::json::array();
    for (size_t i = 0; i < out.size(); ++i) {
      size_t interior = 0;
      for (uint8_t f : out[i].interior) interior += f;
      j["fragments"].push_back({{"name", out[i].name},
                                {"volume", d->volumes[i]},
                                {"triangles", out[i].triangles.size() / 3},
                                {"interior_triangles", interior},
                                {"vertices", out[i].positions.size() / 3},
                                {"offset", out[i].offset},
                                {"attributes", attribute_names(out[i])},
                                {"part", d->parts[i]},
                                {"sealed", d->sealed[i] != 0}});
    }
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  }
  print_repair(a.input, d->repair, a.quiet);
  if (!a.quiet) {
    std::ostringstream o;
    o << "meshbits: " << a.input << ": fracture record '" << escape_name(d->record) << "' ("
      << describe_recipe(d->recipe) << "): " << out.size() << " fragment"
      << (out.size() == 1 ? "" : "s") << " -> " << a.output << " in " << format_number(total_ms)
      << " ms (decode " << format_number(d->ms.decode) << ", mesh check "
      << format_number(d->ms.check_mesh) << ", cutters " << format_number(d->ms.cutters)
      << ", booleans " << format_number(d->ms.fracture) << ", write " << format_number(write_ms)
      << ")\n";
    // Open surface pieces enclose nothing: the volume line is about the solid parts only.
    const bool any_solid = std::any_of(d->sealed.begin(), d->sealed.end(), [](uint8_t x) { return x != 0; });
    const bool any_open = std::any_of(d->sealed.begin(), d->sealed.end(), [](uint8_t x) { return x == 0; });
    if (any_solid)
      o << "  " << (any_open ? "volume of the solid parts " : "volume ") << std::setprecision(9)
        << d->input_volume << ", fragments sum to " << volume_sum << " (relative difference "
        << format_number(rel) << ")\n";
    for (size_t i = 0; i < out.size(); ++i)
      if (d->sealed[i])
        o << "  " << out[i].name << ": volume " << std::setprecision(6) << d->volumes[i] << " ("
          << std::setprecision(3) << 100 * d->volumes[i] / d->input_volume << "%), "
          << out[i].triangles.size() / 3 << " triangles\n";
      else
        o << "  " << out[i].name << ": open surface piece, " << out[i].triangles.size() / 3
          << " triangles\n";
    std::cerr << o.str();
  }
  return kExitOk;
}

}  // namespace

std::string describe_fracture_record(const PayloadInspection& payload, size_t index) {
  const Record& record = payload.record(index);
  if (record.type != RecordType::kFracture) return {};
  Result<Recipe> r = decode_fracture_record(payload, index);
  if (!r) return "cannot be decoded: " + r.error().message;
  return describe_recipe(*r) + ", " + std::to_string(8 * record.body.size()) + " bits" +
         (fracture_record_has_frame_check(record.body)
              ? ""
              : ", frame unchecked (a version 1 record: re-encode it to detect edits of the "
                "bounding box)");
}

void add_encode_fracture(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand("encode-fracture",
                                 "Store a fracture recipe (JSON) in a closed mesh's bits");
  add_input_flags(*cmd);
  auto a = std::make_shared<EncodeArgs>();
  cmd->add_option("FILE", a->input, "Closed mesh (.glb, .gltf, .obj)")->required();
  cmd->add_option("RECIPE", a->recipe, "Fracture recipe (JSON, docs/fracture.md)")->required();
  cmd->add_option("-o,--output", a->output,
                  "Output mesh (same format; never the input unless --overwrite)")
      ->required();
  cmd->add_option("--name", a->name,
                  "Record name (default: fracture; a record of that name is replaced)");
  cmd->add_option("--tolerance", a->tolerance,
                  "Max change per coordinate, in mesh units (rounded down to a power of two; "
                  "default 2^-21 of the diagonal, or the container's settings)");
  cmd->add_flag("--surface", a->surface,
                "Accept parts that are not closed solids (open, self-intersecting): 'fracture "
                "--surface' cuts them as open surfaces");
  cmd->add_flag("--report", a->report,
                "Print the bits per element and what the paper's format would need");
  cmd->add_flag("--json", a->json, "Print the report as JSON on stdout");
  cmd->add_flag(
      "--overwrite", a->overwrite,
      "Allow -o to name the input mesh, and a .gltf's new .bin to replace an existing file");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  cmd->footer(
      "Coordinates are quantized in the mesh's frame (its bounding box with the payload bits "
      "cleared).\n"
      "Other records are kept, with the container's settings (default tolerance for a new "
      "container) unless --tolerance is given.\n"
      "Exit codes: 2 mesh or recipe error (the message names the JSON path), 3 damaged payload, 4 "
      "does not fit.");
  out.push_back({cmd, [a] { return run_encode(*a); }});
}

void add_fracture(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand(
      "fracture", "Rebuild the fragments of a mesh's fracture record (GLB, glTF or OBJ)");
  add_input_flags(*cmd);
  auto a = std::make_shared<FractureArgs>();
  cmd->add_option("FILE", a->input, "Mesh carrying a fracture record (.glb, .gltf, .obj)")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Fragments (.glb, .gltf: one node per fragment; .obj + .mtl: one object each)")
      ->required();
  cmd->add_option("--interior-material", a->interior_material,
                  "Material of the cut faces (default 'interior'; a material of the input with "
                  "this name is used as it is)");
  cmd->add_option(
      "--explode", a->explode,
      "Move each fragment away from the cuts that made it, by up to D x the mesh's diagonal "
      "(for viewing; default 0; docs/fracture.md 'Explode')");
  cmd->add_flag("--surface", a->surface,
                "Cut parts that are not closed solids (open meshes, self-intersecting shells) as "
                "open surfaces, without caps (closed parts are still sealed)");
  cmd->add_flag("--rest-pose", a->rest_pose,
                "Cut a skinned or morphed mesh's rest pose into static pieces (refused otherwise: "
                "the pieces would not follow the skeleton or the morph targets)");
  cmd->add_option("--name", a->name,
                  "Fracture record to use (default: 'fracture', or the only fracture record)");
  cmd->add_option("--threads", a->threads,
                  "Worker threads (0 = all cores; the output is the same for any)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--json", a->json, "Print fragments, volumes and times as JSON on stdout");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on stderr on success");
  cmd->add_flag("--overwrite", a->overwrite,
                "Accepted for compatibility: the input is never replaced");
  cmd->footer(
      "Fragments keep the input's attributes (normals, UVs, colours) and materials (textures "
      "copied);\n"
      "they sit under a node with the input's node transform. Cut faces get the interior "
      "material.\n"
      "Skinned or morphed inputs are refused unless --rest-pose. The output is byte-identical on "
      "every run.\n"
      "Duplicate triangles and inconsistent orientation are repaired exactly (reported); separate "
      "closed parts are cut one by one.");
  out.push_back({cmd, [a] { return run_fracture(*a); }});
}

}  // namespace meshbits::cli
