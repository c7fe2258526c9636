// `emask sessions list|pull|delete`: the sessions stored on the appliance.
// pull is resumable (NAME.partial files) and verified against the session's
// metadata.json files table (sizes and CRC-32).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <system_error>

#include "cli/device_commands.hpp"
#include "cli/device_json.hpp"
#include "cli/device_options.hpp"
#include "cli/device_session_wait.hpp"

namespace emask::host::cli {

namespace {

namespace ph = protocol::hid;

struct ListOptions {
    DeviceOptions device;
    bool json = false;
};

struct PullOptions {
    DeviceOptions device;
    std::string id;
    bool all = false;
    std::string out;
    bool json = false;
};

struct DeleteOptions {
    DeviceOptions device;
    std::string id;
};

std::uint32_t parse_session_id(const std::string& text) {
    return static_cast<std::uint32_t>(
        parse_unsigned("session ID", text, 1, std::numeric_limits<std::uint32_t>::max()));
}

std::vector<ph::SessionEntry> list_or_throw(device::DeviceClient& client) {
    auto sessions = client.list_sessions();
    if (!sessions)
        throw CommandFailure(exit_code_for(sessions.status()),
                             "list-sessions: " + sessions.status().message());
    return std::move(*sessions);
}

void make_dir(const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir))
        throw CommandFailure(kExitUsage, "--out: cannot create the directory '" + dir + "'" +
                                             (ec ? ": " + ec.message() : std::string()));
}

int run_list(const CLI::App& cmd, const ListOptions& o) {
    reject_extras(cmd);
    device::DeviceClient client = connect_device(o.device);
    const std::vector<ph::SessionEntry> sessions = list_or_throw(client);
    if (o.json) {
        nlohmann::json list = nlohmann::json::array();
        for (const ph::SessionEntry& e : sessions) list.push_back(session_json(e));
        std::cout << list.dump(2) << "\n";
        return kExitOk;
    }
    if (sessions.empty()) {
        std::cerr << "emask sessions list: no sessions stored on " << client.url() << "\n";
        return kExitOk;
    }
    std::printf("%-10s  %-5s  %-10s  %-20s  %10s  %5s\n", "ID", "KIND", "STATE", "CREATED (UTC)", "BYTES",
                "FILES");
    for (const ph::SessionEntry& e : sessions)
        std::printf("%-10u  %-5s  %-10s  %-20s  %10u  %5u\n", static_cast<unsigned>(e.session_id),
                    kind_name(e.kind), e.complete ? "complete" : "incomplete",
                    iso8601_utc(e.created_unix_us).c_str(), static_cast<unsigned>(e.total_bytes),
                    static_cast<unsigned>(e.file_count));
    return kExitOk;
}

void print_pulled(const device::PullResult& r) {
    std::uint64_t bytes = 0;
    std::uint64_t fetched = 0;
    for (const device::PulledFile& f : r.files) {
        bytes += f.bytes;
        fetched += f.fetched ? 1 : 0;
    }
    std::cout << "session " << r.session_id << " " << (r.complete ? "complete" : "incomplete") << ": "
              << r.files.size() << " files (" << fetched << " fetched, " << r.files.size() - fetched
              << " already there), " << bytes << " bytes in " << r.dir << "\n";
}

int run_pull(const CLI::App& cmd, const PullOptions& o) {
    reject_extras(cmd);
    if (o.all == !o.id.empty()) throw CommandFailure(kExitUsage, "give a session ID or --all (not both)");
    const std::uint32_t single = o.all ? 0 : parse_session_id(o.id);
    if (o.out.empty()) throw CommandFailure(kExitUsage, "--out DIR is required (where the files go)");
    make_dir(o.out);
    device::DeviceClient client = connect_device(o.device);

    std::vector<std::uint32_t> ids;
    if (o.all) {
        for (const ph::SessionEntry& e : list_or_throw(client)) ids.push_back(e.session_id);
        if (ids.empty()) std::cerr << "emask sessions pull: no sessions stored on " << client.url() << "\n";
    } else {
        ids.push_back(single);
    }

    int code = kExitOk;
    nlohmann::json results = nlohmann::json::array();
    std::vector<std::uint32_t> incomplete;
    for (const std::uint32_t id : ids) {
        const std::string dir =
            o.all ? (std::filesystem::path(o.out) / session_dir_name(id)).string() : o.out;
        try {
            const device::PullResult r = pull_with_progress(client, id, dir);
            if (o.json)
                results.push_back(pull_result_json(r));
            else
                print_pulled(r);
            if (!r.complete) {
                incomplete.push_back(id);
                std::cerr << "emask sessions pull: session " << id << " is incomplete ("
                          << (r.incomplete_reason.empty() ? "the device marked it so" : r.incomplete_reason)
                          << "); its files are kept in " << dir << "\n";
            }
        } catch (const CommandFailure& failure) {
            if (!o.all) throw;
            // One bad session must not keep the others from being saved.
            std::cerr << "emask sessions pull: " << failure.what() << "\n";
            if (code == kExitOk) code = failure.code();
        }
    }
    if (o.json) std::cout << (o.all ? results.dump(2) : results.at(0).dump(2)) << "\n";
    if (code != kExitOk) return code;
    return incomplete.empty() ? kExitOk : kExitIncomplete;
}

int run_delete(const CLI::App& cmd, const DeleteOptions& o) {
    reject_extras(cmd);
    if (o.id.empty()) throw CommandFailure(kExitUsage, "give the session ID to delete");
    const std::uint32_t id = parse_session_id(o.id);
    device::DeviceClient client = connect_device(o.device);
    command_or_throw(client, ph::DeleteSession{id});
    std::cout << "deleted session " << id << "\n";
    return kExitOk;
}

}  // namespace

void add_sessions_command(CLI::App& app) {
    CLI::App* sessions = app.add_subcommand("sessions", "The sessions stored on the appliance");
    sessions->allow_extras();

    auto list = std::make_shared<ListOptions>();
    CLI::App* list_cmd = sessions->add_subcommand("list", "List the stored sessions, newest first");
    list_cmd->allow_extras();
    add_device_options(*list_cmd, list->device);
    list_cmd->add_flag("--json", list->json, "Print a JSON array");
    list_cmd->callback(
        [list_cmd, list] { run_as_callback("sessions list", [&] { return run_list(*list_cmd, *list); }); });

    auto pull = std::make_shared<PullOptions>();
    CLI::App* pull_cmd = sessions->add_subcommand("pull", "Copy a session (or --all) into a directory");
    pull_cmd->allow_extras();
    add_device_options(*pull_cmd, pull->device);
    pull_cmd->add_option("id", pull->id, "Session ID");
    pull_cmd->add_flag("--all", pull->all, "Every session, each into DIR/<10-digit id>/");
    pull_cmd->add_option("--out", pull->out, "Directory (created)");
    pull_cmd->add_flag("--json", pull->json, "Print what was pulled as JSON");
    pull_cmd->callback(
        [pull_cmd, pull] { run_as_callback("sessions pull", [&] { return run_pull(*pull_cmd, *pull); }); });

    auto del = std::make_shared<DeleteOptions>();
    CLI::App* delete_cmd = sessions->add_subcommand("delete", "Delete a stored session");
    delete_cmd->allow_extras();
    add_device_options(*delete_cmd, del->device);
    delete_cmd->add_option("id", del->id, "Session ID");
    delete_cmd->callback([delete_cmd, del] {
        run_as_callback("sessions delete", [&] { return run_delete(*delete_cmd, *del); });
    });

    sessions->callback([sessions] {
        run_as_callback("sessions", [&] {
            if (!sessions->get_subcommands().empty()) return kExitOk;
            reject_extras(*sessions);
            throw CommandFailure(kExitUsage, "give a subcommand: list | pull | delete");
        });
    });
}

}  // namespace emask::host::cli
