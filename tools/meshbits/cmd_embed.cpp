// meshbits embed FILE -o OUT (--file PATH | --text STRING) [--name NAME] [--tolerance EPS | --bits
// K] [--redundancy[=R]]
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <iostream>

#include "cli.hpp"
#include "meshbits/core/records.hpp"

namespace meshbits::cli {
namespace {

struct EmbedArgs {
  std::string input, output, file, text, name;
  std::string redundancy;  // --redundancy[=R]: the parity fraction as typed
  double tolerance = 0;
  int bits = 0;
  bool replace_all = false, discard_damaged = false, overwrite = false, json = false, quiet = false;
};

int run_embed(const EmbedArgs& a, const CLI::App& cmd) {
  const bool has_file = cmd.count("--file") > 0, has_text = cmd.count("--text") > 0;
  if (has_file == has_text)
    return usage_error("embed needs exactly one of --file PATH or --text STRING");
  if (!a.overwrite && same_file(a.input, a.output)) {
    return fail(a.output, Status::kInvalidArgument, "is the input file",
                "choose another -o, or pass --overwrite to replace the input");
  }
  std::vector<std::filesystem::path> other_inputs;
  if (has_file) other_inputs.push_back(a.file);
  if (auto refused = refuse_output_over_input(a.output, other_inputs, true)) return *refused;
  int code = kExitOk;
  std::optional<MeshFile> file = load_positions(a.input, code);
  if (!file) return code;
  if (Result<void> w = file->check_writable(); !w) return fail(a.input, w.error());
  const std::span<float> xyz = file->positions();
  const PositionStats stats = analyse_positions(xyz);
  if (stats.nonfinite > 0) {
    return fail(a.input, Status::kInvalidMesh,
                std::to_string(stats.nonfinite) + " position coordinates are NaN or infinite",
                "repair or remove those vertices first");
  }
  EmbedOptions opt;
  opt.replace_all = a.replace_all;
  opt.discard_damaged = a.discard_damaged;
  if (cmd.count("--bits")) opt.settings = ReservoirSettings::fixed(a.bits);
  if (cmd.count("--redundancy")) {
    // "0" writes the plain layout; otherwise a parity fraction in [0.05, 0.9].
    char* end = nullptr;
    const double r = std::strtod(a.redundancy.c_str(), &end);
    if (a.redundancy.empty() || *end != '\0' ||
        !(r == 0 || (r >= kMinRedundancy && r <= kMaxRedundancy))) {
      std::string m = "--redundancy needs 0 or a parity fraction from 0.05 to 0.9 (--redundancy=";
      m.append(a.redundancy).append(")");
      return usage_error(m);
    }
    opt.redundancy = r;
  }
  if (cmd.count("--tolerance")) {
    Result<ReservoirSettings> s = tolerance_settings(stats, a.tolerance);
    if (!s.ok()) return fail(a.input, s.error());
    opt.settings = *s;
  }

  Record rec;
  if (has_file) {
    // The size first: a file larger than the mesh can hold is refused before it is read.
    Result<uint64_t> size = regular_file_size(a.file);
    if (!size) return fail(a.file, size.error());
    const EmbedCapacity cap = embed_capacity(xyz, opt);
    const uint64_t capacity_bytes = cap.capacity_bits / 8;
    if (*size > capacity_bytes || *size > kMaxBodyBytes) {
      return fail(a.file, Status::kDoesNotFit,
                  "the payload needs " + format_bytes(*size) +
                      " (the size of this file; not read), but " + a.input + " holds at most " +
                      format_bytes(capacity_bytes) + " at " + cap.settings.describe(cap.e_ref),
                  "use a smaller payload, a larger --tolerance, or more --bits");
    }
    Result<std::vector<uint8_t>> data = read_file(a.file);
    if (!data.ok()) return fail(a.file, data.error());
    rec = make_blob_record(
        cmd.count("--name") ? a.name : std::filesystem::path(a.file).filename().string(),
        std::move(*data));
  } else {
    rec = make_text_record(cmd.count("--name") ? a.name : "note", a.text);
  }
  const std::string name = rec.name;
  const size_t body = rec.body.size();
  Result<WriteReport> rep = embed(xyz, {std::move(rec)}, opt);
  if (!rep.ok()) {
    std::string hint;
    switch (rep.status()) {
      case Status::kDoesNotFit:
        hint = opt.redundancy.value_or(0) > 0
                   ? "use a smaller payload, a lower --redundancy, a larger --tolerance, or more "
                     "--bits"
                   : "use a smaller payload, a larger --tolerance, or more --bits";
        break;
      case Status::kChecksumMismatch:
      case Status::kTruncated:
      case Status::kMalformedRecord:
      case Status::kUnsupportedVersion:
        hint = "pass --discard-damaged to replace it";
        break;
      case Status::kInvalidArgument:
        hint = "check --name and the payload";
        break;
      default:
        break;
    }
    return fail(a.input, rep.error(), hint);
  }
  const MeshFile::SaveOptions so = save_options(other_inputs, a.overwrite);
  if (Result<void> saved = file->save(a.output, so); !saved.ok()) {
    return fail(a.output, saved.error());
  }
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"record", name},
                        {"record_bytes", body},
                        {"settings", rep->settings.describe(stats.e_ref)},
                        {"container_bits", rep->bits},
                        {"groups_used", rep->groups_used},
                        {"coordinates_changed", rep->coordinates_changed},
                        {"measured_displacement", rep->measured_displacement},
                        {"max_displacement", rep->bound.axis},
                        {"replaced_settings", rep->replaced_settings}};
    if (const auto& red = rep->redundancy) {
      j["redundancy"] = {{"parity_fraction", red->parity_fraction()},
                         {"codewords", red->codewords},
                         {"codeword_length", red->length},
                         {"parity_symbols", red->parity},
                         {"symbols", red->symbols},
                         {"cells", red->cells},
                         {"unheld_symbols", red->unheld_symbols},
                         {"layout_bits", red->layout_bits},
                         {"container_bits", red->container_bits},
                         {"capacity_bits", red->capacity_bits},
                         {"capacity_bytes_estimate", red->capacity_bytes_estimate()},
                         {"cost_ratio", red->cost_ratio()}};
    } else {
      j["redundancy"] = nullptr;
    }
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!a.quiet) {
    std::cout << "embedded '" << name << "' (" << format_bytes(body) << ") into " << a.output
              << ": container " << rep->bits << " bits in " << rep->groups_used << " groups at "
              << rep->settings.describe(stats.e_ref) << "; " << rep->coordinates_changed
              << " coordinates changed, max displacement "
              << format_number(
                     std::max({rep->measured_displacement[0], rep->measured_displacement[1],
                               rep->measured_displacement[2]}))
              << " (bound " << format_number(rep->bound.max()) << ")\n";
    if (const auto& red = rep->redundancy) {
      std::cout << "redundancy: " << red->describe() << "; capacity cost x"
                << format_number(red->cost_ratio()) << " (holds about "
                << format_bytes(red->capacity_bytes_estimate()) << " of container against "
                << format_bytes(red->capacity_bits / 8) << " plain)\n";
    }
  }
  return kExitOk;
}

}  // namespace

void add_embed(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand("embed", "Embed a file or a text into a mesh's low mantissa bits");
  add_input_flags(*cmd);
  auto a = std::make_shared<EmbedArgs>();
  cmd->add_option("FILE", a->input, "Mesh to embed into (.glb, .gltf, .obj)")->required();
  cmd->add_option("-o,--output", a->output,
                  "Output mesh (same format; never the input unless --overwrite)")
      ->required();
  auto* f = cmd->add_option("--file", a->file, "Embed this file as a blob record");
  auto* t = cmd->add_option("--text", a->text, "Embed this UTF-8 text as a text record");
  f->excludes(t);
  cmd->add_option("--name", a->name,
                  "Record name (default: the file's name, or 'note' for --text)");
  auto* tol =
      cmd->add_option("--tolerance", a->tolerance,
                      "Max change per coordinate, in mesh units (rounded down to a power of two)");
  auto* bits = cmd->add_option("--bits", a->bits, "Fixed bits per coordinate instead (1..23)")
                   ->check(CLI::Range(1, 23));
  tol->excludes(bits);
  std::string redundancy_flag = "--redundancy{";
  redundancy_flag.append(std::to_string(kDefaultRedundancy).substr(0, 3)).append("}");
  cmd->add_flag(
      redundancy_flag, a->redundancy,
      "Write the redundant layout (docs/format.md section 12), which survives deleted "
      "vertices and flipped bits: --redundancy=R with R the parity fraction, 0.05..0.9 "
      "(default 0.5 when given alone; 0: the plain layout). Costs about 3-4x the capacity");
  add_record_write_flags(*cmd, a->replace_all, a->discard_damaged, a->overwrite);
  cmd->add_flag("--json", a->json, "Print the report as JSON on stdout");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  cmd->footer(
      "Records already in the mesh are kept (one with the same name is replaced) and keep their "
      "settings\n"
      "unless --tolerance/--bits is given, and their layout (plain or redundant) unless "
      "--redundancy is given.\n"
      "Default tolerance: 2^(floor(log2(bbox diagonal)) - 21), 3 bits on the largest coordinates "
      "(invisible at 1024x1024; --tolerance 6.1e-5 x diagonal gives 2-3x the capacity).");
  out.push_back({cmd, [a, cmd] { return run_embed(*a, *cmd); }});
}

}  // namespace meshbits::cli
