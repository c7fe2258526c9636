#include "daemon/pipeline/tracking_pipeline.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "emask/protocol/hid/coordinates.hpp"
#include "pipeline_fixtures.hpp"

namespace emask::firmware::daemon {
namespace {

namespace hid = protocol::hid;
using test::Dot;
using test::TestImage;

constexpr std::uint32_t kWidth = 160;
constexpr std::uint32_t kHeight = 120;

// Three dots drifting 0.3 px per frame; dot 1 is hidden in `hidden_frame`.
TestImage moving_dots(int frame, int hidden_frame = -1) {
    std::vector<Dot> dots = {
        {40.3 + 0.3 * frame, 30.7, 200}, {100.6, 50.2 + 0.3 * frame, 180}, {70.1 - 0.3 * frame, 90.4, 160}};
    if (frame == hidden_frame) dots.erase(dots.begin() + 1);
    return test::dot_frame(kWidth, kHeight, dots);
}

const std::vector<tracker::Seed> kSeeds = {{5, 40.0, 31.0}, {7, 101.0, 50.0}, {9, 70.0, 90.0}};

TrackingPipelineConfig config(std::size_t max_spots = 8) {
    TrackingPipelineConfig c;
    c.tracker.max_spots = max_spots;
    c.max_width_px = kWidth;
    c.max_height_px = kHeight;
    return c;
}

hid::StartTracking request(std::uint16_t max_spots) {
    hid::StartTracking r;
    r.max_spots = max_spots;
    r.frame_rate_hz = 100;
    r.exposure_us = 500;
    return r;
}

drivers::FrameMeta meta_of(int frame) {
    drivers::FrameMeta m;
    m.sequence = (std::uint64_t{1} << 32) + 10 + static_cast<std::uint64_t>(frame);  // wraps on the wire
    m.mid_exposure_us = 5'000'000 + 10'000 * static_cast<std::uint64_t>(frame);
    m.exposure_us = 500;
    return m;
}

// The protocol record of a tracker spot, written out independently.
hid::SpotRecord expected_record(const tracker::Spot& s) {
    hid::SpotRecord r;
    r.id = s.id;
    r.state = s.state == tracker::SpotState::kTracked ? hid::SpotState::kTracked
              : s.state == tracker::SpotState::kLost  ? hid::SpotState::kLost
                                                      : hid::SpotState::kReacquired;
    r.merged = (s.flags & tracker::spot_flags::kMerged) != 0;
    r.near_edge = (s.flags & tracker::spot_flags::kNearEdge) != 0;
    r.rms_radius_q4_px = static_cast<std::uint8_t>(std::min(std::round(s.size_px * 16), 255.0));
    r.x_q10_px = static_cast<std::int32_t>(std::round(s.x_px * 1024));
    r.y_q10_px = static_cast<std::int32_t>(std::round(s.y_px * 1024));
    r.intensity_dn = s.intensity > 0 ? static_cast<std::uint32_t>(std::round(s.intensity)) : 0;
    return r;
}

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::string field;
    std::istringstream in(s);
    while (std::getline(in, field, sep)) out.push_back(field);
    if (!s.empty() && s.back() == sep) out.emplace_back();
    return out;
}

TEST(PipelineTracking, SeededRunStreamsExactlyWhatTheTrackerMeasures) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    ASSERT_EQ(p.begin(request(3), kSeeds, records), "");
    tracker::TrackerConfig tc;
    tc.max_spots = 3;
    tracker::Tracker reference(tc);
    reference.reserve(kWidth, kHeight);
    ASSERT_EQ(reference.set_seeds(kSeeds), tracker::TrackerError::kNone);

    for (int f = 0; f < 6; ++f) {
        const TestImage img = moving_dots(f);
        const drivers::MonotonicUs dequeued = drivers::monotonic_now_us();
        const TrackingFrameResult r = p.on_frame(img.view(), meta_of(f), dequeued, frames, records);
        const auto truth =
            reference.track(tracker::Gray8View(img.pixels.data(), kWidth, kHeight, img.stride_bytes));
        ASSERT_TRUE(r.used);
        EXPECT_TRUE(r.posted);
        EXPECT_TRUE(r.recorded);
        EXPECT_FALSE(r.seeded);
        ASSERT_EQ(r.spots, 3u);
        ASSERT_EQ(frames.frames.size(), static_cast<std::size_t>(f + 1));
        const test::PostedFrame& posted = frames.frames.back();
        EXPECT_EQ(posted.header.frame_seq, 10u + static_cast<std::uint32_t>(f));
        EXPECT_EQ(posted.header.timestamp_us, meta_of(f).mid_exposure_us);
        EXPECT_EQ(posted.header.exposure_us, 500u);
        EXPECT_EQ(posted.header.width_px, kWidth);
        EXPECT_EQ(posted.header.height_px, kHeight);
        EXPECT_EQ(posted.dequeued_us, dequeued);
        EXPECT_GE(posted.tracked_us, dequeued);
        EXPECT_LT(posted.tracked_us, dequeued + 1'000'000);
        ASSERT_EQ(posted.spots.size(), truth.size());
        for (std::size_t i = 0; i < truth.size(); ++i)
            EXPECT_EQ(posted.spots[i], expected_record(truth[i])) << f;
    }
    // The dots were found: ids in seed order, positions near the truth.
    const auto& last = frames.frames.back().spots;
    EXPECT_EQ(last[1].id, 7);
    EXPECT_EQ(last[1].state, hid::SpotState::kTracked);
    EXPECT_NEAR(hid::q10_to_px(last[1].y_q10_px), 50.2 + 0.3 * 5, 0.05);
    EXPECT_EQ(p.counters().frames, 6u);
    EXPECT_EQ(p.counters().frames_posted, 6u);
    EXPECT_EQ(p.counters().frames_recorded, 6u);
    EXPECT_EQ(p.counters().spots, 3u);
}

TEST(PipelineTracking, CsvHasTheHeaderThenOneParseableRowPerStreamedSpot) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    ASSERT_EQ(p.begin(request(3), kSeeds, records), "");
    for (int f = 0; f < 4; ++f) p.on_frame(moving_dots(f).view(), meta_of(f), 1, frames, records);

    for (const std::string& name : records.names) EXPECT_EQ(name, "tracks.csv");
    ASSERT_FALSE(records.chunks.empty());
    EXPECT_EQ(records.chunks.front(), TrackingPipeline::csv_header());
    const std::vector<std::string> lines = split(records.all_text(), '\n');
    ASSERT_EQ(lines.size(), 1 + 4 * 3 + 1);  // header, rows, the empty piece after the last '\n'
    EXPECT_EQ(lines.back(), "");
    EXPECT_EQ(lines[0], "frame_seq,mid_exposure_us,spot_id,state,x_px,y_px,intensity_dn,rms_radius_px,flags");
    for (std::size_t row = 0; row < 12; ++row) {
        const std::vector<std::string> f = split(lines[1 + row], ',');
        ASSERT_EQ(f.size(), 9u) << lines[1 + row];
        const test::PostedFrame& frame = frames.frames[row / 3];
        const hid::SpotRecord& s = frame.spots[row % 3];
        EXPECT_EQ(std::stoull(f[0]), frame.header.frame_seq);
        EXPECT_EQ(std::stoull(f[1]), frame.header.timestamp_us);
        EXPECT_EQ(std::stoul(f[2]), s.id);
        EXPECT_EQ(f[3], hid::to_string(s.state));
        // x/y: the wire's q10 is recovered exactly.
        EXPECT_EQ(std::lround(std::stod(f[4]) * 1024), s.x_q10_px);
        EXPECT_EQ(std::lround(std::stod(f[5]) * 1024), s.y_q10_px);
        EXPECT_GE(f[4].size() - f[4].find('.') - 1, 4u);
        EXPECT_EQ(std::stoul(f[6]), s.intensity_dn);
        EXPECT_EQ(std::stod(f[7]) * 16, s.rms_radius_q4_px);
        EXPECT_EQ(std::stoul(f[8]), (s.merged ? 1u : 0u) | (s.near_edge ? 2u : 0u));
    }
}

TEST(PipelineTracking, CsvWritesNegativeAndEdgeCoordinatesExactly) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    // No dots where the seeds are: both stay lost at their seed position.
    const std::vector<tracker::Seed> seeds = {{1, -0.4, 0.2}, {2, 159.4, 119.4}};
    ASSERT_EQ(p.begin(request(2), seeds, records), "");
    p.on_frame(test::dot_frame(kWidth, kHeight, {}).view(), meta_of(0), 1, frames, records);
    ASSERT_EQ(records.chunks.size(), 2u);
    const std::vector<std::string> rows = split(records.chunks[1], '\n');
    ASSERT_EQ(rows.size(), 3u);
    // q10 = round(px * 1024): -410, 205, 163226, 122266; written as q10 / 1024 to 6 decimals.
    EXPECT_EQ(rows[0].substr(0, rows[0].rfind(',')), "10,5000000,1,lost,-0.400391,0.200195,0,0.0000");
    EXPECT_EQ(rows[1].substr(0, rows[1].rfind(',')), "10,5000000,2,lost,159.400391,119.400391,0,0.0000");
    EXPECT_EQ(frames.frames[0].spots[0].x_q10_px, -410);
    EXPECT_EQ(frames.frames[0].spots[1].y_q10_px, 122266);
}

TEST(PipelineTracking, BlinkIsLostThenReacquiredWithTheSameId) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    ASSERT_EQ(p.begin(request(3), kSeeds, records), "");
    std::vector<TrackingFrameResult> results;
    for (int f = 0; f < 8; ++f)
        results.push_back(p.on_frame(moving_dots(f, 4).view(), meta_of(f), 1, frames, records));
    EXPECT_EQ(results[3].lost, 0u);
    EXPECT_EQ(results[4].lost, 1u);
    EXPECT_EQ(results[4].tracked, 2u);
    EXPECT_EQ(results[5].reacquired, 1u);
    EXPECT_EQ(results[6].tracked, 3u);
    EXPECT_EQ(frames.frames[4].spots[1].id, 7);
    EXPECT_EQ(frames.frames[4].spots[1].state, hid::SpotState::kLost);
    EXPECT_EQ(frames.frames[4].spots[1].intensity_dn, 0u);
    EXPECT_EQ(frames.frames[5].spots[1].id, 7);
    EXPECT_EQ(frames.frames[5].spots[1].state, hid::SpotState::kReacquired);
    EXPECT_EQ(p.counters().spots_lost_events, 1u);
    EXPECT_EQ(p.counters().spots_reacquired_events, 1u);
    // The lost spot's row is in the CSV too, by its protocol name.
    const std::string text = records.all_text();
    EXPECT_NE(text.find(",7,lost,"), std::string::npos);
    EXPECT_NE(text.find(",7,reacquired,"), std::string::npos);
}

TEST(PipelineTracking, AutoModeDetectsUntilSpotsAppearAndKeepsTheBrightest) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    ASSERT_EQ(p.begin(request(2), {}, records), "");
    const TestImage empty = test::dot_frame(kWidth, kHeight, {});
    for (int f = 0; f < 3; ++f) {
        const TrackingFrameResult r = p.on_frame(empty.view(), meta_of(f), 1, frames, records);
        EXPECT_TRUE(r.used);
        EXPECT_TRUE(r.posted);
        EXPECT_FALSE(r.seeded);
        EXPECT_EQ(r.spots, 0u);
    }
    EXPECT_EQ(p.counters().detections, 3u);
    ASSERT_EQ(frames.frames.size(), 3u);
    EXPECT_TRUE(frames.frames[0].spots.empty());
    EXPECT_EQ(frames.frames[2].header.frame_seq, 12u);
    EXPECT_EQ(records.chunks.size(), 1u);  // the header only: no spot, no row

    const TrackingFrameResult seeded = p.on_frame(moving_dots(3).view(), meta_of(3), 1, frames, records);
    EXPECT_TRUE(seeded.seeded);
    ASSERT_EQ(seeded.spots, 2u);
    const auto& spots = frames.frames.back().spots;
    // ids 0..n-1 in raster order of the two brightest (peaks 200 at y 30.7, 180 at y 51.1).
    EXPECT_EQ(spots[0].id, 0);
    EXPECT_EQ(spots[1].id, 1);
    EXPECT_NEAR(hid::q10_to_px(spots[0].y_q10_px), 30.7, 0.1);
    EXPECT_NEAR(hid::q10_to_px(spots[1].x_q10_px), 100.6, 0.1);
    // Later frames track instead of detecting again.
    const TrackingFrameResult next = p.on_frame(moving_dots(4).view(), meta_of(4), 1, frames, records);
    EXPECT_FALSE(next.seeded);
    EXPECT_EQ(next.tracked + next.reacquired, 2u);
    EXPECT_EQ(p.counters().detections, 4u);
    EXPECT_EQ(p.counters().spots, 2u);
}

TEST(PipelineTracking, RefusalsAreCountedNotHidden) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    ASSERT_EQ(p.begin(request(3), kSeeds, records), "");
    frames.refuse = true;
    TrackingFrameResult r = p.on_frame(moving_dots(0).view(), meta_of(0), 1, frames, records);
    EXPECT_FALSE(r.posted);
    EXPECT_TRUE(r.recorded);
    frames.refuse = false;
    records.refuse = true;
    r = p.on_frame(moving_dots(1).view(), meta_of(1), 1, frames, records);
    EXPECT_TRUE(r.posted);
    EXPECT_FALSE(r.recorded);
    records.refuse = false;
    r = p.on_frame(moving_dots(2).view(), meta_of(2), 1, frames, records);
    EXPECT_TRUE(r.posted && r.recorded);
    const TrackingCounters& c = p.counters();
    EXPECT_EQ(c.frames, 3u);
    EXPECT_EQ(c.frames_posted, 2u);
    EXPECT_EQ(c.frames_not_posted, 1u);
    EXPECT_EQ(c.frames_recorded, 2u);
    EXPECT_EQ(c.frames_not_recorded, 1u);
    const nlohmann::json j = p.summary_json();
    EXPECT_EQ(j["frames_not_posted"], 1);
    EXPECT_EQ(j["frames_not_recorded"], 1);
}

TEST(PipelineTracking, RowsLongerThanOneSlotAreSplitAtLineBoundaries) {
    test::RecordingFrameSink frames;
    test::RecordingRecordSink whole(4096);
    test::RecordingRecordSink narrow(120);  // header (84 bytes) fits; about two rows per slot
    TrackingPipeline a(config()), b(config());
    ASSERT_EQ(a.begin(request(3), kSeeds, whole), "");
    ASSERT_EQ(b.begin(request(3), kSeeds, narrow), "");
    for (int f = 0; f < 3; ++f) {
        a.on_frame(moving_dots(f).view(), meta_of(f), 1, frames, whole);
        EXPECT_TRUE(b.on_frame(moving_dots(f).view(), meta_of(f), 1, frames, narrow).recorded);
    }
    EXPECT_EQ(whole.chunks.size(), 1u + 3u);
    EXPECT_GE(narrow.chunks.size(), 1u + 2u * 3u);
    for (const std::string& chunk : narrow.chunks) {
        EXPECT_LE(chunk.size(), 120u);
        EXPECT_EQ(chunk.back(), '\n');
    }
    EXPECT_EQ(narrow.all_text(), whole.all_text());

    // A slot smaller than one row cannot take the frame: not recorded, counted.
    test::RecordingRecordSink tiny(40);
    TrackingPipeline c(config());
    ASSERT_EQ(c.begin(request(3), kSeeds, whole), "");
    EXPECT_FALSE(c.on_frame(moving_dots(0).view(), meta_of(0), 1, frames, tiny).recorded);
    EXPECT_EQ(c.counters().frames_not_recorded, 1u);
}

TEST(PipelineTracking, BadStartsAndSeedsAreRefusedWithOneClearLine) {
    TrackingPipeline p(config(4));
    test::RecordingRecordSink records;
    const std::vector<tracker::Seed> duplicate = {{1, 10, 10}, {7, 20, 20}, {7, 30, 30}};
    EXPECT_EQ(p.begin(request(3), duplicate, records), "start-tracking: seed 2 (id 7): duplicate id");
    EXPECT_FALSE(p.running());
    const std::vector<tracker::Seed> outside = {{1, 10, 10}, {3, 170, 20}};
    EXPECT_EQ(p.begin(request(3), outside, records),
              "start-tracking: seed 1 (id 3): coordinate (170.000000, 20.000000) px is not finite or outside "
              "the 160x120 frame");
    EXPECT_EQ(p.begin(request(2), kSeeds, records), "start-tracking: 3 seeds exceed max_spots 2");
    EXPECT_EQ(p.begin(request(0), {}, records), "start-tracking: max_spots 0: must be at least 1");
    EXPECT_EQ(p.begin(request(5), {}, records), "start-tracking: max_spots 5 exceeds the tracker capacity 4");
    EXPECT_TRUE(records.chunks.empty());  // nothing started, no header written
    records.refuse = true;
    EXPECT_EQ(p.begin(request(3), kSeeds, records),
              "start-tracking: record file tracks.csv: the session refused the CSV header");
    EXPECT_FALSE(p.running());
    EXPECT_EQ(p.reseed(kSeeds), "set-spots: not tracking");
    records.refuse = false;
    EXPECT_EQ(p.begin(request(3), kSeeds, records), "");
    EXPECT_TRUE(p.running());
}

TEST(PipelineTracking, ReseedReplacesTheTrackedSetLive) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    ASSERT_EQ(p.begin(request(3), kSeeds, records), "");
    p.on_frame(moving_dots(0).view(), meta_of(0), 1, frames, records);
    EXPECT_EQ(p.reseed(std::vector<tracker::Seed>{{1, 10, 10}, {1, 20, 20}}),
              "set-spots: seed 1 (id 1): duplicate id");
    EXPECT_EQ(frames.frames.back().spots.size(), 3u);  // unchanged on error
    const std::vector<tracker::Seed> two = {{42, 40.5, 30.5}, {43, 70.0, 90.5}};
    ASSERT_EQ(p.reseed(two), "");
    const TrackingFrameResult r = p.on_frame(moving_dots(1).view(), meta_of(1), 1, frames, records);
    ASSERT_EQ(r.spots, 2u);
    EXPECT_EQ(frames.frames.back().spots[0].id, 42);
    EXPECT_EQ(frames.frames.back().spots[1].id, 43);
    EXPECT_EQ(frames.frames.back().spots[0].state, hid::SpotState::kTracked);
    // Empty: back to detection on the next frame.
    ASSERT_EQ(p.reseed({}), "");
    EXPECT_TRUE(p.on_frame(moving_dots(2).view(), meta_of(2), 1, frames, records).seeded);
    EXPECT_EQ(p.counters().detections, 1u);
}

TEST(PipelineTracking, UnreadableAndIdleFramesAreCountedAndNotStreamed) {
    TrackingPipeline p(config());
    test::RecordingFrameSink frames;
    test::RecordingRecordSink records;
    const TestImage ok = moving_dots(0);
    drivers::FrameMeta m = meta_of(0);
    m.dropped_before = 2;
    EXPECT_FALSE(p.on_frame(ok.view(), m, 1, frames, records).used);  // before begin()
    EXPECT_EQ(p.counters().frames_idle, 1u);
    ASSERT_EQ(p.begin(request(3), kSeeds, records), "");

    const TestImage yuyv = test::flat_frame(kWidth, kHeight, 10, drivers::PixelFormat::kYuyv);
    const TestImage mono16 = [&] {
        TestImage image = ok;
        image.format = drivers::PixelFormat::kMono16;
        return image;
    }();
    const TestImage big = test::dot_frame(kWidth + 1, kHeight, {});
    for (const TestImage* img : {&yuyv, &mono16, &big}) {
        const TrackingFrameResult r = p.on_frame(img->view(), m, 1, frames, records);
        EXPECT_FALSE(r.used);
        EXPECT_FALSE(r.posted);
    }
    EXPECT_TRUE(p.on_frame(ok.view(), m, 1, frames, records).used);
    EXPECT_EQ(p.counters().frames_unreadable, 3u);
    EXPECT_EQ(p.counters().frames, 4u);
    EXPECT_EQ(p.counters().camera_frames_dropped, 8u);
    EXPECT_EQ(frames.frames.size(), 1u);
}

}  // namespace
}  // namespace emask::firmware::daemon
