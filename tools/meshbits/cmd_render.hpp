// meshbits CLI: the render and compare commands (cmd_render.cpp; docs/cli.md, docs/render.md).
#pragma once

#include "cli.hpp"

namespace meshbits::cli {

void add_render(CLI::App& app, Commands& out);
void add_compare(CLI::App& app, Commands& out);

}  // namespace meshbits::cli
