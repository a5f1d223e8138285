// The `gapless` subcommands. Each add_*_command registers itself on the CLI11 app; its callback
// stores the process exit code in `exit_code`. Callers: host_sim/main.cpp only.
#pragma once

#include <CLI/CLI.hpp>

namespace host_sim {

void add_demo_command(CLI::App& app, int& exit_code);
void add_send_command(CLI::App& app, int& exit_code);
void add_listen_command(CLI::App& app, int& exit_code);
void add_model_command(CLI::App& app, int& exit_code);
void add_clean_command(CLI::App& app, int& exit_code);
void add_sim_command(CLI::App& app, int& exit_code);
void add_info_command(CLI::App& app, int& exit_code);
void add_convert_command(CLI::App& app, int& exit_code);
void add_filter_command(CLI::App& app, int& exit_code);
void add_fill_command(CLI::App& app, int& exit_code);
void add_probe_command(CLI::App& app, int& exit_code);

}  // namespace host_sim
