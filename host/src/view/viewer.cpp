#include "view/viewer.hpp"

#include <chrono>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "view/gl.hpp"  // before the ImGui backends: GL and GLFW headers once

#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "emask/drivers/clock.hpp"
#include "view/framebuffer_image.hpp"
#include "view/head_renderer.hpp"
#include "view/orbit_camera.hpp"
#include "view/panels.hpp"
#include "view/window_layout.hpp"

namespace emask::host::view {

namespace {

// GLFW reports errors through a callback; the last one names why init or
// window creation failed.
std::string& last_glfw_error() {
    static std::string error;
    return error;
}

void on_glfw_error(int code, const char* description) {
    last_glfw_error() =
        std::string(description ? description : "unknown") + " (GLFW error " + std::to_string(code) + ")";
}

// Owns GLFW, the window and ImGui; tears them down in reverse order whatever
// way run_viewer leaves.
class WindowSession {
public:
    WindowSession() = default;
    WindowSession(const WindowSession&) = delete;
    WindowSession& operator=(const WindowSession&) = delete;
    ~WindowSession() {
        if (imgui_gl_) ImGui_ImplOpenGL3_Shutdown();
        if (imgui_glfw_) ImGui_ImplGlfw_Shutdown();
        if (imgui_) ImGui::DestroyContext();
        if (window_) glfwDestroyWindow(window_);
        if (glfw_) glfwTerminate();
    }

    // One line on failure.
    std::optional<std::string> open(const ViewerOptions& o) {
        glfwSetErrorCallback(on_glfw_error);
        if (!glfwInit()) return "cannot initialise GLFW: " + last_glfw_error();
        glfw_ = true;
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
        glfwWindowHint(GLFW_DEPTH_BITS, 24);
        // A screenshot must be exactly the size asked for.
        glfwWindowHint(GLFW_RESIZABLE, o.screenshot_path.empty() ? GLFW_TRUE : GLFW_FALSE);
        window_ = glfwCreateWindow(o.width_px, o.height_px, o.title.c_str(), nullptr, nullptr);
        if (!window_) return "cannot create an OpenGL 3.3 core window: " + last_glfw_error();
        glfwMakeContextCurrent(window_);
        // Interactive: follow the display's refresh. Screenshot: as fast as
        // the frames come (Xvfb has no vsync anyway).
        glfwSwapInterval(o.screenshot_path.empty() ? 1 : 0);

        IMGUI_CHECKVERSION();
        ImGui::CreateContext();
        imgui_ = true;
        ImGuiIO& io = ImGui::GetIO();
        io.IniFilename = nullptr;  // no imgui.ini in the user's working directory
        ImGui::StyleColorsDark();
        if (!ImGui_ImplGlfw_InitForOpenGL(window_, true))
            return std::string("cannot start ImGui's GLFW backend");
        imgui_glfw_ = true;
        if (!ImGui_ImplOpenGL3_Init("#version 330 core"))
            return std::string("cannot start ImGui's OpenGL 3 backend");
        imgui_gl_ = true;
        return std::nullopt;
    }

    GLFWwindow* window() const noexcept { return window_; }

private:
    bool glfw_ = false;
    GLFWwindow* window_ = nullptr;
    bool imgui_ = false;
    bool imgui_glfw_ = false;
    bool imgui_gl_ = false;
};

cv::Mat read_back_buffer(int width_px, int height_px) {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) *
                                  3);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_px, height_px, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
    return framebuffer_to_bgr(rgb, width_px, height_px);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Mouse on the head: left drag orbits, the wheel zooms (unless ImGui has it).
void handle_orbit(const Rect& head, OrbitCamera& camera) {
    const ImGuiIO& io = ImGui::GetIO();
    if (io.WantCaptureMouse) return;
    const ImVec2 m = io.MousePos;
    const bool inside = m.x >= head.x_px && m.x < head.x_px + head.width_px && m.y >= head.y_px &&
                        m.y < head.y_px + head.height_px;
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0F) && inside)
        camera.drag(io.MouseDelta.x, io.MouseDelta.y);
    if (inside && io.MouseWheel != 0) camera.zoom(io.MouseWheel);
}

}  // namespace

bool display_available() noexcept {
    const char* display = std::getenv("DISPLAY");
    return display != nullptr && display[0] != '\0';
}

struct Viewer::Impl {
    ViewerOptions options;
    WindowSession session;  // destroyed last: the renderer's GL objects need its context
    HeadRenderer head;
    bool open = false;
};

Viewer::Viewer() : impl_(std::make_unique<Impl>()) {}
Viewer::~Viewer() = default;

std::optional<std::string> Viewer::open(const ViewerOptions& options) {
    if (impl_->open) return std::string("the viewer is already open");
    if (!display_available()) return std::string("no display: set DISPLAY or run under xvfb-run");
    impl_->options = options;
    if (auto e = impl_->session.open(options)) return e;
    if (auto e = impl_->head.init()) return "cannot build the head shader: " + *e;
    impl_->open = true;
    return std::nullopt;
}

ViewerResult run_viewer(live::LiveFeed& feed, const ViewerOptions& options) {
    Viewer viewer;
    if (auto e = viewer.open(options)) {
        feed.stop();
        ViewerResult r;
        r.exit_code = 1;
        r.message = *e;
        return r;
    }
    return viewer.run(feed);
}

ViewerResult Viewer::run(live::LiveFeed& feed) {
    ViewerResult result;
    const ViewerOptions& options = impl_->options;
    const bool screenshot = !options.screenshot_path.empty();
    auto finish = [&](int code, std::string message) {
        feed.stop();
        result.exit_code = code;
        result.message = std::move(message);
        return result;
    };
    if (!impl_->open) return finish(1, "the viewer window is not open");
    HeadRenderer& head = impl_->head;
    head.set_texture(feed.texture());
    GLFWwindow* window = impl_->session.window();

    live::FeedSnapshot snapshot;
    bool have_snapshot = false;
    OrbitCamera camera;
    OrbitCamera home;
    PanelState panels;
    const int after_frames = options.after_frames < 1 ? 1 : options.after_frames;
    auto last_fresh = std::chrono::steady_clock::now();

    while (!glfwWindowShouldClose(window) && !(options.should_close && options.should_close())) {
        // Interactive and idle: sleep on events a little rather than spin
        // (a new snapshot is picked up within 5 ms).
        if (screenshot) {
            glfwPollEvents();
        } else {
            glfwWaitEventsTimeout(0.005);
        }
        const bool fresh = feed.latest(snapshot);
        if (fresh) {
            if (!have_snapshot) {
                home = OrbitCamera::fit(snapshot.mesh);
                camera = home;
                panels.recording = snapshot.stats.recording;
            }
            have_snapshot = true;
            head.update(snapshot.mesh);
            last_fresh = std::chrono::steady_clock::now();
        }
        const bool ended = !feed.running() && !fresh;

        int win_w = 0;
        int win_h = 0;
        glfwGetWindowSize(window, &win_w, &win_h);
        int fb_w = 0;
        int fb_h = 0;
        glfwGetFramebufferSize(window, &fb_w, &fb_h);
        if (fb_w <= 0 || fb_h <= 0 || win_w <= 0 || win_h <= 0) continue;  // minimised
        const WindowLayout layout = layout_window(win_w, win_h);

        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        handle_orbit(layout.head, camera);
        draw_camera_panel(snapshot, layout.camera_panel, panels);
        draw_status_panel(snapshot, have_snapshot, feed, layout.status_panel, panels);
        if (panels.reset_view) camera = home;
        ImGui::Render();

        glViewport(0, 0, fb_w, fb_h);
        glClearColor(40.0F / 255, 40.0F / 255, 40.0F / 255, 1.0F);  // the rasterizer's background
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        const float sx = static_cast<float>(fb_w) / static_cast<float>(win_w);
        const float sy = static_cast<float>(fb_h) / static_cast<float>(win_h);
        const Rect& h = layout.head;
        const int vp_w = static_cast<int>(h.width_px * sx);
        const int vp_h = static_cast<int>(h.height_px * sy);
        if (have_snapshot && vp_w > 0 && vp_h > 0) {
            // GL's viewport origin is bottom-left.
            glViewport(static_cast<int>(h.x_px * sx), fb_h - static_cast<int>((h.y_px + h.height_px) * sy),
                       vp_w, vp_h);
            head.draw(camera.view_matrix(),
                      camera.projection_matrix(static_cast<double>(vp_w) / static_cast<double>(vp_h)));
            glViewport(0, 0, fb_w, fb_h);
        }
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

        if (fresh) {
            ++result.frames_presented;
            result.last_frame_seq = snapshot.frame_seq;
        }
        const bool shot_due =
            screenshot && ((fresh && result.frames_presented >= static_cast<std::uint64_t>(after_frames)) ||
                           ended || seconds_since(last_fresh) > options.stall_timeout_s);
        cv::Mat shot;
        if (shot_due) shot = read_back_buffer(fb_w, fb_h);
        glfwSwapBuffers(window);
        if (fresh) feed.presented(snapshot.frame_seq, static_cast<std::int64_t>(drivers::monotonic_now_us()));

        if (shot_due) {
            if (auto e = write_png(options.screenshot_path, shot)) return finish(1, *e);
            result.screenshot_written = true;
            const std::string got =
                std::to_string(result.frames_presented) + " of " + std::to_string(after_frames);
            if (result.frames_presented >= static_cast<std::uint64_t>(after_frames)) return finish(0, "");
            if (ended) {
                const std::string why = feed.error();
                if (!why.empty()) return finish(1, "the feed failed after " + got + " frames: " + why);
                return finish(0, "the feed ended after " + got + " frames; the screenshot shows the last");
            }
            return finish(1, "only " + got + " frames came within " +
                                 std::to_string(static_cast<int>(options.stall_timeout_s)) + " s");
        }
    }
    const std::string why = feed.running() ? "" : feed.error();
    return finish(why.empty() ? 0 : 1, why.empty() ? "" : "the feed failed: " + why);
}

}  // namespace emask::host::view
