// emask-sim-score: how well the appliance's outputs match the simulated
// world's truth (docs/demo.md).
//
//   emask-sim-score scan --session DIR --truth DIR [--board board.toml] [--max-shift N] [--json]
//       the scanned panorama against the subject's cylindrical truth:
//       misregistration (columns, degrees), NCC, PSNR
//   emask-sim-score tracking --tracks tracks.csv --latency latency.csv --truth DIR
//                            [--frame-key relative|index|seq] [--match-px R] [--json]
//       the live tracks against the true dot centres: RMS, median, p95, matched fraction
//   emask-sim-score performer --tracks tracks.csv --latency latency.csv --truth DIR
//                             --warped DIR --out DIR [--max-frames N] [--frame-key relative|index|seq]
//       the inputs of `emask render --side-by-side` for the frames that have
//       a warped render: times.csv for `emask-sim-performance --times`, the
//       tracks renumbered 0..M-1, and the renders linked under the same numbers
//   emask-sim-score get FILE KEY[.KEY...]
//       one value of a JSON file (live-summary.json, the scores above) for a
//       shell script that must not depend on jq: numbers and strings bare
//
// Exit codes: 0 ok, 1 a file could not be read or written, 2 bad arguments.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "sim_score_performer.hpp"
#include "sim_score_scan.hpp"
#include "sim_score_tracking.hpp"

namespace {

namespace tools = emask::sim::tools;
namespace fs = std::filesystem;
using nlohmann::json;

int fail(const std::string& message, int code = 1) {
    std::cerr << "emask-sim-score: " << message << "\n";
    return code;
}

bool read_text(const std::string& path, std::string& out) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::stringstream ss;
    ss << in.rdbuf();
    out = ss.str();
    return true;
}

struct TrackingInputs {
    std::map<int, std::vector<tools::TrackSpot>> tracks;
    std::map<int, tools::LiveFrame> frames;
    tools::TruthByTime truth;
};

int load_tracking(const std::string& tracks_path, const std::string& latency_path,
                  const std::string& truth_dir, tools::FrameKey key, TrackingInputs& in) {
    std::string text;
    if (!read_text(tracks_path, text)) return fail("cannot read --tracks " + tracks_path);
    auto tracks = tools::read_track_spots(text);
    if (!tracks) return fail(tracks_path + ": " + tracks.status().message());
    if (!read_text(latency_path, text)) return fail("cannot read --latency " + latency_path);
    auto frames = tools::read_live_frames(text, key);
    if (!frames) return fail(latency_path + ": " + frames.status().message());
    auto truth = tools::read_truth_by_time(truth_dir);
    if (!truth) return fail(truth.status().message());
    in.tracks = std::move(*tracks);
    in.frames = std::move(*frames);
    in.truth = std::move(*truth);
    return 0;
}

int run_scan(const tools::ScanScoreInputs& inputs, bool as_json) {
    auto score = tools::score_scan(inputs);
    if (!score) return fail(score.status().message());
    const tools::ScanScore& s = *score;
    if (as_json) {
        std::cout << json{{"columns", s.columns},
                          {"filled_columns", s.filled_columns},
                          {"samples", s.comparison.samples},
                          {"shift_columns", s.comparison.shift_columns},
                          {"shift_deg", s.shift_deg},
                          {"shift_mm_at_100mm", s.shift_mm_at_100mm},
                          {"best_ncc", s.comparison.best_ncc},
                          {"ncc_at_zero", s.comparison.ncc_at_zero},
                          {"unmirrored_ncc", s.comparison.unmirrored_ncc},
                          {"psnr_db", s.comparison.psnr_db}}
                         .dump(2)
                  << "\n";
        return 0;
    }
    std::printf(
        "scan: %u columns (%u filled), %zu truth texels compared\n"
        "  misregistration %.2f columns = %.3f deg (%.2f mm at a 100 mm radius)\n"
        "  NCC %.4f at the best shift, %.4f at zero, %.4f mirrored the wrong way (control); PSNR %.2f dB\n",
        s.columns, s.filled_columns, s.comparison.samples, s.comparison.shift_columns, s.shift_deg,
        s.shift_mm_at_100mm, s.comparison.best_ncc, s.comparison.ncc_at_zero, s.comparison.unmirrored_ncc,
        s.comparison.psnr_db);
    return 0;
}

int run_tracking(const TrackingInputs& in, const tools::TrackingScoreOptions& options, bool as_json) {
    const tools::TrackingScore s = tools::score_tracking(in.tracks, in.frames, in.truth, options);
    if (s.frames_matched == 0)
        return fail(
            "no tracks.csv frame matches a truth frame by mid-exposure (wrong --truth, --latency or "
            "--frame-key?)");
    if (as_json) {
        std::cout << json{{"frames", s.frames},
                          {"frames_matched", s.frames_matched},
                          {"seq_mismatches", s.seq_mismatches},
                          {"spots_measured", s.spots_measured},
                          {"spots_matched", s.spots_matched},
                          {"visible_dots", s.visible_dots},
                          {"dots_covered", s.dots_covered},
                          {"match_radius_px", options.match_radius_px},
                          {"rms_px", s.rms_px},
                          {"median_px", s.median_px},
                          {"p95_px", s.p95_px},
                          {"max_px", s.max_px},
                          {"matched_fraction", s.matched_fraction},
                          {"coverage", s.coverage}}
                         .dump(2)
                  << "\n";
        return 0;
    }
    std::printf(
        "tracking: %zu/%zu frames matched to the truth by mid-exposure (%zu sequence mismatches)\n"
        "  %zu/%zu measured spots within %.1f px of a visible true dot (matched fraction %.4f)\n"
        "  error RMS %.4f px, median %.4f px, p95 %.4f px, max %.4f px\n"
        "  %zu/%zu visible true dots covered (%.4f)\n",
        s.frames_matched, s.frames, s.seq_mismatches, s.spots_matched, s.spots_measured,
        options.match_radius_px, s.matched_fraction, s.rms_px, s.median_px, s.p95_px, s.max_px,
        s.dots_covered, s.visible_dots, s.coverage);
    return 0;
}

int run_performer(const TrackingInputs& in, const std::string& warped_dir, const std::string& out_dir,
                  int max_frames) {
    auto written =
        tools::write_performer_inputs(in.tracks, in.frames, in.truth, warped_dir, out_dir, max_frames);
    if (!written) return fail(written.status().message());
    std::cout << "wrote " << *written << " frames' times, tracks and warped renders to " << out_dir << "\n";
    return 0;
}

int run_get(const std::string& path, const std::string& dotted) {
    std::string text;
    if (!read_text(path, text)) return fail("cannot read " + path);
    const json doc = json::parse(text, nullptr, false);
    if (doc.is_discarded()) return fail(path + ": not JSON");
    const json* at = &doc;
    std::stringstream keys(dotted);
    for (std::string key; std::getline(keys, key, '.');) {
        if (!at->is_object() || !at->contains(key)) return fail(path + ": no key '" + dotted + "'");
        at = &(*at)[key];
    }
    if (at->is_string()) {
        std::cout << at->get<std::string>() << "\n";
    } else if (at->is_number_float()) {
        std::printf("%.6g\n", at->get<double>());
    } else {
        std::cout << at->dump() << "\n";
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Score the simulated appliance's outputs against the world's truth"};
    app.require_subcommand(1);
    bool as_json = false;
    const std::map<std::string, tools::FrameKey> keys{{"relative", tools::FrameKey::kRelative},
                                                      {"index", tools::FrameKey::kIndex},
                                                      {"seq", tools::FrameKey::kSeq}};

    tools::ScanScoreInputs scan_in;
    std::string board;
    auto* scan = app.add_subcommand("scan", "The scanned panorama against the cylindrical truth");
    scan->add_option("--session", scan_in.session_dir, "Session folder (panorama.png, panorama_mask.png)")
        ->required();
    scan->add_option("--truth", scan_in.truth_dir, "emask-sim's truth folder (cylinder.json, ...)")
        ->required();
    scan->add_option("--board", board, "Board file whose [calibration] gives the camera");
    scan->add_option("--max-shift", scan_in.max_shift_columns, "Largest shift searched, columns")
        ->check(CLI::Range(0, 512));
    scan->add_flag("--json", as_json, "Print the score as JSON");

    std::string tracks, latency, truth_dir, warped, out;
    tools::FrameKey key = tools::FrameKey::kRelative;
    tools::TrackingScoreOptions options;
    int max_frames = 0;
    auto* tracking = app.add_subcommand("tracking", "The live tracks against the true dot centres");
    auto* performer =
        app.add_subcommand("performer", "Inputs of emask render --side-by-side for the live run");
    for (CLI::App* sub : {tracking, performer}) {
        sub->add_option("--tracks", tracks, "tracks.csv of emask track --live")->required();
        sub->add_option("--latency", latency, "latency.csv of the same run (frame_seq, mid_exposure_us)")
            ->required();
        sub->add_option("--truth", truth_dir, "emask-sim's truth folder (frames.jsonl)")->required();
        sub->add_option("--frame-key", key,
                        "What tracks.csv's frame is: relative (frame_seq - the first row's, emask track "
                        "--live), index "
                        "(latency.csv row) or seq (latency.csv's own frame column wins)")
            ->transform(CLI::CheckedTransformer(keys, CLI::ignore_case));
    }
    tracking->add_option("--match-px", options.match_radius_px, "Largest distance to a true dot, px")
        ->check(CLI::Range(0.01, 100.0));
    tracking->add_flag("--json", as_json, "Print the score as JSON");
    performer->add_option("--warped", warped, "Folder of the warped renders (frame_NNNNN.png)")->required();
    performer->add_option("--out", out, "Output folder")->required();
    performer->add_option("--max-frames", max_frames, "At most this many frames, evenly spread (0: all)")
        ->check(CLI::Range(0, 1000000));

    std::string get_file, get_key;
    auto* get = app.add_subcommand("get", "Print one value of a JSON file");
    get->add_option("file", get_file, "JSON file")->required();
    get->add_option("key", get_key, "Key path, dot-separated (latency.exposure_to_warped.p99_us)")
        ->required();

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);  // prints the usage or the error
        return rc == 0 ? 0 : 2;
    }
    if (scan->parsed()) {
        if (!board.empty()) {
            auto camera = tools::slit_camera_from_board(board);
            if (!camera) return fail(camera.status().message(), 2);
            scan_in.camera = *camera;
        }
        return run_scan(scan_in, as_json);
    }
    if (get->parsed()) return run_get(get_file, get_key);
    TrackingInputs in;
    if (const int rc = load_tracking(tracks, latency, truth_dir, key, in); rc != 0) return rc;
    if (tracking->parsed()) return run_tracking(in, options, as_json);
    return run_performer(in, warped, out, max_frames);
}
