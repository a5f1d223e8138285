// gapless: the host tool (file conversion, filtering, filling, simulation, evaluation).
// Every error ends as one line on stderr and a non-zero exit code.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "host_sim/commands.hpp"
#include "host_sim/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gapless: clean, labeled, gap-free marker trajectories"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "gapless 0.1.0");
  int exit_code = 0;
  host_sim::add_demo_command(app, exit_code);
  host_sim::add_send_command(app, exit_code);
  host_sim::add_listen_command(app, exit_code);
  host_sim::add_model_command(app, exit_code);
  host_sim::add_clean_command(app, exit_code);
  host_sim::add_sim_command(app, exit_code);
  host_sim::add_info_command(app, exit_code);
  host_sim::add_convert_command(app, exit_code);
  host_sim::add_filter_command(app, exit_code);
  host_sim::add_fill_command(app, exit_code);
  host_sim::add_probe_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "gapless: %s\n", e.what());
    return e.get_exit_code() == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gapless: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
