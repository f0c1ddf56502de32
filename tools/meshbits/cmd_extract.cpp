// meshbits extract FILE [--name NAME] -o PATH  and  meshbits verify FILE
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>

#include "cli.hpp"
#include "meshbits/core/records.hpp"

namespace meshbits::cli {
namespace {

// "axes: (x, z, -y) (...)\n" for a payload found under a relabelling of the file's axes.
std::string axes_line(const LocatedPayload& p) {
  std::string s = "axes: ";
  s += p.axes.describe();
  s += " (the file's axes were relabelled since the encode)\n";
  return s;
}

// Loads FILE and locates its payload (no record is decoded: extract and verify need only the
// container); on failure prints the error and sets `code`.
std::optional<LocatedPayload> load_payload(const std::string& path, int& code,
                                           std::vector<std::filesystem::path>* inputs = nullptr) {
  std::optional<MeshFile> file = load_positions(path, code);
  if (!file) return std::nullopt;
  if (inputs) *inputs = file->input_files();
  Result<LocatedPayload> p = locate(file->positions());
  if (!p.ok()) {
    code = fail(path, p.error(),
                p.status() == Status::kNoPayload ? "embed one with 'meshbits embed'"
                                                 : "the payload cannot be trusted");
    return std::nullopt;
  }
  return std::move(*p);
}

int run_extract(const std::string& path, const std::string& name, bool has_name,
                const std::string& out) {
  int code = kExitOk;
  if (auto refused = refuse_output_over_input(out, {path}, false)) return *refused;
  std::vector<std::filesystem::path> inputs;
  std::optional<LocatedPayload> p = load_payload(path, code, &inputs);
  if (!p) return code;
  if (auto refused = refuse_output_over_input(out, inputs, false)) return *refused;
  const Container& c = p->container;
  Result<const Record*> found = has_name ? find_named_record(c, name) : find_data_record(c);
  if (found.status() == Status::kInvalidArgument) {
    return usage_error(path + " carries several records (" + describe_records(c, false) +
                       "): name one with --name");
  }
  if (!found && !has_name) {
    return fail(path, Status::kNotFound, "no blob or text record",
                "records: " + describe_records(c, false) + "; use --name");
  }
  if (!found) return fail(path, found.error());
  const Record* rec = *found;
  if (!p->axes.is_identity()) std::cerr << path << ": " << axes_line(*p);
  if (out == "-") {
    if (std::fwrite(rec->body.data(), 1, rec->body.size(), stdout) != rec->body.size() ||
        std::fflush(stdout) != 0) {
      return fail("stdout", Status::kIoError, "write failed");
    }
    return kExitOk;
  }
  if (Result<void> w = write_file_atomically(out, rec->body, write_options(inputs)); !w.ok())
    return fail(out, w.error());
  return kExitOk;
}

int run_verify(const std::string& path, bool json, bool quiet) {
  int code = kExitOk;
  std::optional<LocatedPayload> p = load_payload(path, code);
  if (!p) {
    if (json)
      std::cout << nlohmann::json{{"file", path}, {"ok", false}, {"exit_code", code}}.dump(
                       -1, ' ', false, nlohmann::json::error_handler_t::replace)
                << "\n";
    return code;
  }
  if (json) {
    nlohmann::json j = {{"file", path},
                        {"ok", true},
                        {"records", p->container.records.size()},
                        {"bits", p->bits},
                        {"settings", p->container.settings.describe(p->e_ref)}};
    if (!p->axes.is_identity()) j["axes"] = p->axes.describe();
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!quiet) {
    std::cout << path << ": ok, " << p->container.records.size() << " record"
              << (p->container.records.size() == 1 ? "" : "s") << " ("
              << describe_records(p->container, false) << "), " << p->bits
              << " bits, checksums match\n";
    if (!p->axes.is_identity()) std::cout << axes_line(*p);
  }
  return kExitOk;
}

}  // namespace

void add_extract(CLI::App& app, Commands& out) {
  auto* cmd =
      app.add_subcommand("extract", "Write a record's bytes from a mesh's payload to a file");
  add_input_flags(*cmd);
  struct Args {
    std::string path, name, out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("FILE", a->path, "Mesh carrying a payload")->required();
  cmd->add_option("--name", a->name, "Record to extract (default: the only blob/text record)");
  cmd->add_option("-o,--output", a->out,
                  "Output file, or - for stdout (never an input; devices and FIFOs are written, "
                  "not replaced)")
      ->required();
  out.push_back(
      {cmd, [a, cmd] { return run_extract(a->path, a->name, cmd->count("--name") > 0, a->out); }});
}

void add_verify(CLI::App& app, Commands& out) {
  auto* cmd =
      app.add_subcommand("verify", "Exit 0 if the mesh carries an intact payload, 3 otherwise");
  add_input_flags(*cmd);
  struct Args {
    std::string path;
    bool json = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("FILE", a->path, "Mesh to check")->required();
  cmd->add_flag("--json", a->json, "Print the result as JSON");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  out.push_back({cmd, [a] { return run_verify(a->path, a->json, a->quiet); }});
}

}  // namespace meshbits::cli
