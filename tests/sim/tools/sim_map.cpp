#include "sim_map.hpp"

#include "face_landmarks.hpp"
#include "subject.hpp"

namespace emask::sim::tools {

using drivers::Status;
using drivers::StatusCode;

drivers::Expected<host::warp::WarpMap> sim_map(const SimMapOptions& options) {
    auto subject = render::subject_for(options.data_dir, options.performance);
    if (!subject) return subject.status();
    const LandmarkSearch search = find_face_landmarks(*subject);
    host::warp::WarpMap map;
    map.fps = options.fps;
    host::warp::LayoutSpec layout;
    layout.fit = options.fit;
    for (const Landmark& l : search.found) {
        const render::Vec3& p = subject->neutral_mm[l.vertex];
        const ImagePoint image = project(options.camera, p);
        if (!image.in_front) continue;
        const CylinderPoint model = to_cylinder(p);
        host::warp::Landmark lm;
        lm.name = l.name;
        lm.image_px = cv::Point2d(image.x_px, image.y_px);
        lm.theta_deg = model.theta_deg;
        lm.y_mm = model.y_mm;
        layout.landmarks.push_back(lm);
    }
    const std::size_t needed = options.fit == host::warp::LayoutFit::kAffine ? 3 : 2;
    if (layout.landmarks.size() < needed)
        return Status(StatusCode::kInvalidArgument, "only " + std::to_string(layout.landmarks.size()) +
                                                        " landmarks found on this subject; the fit needs " +
                                                        std::to_string(needed));
    map.layout = std::move(layout);
    return map;
}

}  // namespace emask::sim::tools
