#include "cli/view_live_source.hpp"

#include <iostream>

#include "live/live_session.hpp"

namespace emask::host {

void add_live_source_options(CLI::App& cmd, ViewLiveOptions& o) {
    cmd.add_option("--out", o.out, "--live: the recording directory (as emask track --live)");
    cmd.add_option("--auto", o.auto_count, "--live: detect up to N spots (default 64)");
    cli::add_live_session_flags(cmd, o.session);
}

ViewLiveSource open_live_source(const std::string& model, const std::string& texture, const std::string& map,
                                const ViewLiveOptions& o) {
    ViewLiveSource source;
    live::LiveOptions options;
    try {
        const int auto_count = o.auto_count.empty()
                                   ? 0
                                   : static_cast<int>(cli::parse_unsigned("--auto", o.auto_count, 1, 65'535));
        options = cli::parse_live_session_flags(o.session, auto_count, model, texture, map, o.out);
    } catch (const cli::CommandFailure& e) {
        source.error = e.what();
        source.exit_code = e.code();
        return source;
    }
    auto session = live::LiveSession::start(options);
    if (!session) {
        source.error = session.status().message();
        source.exit_code = live::exit_code_of(session.status());
        return source;
    }
    source.feed = std::move(*session);
    return source;
}

int finish_live_source(live::LiveFeed& feed, const ViewLiveOptions& o) {
    auto* session = dynamic_cast<live::LiveSession*>(&feed);
    if (session == nullptr) return 0;
    session->stop();
    const live::LiveOutcome outcome = session->wait();
    if (outcome.exit_code != 0 && !outcome.message.empty())
        std::cerr << "emask view: " << outcome.message << "\n";
    if (o.session.json && !outcome.summary_path.empty()) {
        cli::print_live_summary(outcome.summary_path);
    } else if (!outcome.summary_path.empty()) {
        std::cerr << "emask view: the recording is in " << o.out << " (" << outcome.end_reason << ")\n";
    }
    return outcome.exit_code;
}

}  // namespace emask::host
