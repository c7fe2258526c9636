#include "view/head_renderer.hpp"

#include "view/gl.hpp"
#include "view/mesh_packing.hpp"

namespace emask::host::view {

namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position_mm;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_mvp;
uniform mat4 u_view;
out vec3 v_normal_view;
out vec2 v_uv;
void main() {
    gl_Position = u_mvp * vec4(a_position_mm, 1.0);
    v_normal_view = mat3(u_view) * a_normal;  // the view's rotation part
    v_uv = a_uv;
}
)";

// Light from the upper right towards the head, in view space, as the
// rasterizer's default View::light_dir; ambient 0.25.
constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 v_normal_view;
in vec2 v_uv;
uniform sampler2D u_texture;
out vec4 colour;
void main() {
    vec3 n = normalize(v_normal_view);
    vec3 l = normalize(vec3(0.3, 0.4, 1.0));
    float shade = min(1.0, 0.25 + max(0.0, dot(n, l)));
    colour = vec4(texture(u_texture, v_uv).rgb * shade, 1.0);
}
)";

std::optional<std::string> compile(GLenum kind, const char* source, GLuint& shader) {
    shader = glCreateShader(kind);
    glShaderSource(shader, 1, &source, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok) return std::nullopt;
    char log[1024] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    return std::string(kind == GL_VERTEX_SHADER ? "vertex" : "fragment") + " shader: " + log;
}

}  // namespace

HeadRenderer::~HeadRenderer() {
    // Only if init() ran (the context is still current: the window owns both).
    if (program_ == 0) return;
    glDeleteProgram(program_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteBuffers(1, &vbo_);
    glDeleteBuffers(1, &ibo_);
    glDeleteTextures(1, &texture_);
}

std::optional<std::string> HeadRenderer::init() {
    GLuint vs = 0;
    GLuint fs = 0;
    if (auto e = compile(GL_VERTEX_SHADER, kVertexShader, vs)) return e;
    if (auto e = compile(GL_FRAGMENT_SHADER, kFragmentShader, fs)) {
        glDeleteShader(vs);
        return e;
    }
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[1024] = {};
        glGetProgramInfoLog(program_, sizeof log, nullptr, log);
        return std::string("shader link: ") + log;
    }
    mvp_location_ = glGetUniformLocation(program_, "u_mvp");
    view_location_ = glGetUniformLocation(program_, "u_view");
    sampler_location_ = glGetUniformLocation(program_, "u_texture");

    glGenVertexArrays(1, &vao_);
    glGenBuffers(1, &vbo_);
    glGenBuffers(1, &ibo_);
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);  // recorded in the VAO
    const auto stride = static_cast<GLsizei>(kFloatsPerVertex * sizeof(float));
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(kNormalOffsetFloats * sizeof(float)));
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(kUvOffsetFloats * sizeof(float)));
    glBindVertexArray(0);

    glGenTextures(1, &texture_);
    set_texture(cv::Mat());
    return std::nullopt;
}

void HeadRenderer::set_texture(const cv::Mat& bgr) {
    cv::Mat image;
    if (!bgr.empty() && bgr.type() == CV_8UC3) {
        image = bgr.isContinuous() ? bgr : bgr.clone();
    } else {
        image = cv::Mat(1, 1, CV_8UC3, cv::Scalar(170, 170, 170));
    }
    glBindTexture(GL_TEXTURE_2D, texture_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    // Row 0 of the image is v = 0 (UvMapping: v grows with the range row,
    // top down), which is GL's first row (t = 0): no flip.
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, image.cols, image.rows, 0, GL_BGR, GL_UNSIGNED_BYTE, image.data);
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glBindTexture(GL_TEXTURE_2D, 0);
}

void HeadRenderer::update(const model::Mesh& mesh) {
    const std::size_t n = pack_vertices(mesh, vertices_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    const auto bytes = static_cast<GLsizeiptr>(vertices_.size() * sizeof(float));
    if (n != vertex_count_) {
        glBufferData(GL_ARRAY_BUFFER, bytes, vertices_.data(), GL_DYNAMIC_DRAW);
    } else if (bytes > 0) {
        glBufferSubData(GL_ARRAY_BUFFER, 0, bytes, vertices_.data());
    }
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    if (n != vertex_count_ || mesh.triangles.size() != source_triangles_) {
        triangle_count_ = pack_triangles(mesh, indices_);
        source_triangles_ = mesh.triangles.size();
        glBindVertexArray(vao_);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                     static_cast<GLsizeiptr>(indices_.size() * sizeof(std::uint32_t)), indices_.data(),
                     GL_STATIC_DRAW);
        glBindVertexArray(0);
    }
    vertex_count_ = n;
}

void HeadRenderer::draw(const Mat4& view, const Mat4& projection) const {
    if (triangle_count_ == 0) return;
    const Mat4 mvp = multiply(projection, view);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    glDisable(GL_BLEND);
    glUseProgram(program_);
    glUniformMatrix4fv(mvp_location_, 1, GL_FALSE, mvp.data());
    glUniformMatrix4fv(view_location_, 1, GL_FALSE, view.data());
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glUniform1i(sampler_location_, 0);
    glBindVertexArray(vao_);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(triangle_count_ * 3), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
    glUseProgram(0);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DEPTH_TEST);
}

}  // namespace emask::host::view
