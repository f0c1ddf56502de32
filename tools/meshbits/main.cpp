// meshbits command-line tool: parses the command line and dispatches to one command per file.
#include <iostream>

#include "cli.hpp"
#include "cmd_render.hpp"

#ifndef MESHBITS_VERSION
#define MESHBITS_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  using namespace meshbits::cli;
  install_cleanup_handlers();
  CLI::App app{"meshbits: hide data in the low mantissa bits of a mesh's vertex positions",
               "meshbits"};
  app.set_version_flag("--version", std::string("meshbits ") + MESHBITS_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 ok, 1 usage, 2 I/O or parse error, 3 no or corrupt payload, 4 payload does "
      "not fit.\n"
      "Run 'meshbits COMMAND --help' for a command's options. Docs: docs/cli.md, docs/format.md.");
  Commands commands;
  add_info(app, commands);
  add_embed(app, commands);
  add_extract(app, commands);
  add_verify(app, commands);
  add_encode_fracture(app, commands);
  add_fracture(app, commands);
  add_encode_ao(app, commands);
  add_decode(app, commands);
  add_render(app, commands);
  add_compare(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what());
  }
  for (const Command& c : commands) {
    if (c.app->parsed()) {
      try {
        return c.run();
      } catch (const std::bad_alloc&) {
        std::cerr << "meshbits: error: out of memory\n";
        return kExitIo;
      } catch (const std::exception& e) {
        std::cerr << "meshbits: error: internal error: " << e.what() << "\n";
        return kExitIo;
      }
    }
  }
  return usage_error("no command given");
}
