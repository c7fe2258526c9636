// emask: the host command-line tool for the emask capture appliance.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"

int main(int argc, char** argv) {
    CLI::App app{"emask: host tool for the emask electronic-mask capture appliance"};
    app.require_subcommand(1);
    app.set_version_flag("--version", EMASK_VERSION);

    emask::host::add_protocol_command(app);
    emask::host::add_track_command(app);
    emask::host::add_slitscan_command(app);
    emask::host::add_model_command(app);
    emask::host::add_model_texture_commands(app);
    emask::host::add_warp_command(app);
    emask::host::add_render_command(app);
    emask::host::add_device_commands(app);
    emask::host::add_view_command(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        // Subcommands report their own errors; this is the last line of
        // defence so that nothing ever ends in std::terminate.
        std::cerr << "emask: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
