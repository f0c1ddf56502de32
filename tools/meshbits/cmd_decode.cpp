// meshbits decode FILE [-o OUT] [--name NAME] [--extract-dir DIR] [--json]
//
// Reads every record of the payload: lists them; an AO record becomes vertex colours in OUT
// (glTF: COLOR_0 + float _AO; OBJ: `v x y z r g b`, r = g = b = AO); blob and text records are
// written into DIR with --extract-dir; fracture and unknown records are described.
// docs/cli.md "decode".
#include <nlohmann/json.hpp>

#include <iostream>
#include <set>
#include <sstream>

#include "cli.hpp"
#include "cmd_ao.hpp"
#include "cmd_fracture.hpp"
#include "meshbits/core/inspect.hpp"
#include "meshbits/core/records.hpp"

namespace meshbits::cli {
namespace {

namespace fs = std::filesystem;

struct DecodeArgs {
  std::string input, output, name, extract_dir;
  bool json = false, overwrite = false;
};

// A file name for record `name` that stays inside the extraction folder: path separators,
// characters Windows refuses and control characters become '_', names made only of dots or empty
// become "record_<index>", and a name already used in this run (compared case-insensitively, for
// case-insensitive file systems) gets "_2", "_3", ... before its extension.
std::string safe_file_name(const std::string& name, size_t index, std::set<std::string>& used) {
  std::string s;
  for (size_t i = 0; i < name.size();) {
    uint32_t cp = 0;
    const size_t len = utf8_sequence(name, i, cp);
    if (len == 0 || cp < 0x20 || (cp >= 0x7F && cp <= 0x9F)) {  // also bytes that are not UTF-8
      s.push_back('_');
      i += len == 0 ? 1 : len;
      continue;
    }
    const char ch = name[i];
    const bool bad = ch == '/' || ch == '\\' || ch == ':' || ch == '*' || ch == '?' || ch == '"' ||
                     ch == '<' || ch == '>' || ch == '|';
    if (bad) {
      s.push_back('_');
    } else {
      s.append(name, i, len);
    }
    i += len;
  }
  if (s.find_first_not_of('.') == std::string::npos) s = "record_" + std::to_string(index + 1);
  auto lower = [](std::string t) {
    for (char& ch : t) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return t;
  };
  std::string candidate = s;
  for (int n = 2; used.count(lower(candidate)); ++n) {
    const size_t dot = s.rfind('.');
    const bool ext = dot != std::string::npos && dot > 0;
    candidate = (ext ? s.substr(0, dot) : s) + "_" + std::to_string(n) + (ext ? s.substr(dot) : "");
  }
  used.insert(lower(candidate));
  return candidate;
}

// With --extract-dir, writes every blob and text record into the folder (files[i]: where record i
// went), refusing before the first write if any file cannot be written. The exit code on failure.
std::optional<int> extract_records(const DecodeArgs& a, const Container& c,
                                   const std::vector<fs::path>& inputs,
                                   std::vector<std::string>& files) {
  if (a.extract_dir.empty()) return std::nullopt;
  std::error_code ec;
  fs::create_directories(a.extract_dir, ec);
  if (ec || !fs::is_directory(a.extract_dir, ec)) {
    return fail(a.extract_dir, Status::kIoError,
                "cannot create the extraction folder: " + ec.message());
  }
  std::set<std::string> used;
  std::vector<fs::path> paths(c.records.size());
  for (size_t i = 0; i < c.records.size(); ++i) {
    const Record& r = c.records[i];
    if (r.type != RecordType::kBlob && r.type != RecordType::kText) {
      continue;
    }
    paths[i] = fs::path(a.extract_dir) / safe_file_name(r.name, i, used);
    // Every refusal before the first write: nothing is extracted unless everything can be.
    std::error_code sec;
    const bool exists = fs::exists(fs::symlink_status(paths[i], sec));
    for (const fs::path& in : inputs) {
      if (exists && same_file(paths[i], in))
        return fail(paths[i].string(), Status::kInvalidArgument,
                    "is an input of this command; refusing to overwrite it",
                    "extract into another folder");
    }
    if (exists && !a.overwrite)
      return fail(paths[i].string(), Status::kInvalidArgument,
                  "already exists; nothing was extracted",
                  "pass --overwrite to replace existing files (never the input), or extract into "
                  "an empty folder");
  }
  for (size_t i = 0; i < c.records.size(); ++i) {
    if (paths[i].empty()) continue;
    const fs::path& path = paths[i];
    if (Result<void> w =
            write_file_atomically(path, c.records[i].body, write_options(inputs, a.overwrite));
        !w) {
      return fail(path.string(), w.error(),
                  w.status() == Status::kInvalidArgument && !a.overwrite
                      ? "pass --overwrite to replace existing files (never the input)"
                      : "");
    }
    files[i] = path.string();  // the folder as given, plus a name that is valid UTF-8
  }
  return std::nullopt;
}

// The record summary on stdout (--json or text). `chosen`: the AO record written to -o, if any.
void print_decode(const DecodeArgs& a, const PayloadInspection& p, const Record* chosen,
                  const std::vector<std::string>& files) {
  const bool want_out = !a.output.empty();
  const Container& c = p.container;
  if (a.json) {
    nlohmann::json j = {{"file", a.input},
                        {"settings", c.settings.describe(p.e_ref)},
                        {"container_bits", p.bits},
                        {"output", want_out ? nlohmann::json(a.output) : nlohmann::json(nullptr)},
                        {"ao_record", want_out ? nlohmann::json(escape_name(chosen->name))
                                               : nlohmann::json(nullptr)},
                        {"extract_dir", a.extract_dir.empty() ? nlohmann::json(nullptr)
                                                              : nlohmann::json(a.extract_dir)}};
    j["records"] = nlohmann::json::array();
    for (size_t i = 0; i < c.records.size(); ++i) {
      const Record& r = c.records[i];
      nlohmann::json x = {{"name", escape_name(r.name)},
                          {"type", record_type_name(r.type)},
                          {"type_id", r.type},
                          {"bytes", r.body.size()}};
      if (auto ao = ao_record_json(p.records[i]); !ao.is_null()) x["ao"] = ao;
      if (r.type == RecordType::kText) {
        if (auto t = printable_text(r)) x["text"] = *t;
      }
      if (auto fracture = describe_fracture_record(p, i); !fracture.empty())
        x["fracture"] = fracture;
      if (!files[i].empty()) x["file"] = files[i];
      j["records"].push_back(x);
    }
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return;
  }
  std::ostringstream o;
  o << a.input << ": " << c.records.size() << " record" << (c.records.size() == 1 ? "" : "s")
    << ", " << p.bits << " bits at " << c.settings.describe(p.e_ref) << "\n";
  for (size_t i = 0; i < c.records.size(); ++i) {
    const Record& r = c.records[i];
    o << "  " << i + 1 << ". " << record_type_name(r.type);
    if (static_cast<uint8_t>(r.type) == 0 || static_cast<uint8_t>(r.type) > 4)
      o << " (type " << int(r.type) << ")";
    o << " '" << escape_name(r.name) << "', " << format_bytes(r.body.size());
    if (r.type == RecordType::kAo) {
      o << ": " << describe_ao_record(p.records[i]);
      if (want_out && &r == chosen) o << " -> " << a.output << " (vertex colours)";
    } else if (r.type == RecordType::kFracture) {
      o << ": fracture recipe: " << r.body.size() << " bytes; rebuild with `meshbits fracture`";
      if (const std::string d = describe_fracture_record(p, i); !d.empty()) o << " (" << d << ")";
    } else if (r.type == RecordType::kText || r.type == RecordType::kBlob) {
      if (r.type == RecordType::kText) {
        if (auto t = printable_text(r)) {
          std::string s = *t;
          if (s.size() > 60) s = s.substr(0, 57) + "...";
          o << ": \"" << s << "\"";
        }
      }
      if (!files[i].empty()) o << " -> " << files[i];
    } else {
      o << ": unknown record type, kept as opaque bytes";
    }
    o << "\n";
  }
  std::cout << o.str();
}

int run_decode(const DecodeArgs& a) {
  const bool want_out = !a.output.empty();
  if (want_out) {
    if (auto refused = refuse_output_over_input(a.output, {a.input}, false)) return *refused;
  }
  if (want_out) {
    Result<FileFormat> in_format = format_from_extension(a.input);
    Result<FileFormat> out_format = format_from_extension(a.output);
    if (!out_format) return fail(a.output, out_format.error());
    if (in_format && *in_format != *out_format) {
      return usage_error("-o " + a.output + " must have the input's format (" +
                         fs::path(a.input).extension().string() +
                         "): decode writes a copy of the mesh with vertex colours");
    }
  }
  int code = kExitOk;
  std::optional<MeshFile> file = load_mesh(a.input, code);
  if (!file) return code;
  const std::vector<fs::path> inputs = file->input_files();
  if (want_out) {
    if (auto refused = refuse_output_over_input(a.output, inputs, false)) return *refused;
  }
  Result<PayloadInspection> payload = inspect_payload(file->positions());
  if (!payload) {
    return fail(a.input, payload.error(),
                payload.status() == Status::kNoPayload
                    ? "add records with 'meshbits embed' or 'meshbits encode-ao'"
                    : "the payload cannot be trusted; nothing was written");
  }
  const PayloadInspection& p = *payload;
  const Container& c = p.container;
  if (!p.axes.is_identity())
    std::cerr << a.input << ": axes: " << p.axes.describe()
              << " (the file's axes were relabelled since the encode; AO decoded in the encode's "
                 "frame)\n";

  // The AO record that becomes OUT: --name, else the one named "ao", else the only one.
  const Record* chosen = nullptr;
  if (!a.name.empty() || want_out) {
    Result<const Record*> found = find_record(c, RecordType::kAo, a.name);
    if (found.status() == Status::kInvalidArgument) {
      return usage_error(a.input + " carries several AO records (" + describe_records(c) +
                         "): name one with --name");
    }
    if (!found && a.name.empty()) {
      return fail(a.input, Status::kNotFound, "carries no AO record to write as vertex colours",
                  "records: " + describe_records(c) +
                      "; add one with 'meshbits encode-ao', or omit -o to list and extract");
    }
    if (!found) return fail(a.input, found.error());
    chosen = *found;
  }
  std::vector<float> per_vertex;  // the vertex colours of OUT
  if (want_out) {
    Result<std::vector<float>> d = p.vertex_ao(static_cast<size_t>(chosen - c.records.data()));
    if (!d) {
      fail(a.input, d.error(),
           "AO record '" + escape_name(chosen->name) + "' cannot be used; nothing was written");
      return kExitNoPayload;
    }
    per_vertex = std::move(*d);
  }

  std::vector<std::string> files(c.records.size());  // where each record was written, if it was
  if (auto refused = extract_records(a, c, inputs, files)) return *refused;

  // Vertex colours.
  if (want_out) {
    std::vector<float> rgb(3 * per_vertex.size());
    for (size_t v = 0; v < per_vertex.size(); ++v)
      rgb[3 * v] = rgb[3 * v + 1] = rgb[3 * v + 2] = per_vertex[v];
    const bool obj = file->format() == FileFormat::kObj;
    Result<void> w =
        save_with_vertex_colors(*file, a.output, rgb, obj ? std::span<const float>() : per_vertex,
                                save_options({}, a.overwrite));
    if (!w) return fail(a.output, w.error());
  }

  print_decode(a, p, chosen, files);
  return kExitOk;
}

}  // namespace

void add_decode(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand(
      "decode", "Read every record: AO as vertex colours, blobs and texts as files");
  add_input_flags(*cmd);
  auto a = std::make_shared<DecodeArgs>();
  cmd->add_option("FILE", a->input, "Mesh carrying a payload (.glb, .gltf, .obj)")->required();
  cmd->add_option(
      "-o,--output", a->output,
      "Write the mesh with the AO record as vertex colours (same format; needs an AO record)");
  cmd->add_option("--name", a->name, "AO record to write (default: 'ao', or the only AO record)");
  cmd->add_option("--extract-dir", a->extract_dir,
                  "Write every blob and text record into this folder");
  cmd->add_flag("--json", a->json, "Print the record summary as JSON on stdout");
  cmd->add_flag(
      "--overwrite", a->overwrite,
      "Let --extract-dir files and a .gltf's new .bin replace existing files (never an input)");
  cmd->footer(
      "Without -o nothing but --extract-dir is written. glTF output: COLOR_0 (grey = AO) and a "
      "float _AO\n"
      "attribute; OBJ output: `v x y z r g b` with r = g = b = AO. Exit 3: no payload, a damaged "
      "one,\n"
      "or -o without a usable AO record (nothing is written then).");
  out.push_back({cmd, [a] { return run_decode(*a); }});
}

}  // namespace meshbits::cli
