// The warp stage against the offline warp (the path `emask warp` takes: the
// same neutral pose, kernels, SpotDriver and Warper), its neutral frame
// numbering, and the snapshot hand-over.
#include <gtest/gtest.h>

#include <cmath>

#include "live/warp_stage.hpp"
#include "live_fixture.hpp"
#include "mesh/build.hpp"
#include "warp/kernels.hpp"
#include "warp/spot_driver.hpp"
#include "warp/warper.hpp"

namespace emask::host::live {
namespace {

render::TrackSample spot(std::uint32_t id, double x, double y,
                         render::TrackState s = render::TrackState::kTracked) {
    render::TrackSample t;
    t.id = id;
    t.x_px = x;
    t.y_px = y;
    t.state = s;
    return t;
}

WarpFrame frame_of(std::uint32_t seq, const std::vector<render::TrackSample>& spots, int elapsed = 1) {
    WarpFrame f;
    f.frame_seq = seq;
    f.mid_exposure_us = 1000 * seq;
    f.camera_width_px = 640;
    f.camera_height_px = 480;
    f.frames_elapsed = elapsed;
    f.spots = spots;
    return f;
}

double max_abs_difference(const model::Mesh& a, const model::Mesh& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.position_mm.size(); ++i)
        d = std::max(d, cv::norm(a.position_mm[i] - b.position_mm[i]));
    return d;
}

TEST(WarpStage, MovesTheMeshAsTheOfflineWarpDoes) {
    const model::HeadModel head = warp::test::synthetic_model();
    WarpStage stage(head, test::one_kernel_map(), "test-map.toml");
    const std::vector<render::TrackSample> neutral{spot(1, 100, 100)};
    const std::vector<render::TrackSample> moved{spot(1, 105, 97)};
    EXPECT_EQ(stage.step(frame_of(7, neutral)), WarpStepResult::kWarped);
    ASSERT_TRUE(stage.has_neutral());
    EXPECT_EQ(stage.neutral_frame(), 0);
    EXPECT_EQ(stage.step(frame_of(8, moved)), WarpStepResult::kWarped);
    EXPECT_EQ(stage.last_frame(), 1);

    // The oracle: the offline path with offsets computed by hand: gain
    // (1, −1) mm/px × (dx, dy) = (5, −3) px → (5, 3) mm.
    warp::Tracks tracks;
    tracks.frames.push_back({0, neutral});
    tracks.ids = {1};
    const auto map = test::one_kernel_map();
    const double r_ref = warp::median_radius_mm(head.range);
    auto pose = warp::neutral_pose(tracks, std::nullopt, "t");
    ASSERT_TRUE(pose);
    auto kernels = warp::resolve_kernels(map, *pose, r_ref, "m");
    ASSERT_TRUE(kernels);
    warp::Warper oracle(head, *kernels, r_ref);
    const std::vector<cv::Vec2f> offsets{cv::Vec2f(5, 3)};
    oracle.apply(offsets);
    EXPECT_LT(max_abs_difference(stage.mesh(), oracle.mesh()), 1e-4);

    // It did move, near the kernel only: Y more than radius away is unchanged.
    const model::Mesh neutral_mesh = model::build_mesh(head, model::MeshOptions{});
    EXPECT_GT(max_abs_difference(stage.mesh(), neutral_mesh), 0.1);
    for (int row = 0; row < head.range.rows; ++row) {
        if (std::abs(head.range.y_mm(row) - 50.0) < 25.0) continue;
        for (int c = 0; c <= head.range.columns; ++c) {
            const int v = neutral_mesh.layout.grid_vertex(row, c);
            ASSERT_LT(cv::norm(stage.mesh().position_mm[v] - neutral_mesh.position_mm[v]), 1e-5)
                << "row " << row << " column " << c;
        }
    }
}

TEST(WarpStage, CountsTheNeutralFrameFromTheFirstFrameWithSpots) {
    const model::HeadModel head = warp::test::synthetic_model();
    WarpStage stage(head, test::one_kernel_map("neutral_frame = 2\n"), "test-map.toml");
    const std::vector<render::TrackSample> none;
    const std::vector<render::TrackSample> at{spot(1, 100, 100)};
    const std::vector<render::TrackSample> there{spot(1, 110, 100)};
    EXPECT_EQ(stage.step(frame_of(50, none)), WarpStepResult::kBeforeNeutral);
    EXPECT_FALSE(stage.started());
    EXPECT_EQ(stage.step(frame_of(51, at)), WarpStepResult::kBeforeNeutral);  // stream frame 0
    EXPECT_TRUE(stage.started());
    EXPECT_EQ(stage.step(frame_of(52, at)), WarpStepResult::kBeforeNeutral);  // 1
    EXPECT_FALSE(stage.has_neutral());
    // Frame 2 (seq 53) is lost on the link: seq 54 is the first after it.
    EXPECT_EQ(stage.step(frame_of(54, there, 2)), WarpStepResult::kWarped);
    EXPECT_EQ(stage.neutral_frame(), 3);
    ASSERT_EQ(stage.neutral().ids.size(), 1U);
    EXPECT_DOUBLE_EQ(stage.neutral().position_px[0].x, 110.0);
    // At its own neutral the head is unwarped.
    const model::Mesh neutral_mesh = model::build_mesh(head, model::MeshOptions{});
    EXPECT_LT(max_abs_difference(stage.mesh(), neutral_mesh), 1e-4);
}

TEST(WarpStage, NeutralPoseSkipsLostSpotsAndWaitsForAMeasuredOne) {
    const model::HeadModel head = warp::test::synthetic_model();
    WarpStage stage(head, test::one_kernel_map(), "test-map.toml");
    const std::vector<render::TrackSample> lost{spot(1, 100, 100, render::TrackState::kLost)};
    const std::vector<render::TrackSample> seen{spot(1, 120, 90)};
    EXPECT_EQ(stage.step(frame_of(0, lost)), WarpStepResult::kBeforeNeutral);
    EXPECT_EQ(stage.step(frame_of(1, seen)), WarpStepResult::kWarped);
    EXPECT_EQ(stage.neutral_frame(), 1);
    EXPECT_DOUBLE_EQ(stage.neutral().position_px[0].x, 120.0);
}

TEST(WarpStage, AMapThatCannotResolveFailsNamingTheMap) {
    const model::HeadModel head = warp::test::synthetic_model();
    // [layout] with a [[spot]] lacking a centre that is not in the neutral frame.
    auto map = warp::parse_map(
        "fps = 30\n[[spot]]\nid = 9\nradius_mm = 10.0\n[layout]\nfit = \"similarity\"\n"
        "[[layout.landmark]]\nname = \"a\"\nimage_px = [100.0, 100.0]\nmodel = [0.0, 50.0]\n"
        "[[layout.landmark]]\nname = \"b\"\nimage_px = [200.0, 100.0]\nmodel = [30.0, 50.0]\n",
        "layout-map.toml");
    ASSERT_TRUE(map) << map.error().message();
    WarpStage stage(head, *map, "layout-map.toml");
    const std::vector<render::TrackSample> spots{spot(1, 150, 100)};
    EXPECT_EQ(stage.step(frame_of(0, spots)), WarpStepResult::kFailed);
    EXPECT_NE(stage.error().find("layout-map.toml"), std::string::npos) << stage.error();
    EXPECT_EQ(stage.step(frame_of(1, spots)), WarpStepResult::kFailed);
    EXPECT_EQ(stage.version(), 2U);  // it still publishes the unwarped head
}

TEST(WarpStage, SnapshotsCarryTheFrameAndGrowByOneVersion) {
    const model::HeadModel head = warp::test::synthetic_model();
    WarpStage stage(head, test::one_kernel_map(), "test-map.toml");
    FeedSnapshot out;
    EXPECT_FALSE(stage.latest(out));
    const std::vector<render::TrackSample> spots{spot(1, 100, 100),
                                                 spot(4, 30, 40, render::TrackState::kLost)};
    stage.step(frame_of(3, spots));
    ASSERT_TRUE(stage.latest(out));
    EXPECT_EQ(out.version, 1U);
    EXPECT_FALSE(stage.latest(out));  // nothing new
    stage.step(frame_of(4, spots));
    stage.step(frame_of(5, spots));
    ASSERT_TRUE(stage.latest(out));  // latest wins: 3, not 2
    EXPECT_EQ(out.version, 3U);
    EXPECT_EQ(out.frame_seq, 5U);
    EXPECT_EQ(out.mid_exposure_us, 5000);
    EXPECT_GT(out.warped_us, 0);
    EXPECT_EQ(out.camera_width_px, 640);
    ASSERT_EQ(out.spots.size(), 2U);
    EXPECT_EQ(out.spots[1].id, 4U);
    EXPECT_EQ(out.spots[1].state, 1);
    EXPECT_FLOAT_EQ(out.spots[1].x_px, 30.0F);
    EXPECT_EQ(out.mesh.position_mm.size(), stage.mesh().position_mm.size());
    EXPECT_EQ(out.mesh.triangles.size(), stage.mesh().triangles.size());
    EXPECT_GT(out.mesh.triangles.size(), 0U);
}

TEST(WarpStage, DeviceStatesMapToTrackStates) {
    EXPECT_EQ(track_state_of(0), render::TrackState::kTracked);
    EXPECT_EQ(track_state_of(1), render::TrackState::kLost);
    EXPECT_EQ(track_state_of(2), render::TrackState::kReacquired);
    EXPECT_EQ(track_state_of(3), render::TrackState::kLost);  // predicted: not a measurement
}

}  // namespace
}  // namespace emask::host::live
