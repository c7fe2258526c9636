// emask-hw: check each appliance device on its own, like rpicam-hello,
// gpioinfo or candump, through the same drivers the firmware uses.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.hpp"

int main(int argc, char** argv) {
    CLI::App app{"emask-hw: bring-up tool for the emask appliance's devices"};
    app.require_subcommand(1);
    app.set_version_flag("--version", EMASK_VERSION);

    // Each add_*_command is defined in its own file; see commands.hpp.
    // (Registered here as the device classes arrive.)
    emask::hw::add_can_command(app);
    emask::hw::add_turntable_command(app);
    emask::hw::add_camera_command(app);
    emask::hw::add_gpio_command(app);
    emask::hw::add_light_command(app);
    emask::hw::add_hid_command(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        std::cerr << "emask-hw: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
