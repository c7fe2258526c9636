// Subject file reader (format: docs/sim/render.md) and the procedural head.
#include "subject.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>

namespace emask::sim::render {

using drivers::Expected;
using drivers::Status;
using drivers::StatusCode;

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
    // Bitwise CRC-32 (zlib polynomial); the file is read once per run.
    std::uint32_t crc = 0xFFFFFFFFU;
    for (std::size_t i = 0; i < size; ++i) {
        crc ^= data[i];
        for (int bit = 0; bit < 8; ++bit) {
            crc = (crc >> 1U) ^ (0xEDB88320U & (0U - (crc & 1U)));
        }
    }
    return ~crc;
}

namespace {

// Bounds-checked little-endian reader; the first failure sticks.
class Reader {
public:
    Reader(const std::vector<std::uint8_t>& bytes, std::size_t end) : bytes_(bytes), end_(end) {}
    bool ok() const { return ok_; }
    std::size_t offset() const { return offset_; }
    const std::string& failed_field() const { return field_; }

    bool need(std::size_t n, const char* field) {
        if (!ok_) {
            return false;
        }
        if (n > end_ - offset_) {
            ok_ = false;
            field_ = field;
        }
        return ok_;
    }
    template <typename T>
    T get(const char* field) {
        T value{};
        if (need(sizeof(T), field)) {
            std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
            offset_ += sizeof(T);
        }
        return value;
    }
    void bytes(void* out, std::size_t n, const char* field) {
        if (need(n, field)) {
            std::memcpy(out, bytes_.data() + offset_, n);
            offset_ += n;
        }
    }
    void skip(std::size_t n, const char* field) {
        if (need(n, field)) {
            offset_ += n;
        }
    }

private:
    const std::vector<std::uint8_t>& bytes_;
    std::size_t end_;
    std::size_t offset_ = 0;
    bool ok_ = true;
    std::string field_;
};

Status broken(const std::string& name, const std::string& what) {
    return {StatusCode::kProtocol, "subject file " + name + ": " + what};
}

// Sanity limits that keep a corrupt header from asking for gigabytes.
constexpr std::uint32_t kMaxVertices = 65535;
constexpr std::uint32_t kMaxTriangles = 1U << 20U;
constexpr std::uint32_t kMaxShapes = 64;
constexpr std::uint32_t kMaxDots = 1024;
constexpr std::uint32_t kMaxTextureSide = 4096;

Expected<std::string> read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Status{StatusCode::kNotFound, "subject data: cannot open " + path};
    }
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) {
        return Status{StatusCode::kIo, "subject data: cannot read " + path};
    }
    return text;
}

}  // namespace

Expected<Subject> parse_subject(const std::vector<std::uint8_t>& bytes, const std::string& name) {
    if (bytes.size() < 4 + 64) {
        return broken(name, "truncated: " + std::to_string(bytes.size()) + " bytes");
    }
    const std::size_t body = bytes.size() - 4;
    std::uint32_t stored_crc = 0;
    std::memcpy(&stored_crc, bytes.data() + body, 4);
    Reader r(bytes, body);
    char magic[4] = {};
    r.bytes(magic, 4, "magic");
    if (std::memcmp(magic, "EMSB", 4) != 0) {
        return broken(name, "bad magic at offset 0 (want \"EMSB\")");
    }
    const auto version = r.get<std::uint32_t>("version");
    if (version != 1) {
        return broken(name, "unsupported version " + std::to_string(version) + " at offset 4 (want 1)");
    }
    const std::uint32_t computed_crc = crc32(bytes.data(), body);
    if (computed_crc != stored_crc) {
        return broken(name, "CRC-32 mismatch at offset " + std::to_string(body) + " (file corrupt)");
    }
    const auto vertex_count = r.get<std::uint32_t>("vertex_count");
    const auto triangle_count = r.get<std::uint32_t>("triangle_count");
    const auto shape_count = r.get<std::uint32_t>("shape_count");
    const auto dot_count = r.get<std::uint32_t>("dot_count");
    const auto tex_w = r.get<std::uint32_t>("texture_width");
    const auto tex_h = r.get<std::uint32_t>("texture_height");
    Subject s;
    s.dot_radius_mm = r.get<float>("dot_radius_mm");
    s.col_at_angle0 = r.get<float>("col_at_angle0");
    s.cols_per_rad = r.get<float>("cols_per_rad");
    s.row_at_y0 = r.get<float>("row_at_y0");
    s.rows_per_mm = r.get<float>("rows_per_mm");
    r.skip(12, "reserved");
    if (vertex_count == 0 || vertex_count > kMaxVertices) {
        return broken(name, "vertex_count " + std::to_string(vertex_count) + " out of range 1.." +
                                std::to_string(kMaxVertices));
    }
    if (triangle_count == 0 || triangle_count > kMaxTriangles || shape_count > kMaxShapes ||
        dot_count > kMaxDots || tex_w == 0 || tex_h == 0 || tex_w > kMaxTextureSide ||
        tex_h > kMaxTextureSide) {
        return broken(name, "header counts out of range (triangles " + std::to_string(triangle_count) +
                                ", shapes " + std::to_string(shape_count) + ", dots " +
                                std::to_string(dot_count) + ", texture " + std::to_string(tex_w) + "x" +
                                std::to_string(tex_h) + ")");
    }
    if (!(s.dot_radius_mm > 0.0F && s.dot_radius_mm < 50.0F) || !std::isfinite(s.cols_per_rad) ||
        !std::isfinite(s.rows_per_mm) || !std::isfinite(s.col_at_angle0) || !std::isfinite(s.row_at_y0)) {
        return broken(name, "bad dot radius or texture mapping in the header (offset 32..52)");
    }
    s.neutral_mm.resize(vertex_count);
    for (auto& p : s.neutral_mm) {
        p.x = r.get<float>("positions");
        p.y = r.get<float>("positions");
        p.z = r.get<float>("positions");
        if (r.ok() && !(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
            return broken(name, "non-finite vertex position at offset " + std::to_string(r.offset() - 12));
        }
    }
    s.triangles.resize(triangle_count);
    for (auto& t : s.triangles) {
        for (auto& index : t) {
            index = r.get<std::uint16_t>("triangles");
            if (r.ok() && index >= vertex_count) {
                return broken(name, "triangle vertex " + std::to_string(index) + " out of range at offset " +
                                        std::to_string(r.offset() - 2));
            }
        }
    }
    s.shapes.resize(shape_count);
    for (auto& shape : s.shapes) {
        char channel[24] = {};
        r.bytes(channel, sizeof channel, "shape name");
        if (r.ok() && (channel[23] != '\0' || channel[0] == '\0')) {
            return broken(name, "shape name not NUL-terminated at offset " + std::to_string(r.offset() - 24));
        }
        shape.channel = channel;
        const auto quantum_mm = r.get<float>("shape quantum");
        const auto entries = r.get<std::uint32_t>("shape entry count");
        if (!r.ok()) {
            break;
        }
        if (!(quantum_mm > 0.0F && quantum_mm < 10.0F) || entries > vertex_count) {
            return broken(name, "shape " + shape.channel + ": bad quantum or entry count before offset " +
                                    std::to_string(r.offset()));
        }
        shape.vertex.resize(entries);
        shape.delta_mm.resize(entries);
        for (std::uint32_t e = 0; e < entries && r.ok(); ++e) {
            const auto v = r.get<std::uint16_t>("shape vertex");
            const auto dx = r.get<std::int16_t>("shape delta");
            const auto dy = r.get<std::int16_t>("shape delta");
            const auto dz = r.get<std::int16_t>("shape delta");
            if (r.ok() && v >= vertex_count) {
                return broken(name, "shape " + shape.channel + ": vertex " + std::to_string(v) +
                                        " out of range at offset " + std::to_string(r.offset() - 8));
            }
            shape.vertex[e] = v;
            shape.delta_mm[e] = {static_cast<float>(dx) * quantum_mm, static_cast<float>(dy) * quantum_mm,
                                 static_cast<float>(dz) * quantum_mm};
        }
    }
    s.dots.resize(dot_count);
    for (auto& dot : s.dots) {
        dot.vertex = r.get<std::uint16_t>("dot vertex");
        dot.flags = r.get<std::uint8_t>("dot flags");
        r.skip(1, "dot reserved");
        if (r.ok() && dot.vertex >= vertex_count) {
            return broken(name, "dot vertex " + std::to_string(dot.vertex) + " out of range at offset " +
                                    std::to_string(r.offset() - 4));
        }
    }
    s.texture_width = tex_w;
    s.texture_height = tex_h;
    s.texture_rgb.resize(std::size_t{tex_w} * tex_h * 3);
    r.bytes(s.texture_rgb.data(), s.texture_rgb.size(), "texture");
    if (!r.ok()) {
        return broken(name, "truncated in " + r.failed_field() + " at offset " + std::to_string(r.offset()));
    }
    if (r.offset() != body) {
        return broken(name, std::to_string(body - r.offset()) +
                                " unexpected bytes after the texture at offset " +
                                std::to_string(r.offset()));
    }
    return s;
}

Status parse_performance(const std::string& text, const std::string& name, Subject& subject) {
    std::istringstream in(text);
    std::string line;
    if (!std::getline(in, line)) {
        return {StatusCode::kProtocol, "performance " + name + ": empty file"};
    }
    Performance perf;
    std::vector<std::string> columns;
    {
        std::stringstream header(line);
        std::string cell;
        while (std::getline(header, cell, ',')) {
            columns.push_back(cell);
        }
    }
    if (columns.size() < 2 || columns[0] != "time_s") {
        return {StatusCode::kProtocol, "performance " + name + ": line 1: header must start with time_s"};
    }
    for (std::size_t c = 1; c < columns.size(); ++c) {
        bool known = false;
        for (const auto& shape : subject.shapes) {
            known = known || shape.channel == columns[c];
        }
        if (!known) {
            return {StatusCode::kProtocol, "performance " + name + ": line 1: channel " + columns[c] +
                                               " has no shape in the subject"};
        }
        perf.channels.push_back(columns[c]);
    }
    std::size_t line_no = 1;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.empty()) {
            continue;
        }
        std::stringstream row(line);
        std::string cell;
        std::size_t c = 0;
        while (std::getline(row, cell, ',')) {
            char* end = nullptr;
            const float value = std::strtof(cell.c_str(), &end);
            if (end == cell.c_str() || *end != '\0' || !std::isfinite(value)) {
                return {StatusCode::kProtocol, "performance " + name + ": line " + std::to_string(line_no) +
                                                   ": bad number in column " + std::to_string(c + 1)};
            }
            if (c == 0) {
                if (!perf.times_s.empty() && !(value > perf.times_s.back())) {
                    return {StatusCode::kProtocol, "performance " + name + ": line " +
                                                       std::to_string(line_no) + ": time_s not increasing"};
                }
                perf.times_s.push_back(value);
            } else if (c < columns.size()) {
                perf.weights.push_back(value);
            }
            ++c;
        }
        if (c != columns.size()) {
            return {StatusCode::kProtocol, "performance " + name + ": line " + std::to_string(line_no) +
                                               ": " + std::to_string(c) + " columns, want " +
                                               std::to_string(columns.size())};
        }
    }
    if (perf.sample_count() < 2) {
        return {StatusCode::kProtocol, "performance " + name + ": fewer than 2 samples"};
    }
    perf.name = name;
    subject.performance = std::move(perf);
    return Status::ok();
}

Expected<Subject> load_subject(const std::string& data_dir, const std::string& performance) {
    const std::string path = data_dir + "/" + kSubjectFile;
    auto text = read_file(path);
    if (!text) {
        return text.status();
    }
    const std::vector<std::uint8_t> bytes(text->begin(), text->end());
    auto subject = parse_subject(bytes, path);
    if (!subject) {
        return subject.status();
    }
    const std::string perf_path =
        data_dir + "/" + (performance.empty() ? kDefaultPerformance : performance) + ".csv";
    auto csv = read_file(perf_path);
    if (!csv) {
        return csv.status();
    }
    if (auto st = parse_performance(*csv, perf_path, *subject); !st) {
        return st;
    }
    return subject;
}

Subject make_procedural_subject() {
    // Ellipsoid head (semi-axes 75 × 110 × 95 mm), a Gaussian nose bump of
    // 25 mm at the front, on a latitude/longitude grid.
    constexpr int kRings = 48;     // from top to bottom
    constexpr int kSegments = 64;  // around the axis
    constexpr float kA = 75.0F;
    constexpr float kB = 110.0F;
    constexpr float kC = 95.0F;
    const float pi = std::numbers::pi_v<float>;
    Subject s;
    auto surface = [&](float polar, float azimuth) {
        const float sp = std::sin(polar);
        Vec3 p{kA * sp * std::sin(azimuth), kB * std::cos(polar), kC * sp * std::cos(azimuth)};
        // Nose: a bump along the outward direction, centred 5 mm above the origin on the front.
        const float dy = (p.y + 5.0F) / 22.0F;
        const float daz = azimuth / 0.16F;
        const float bump = 25.0F * std::exp(-0.5F * (dy * dy + daz * daz));
        p.z += bump * std::cos(azimuth);
        return p;
    };
    s.neutral_mm.push_back({0, kB, 0});  // top pole
    for (int i = 1; i < kRings; ++i) {
        for (int j = 0; j < kSegments; ++j) {
            const float azimuth = -pi + 2.0F * pi * static_cast<float>(j) / kSegments;
            s.neutral_mm.push_back(surface(pi * static_cast<float>(i) / kRings, azimuth));
        }
    }
    s.neutral_mm.push_back({0, -kB, 0});  // bottom pole
    const auto vid = [](int ring, int seg) {
        return static_cast<std::uint16_t>(1 + (ring - 1) * kSegments + ((seg + kSegments) % kSegments));
    };
    const auto bottom = static_cast<std::uint16_t>(s.neutral_mm.size() - 1);
    for (int j = 0; j < kSegments; ++j) {
        // Counter-clockwise seen from outside (outward normal by the right-hand rule).
        s.triangles.push_back({0, vid(1, j), vid(1, j + 1)});
        for (int i = 1; i < kRings - 1; ++i) {
            s.triangles.push_back({vid(i, j), vid(i + 1, j), vid(i, j + 1)});
            s.triangles.push_back({vid(i, j + 1), vid(i + 1, j), vid(i + 1, j + 1)});
        }
        s.triangles.push_back({vid(kRings - 1, j), bottom, vid(kRings - 1, j + 1)});
    }
    // Dots: a 5 × 5 grid over the front plus two on each "eyelid" and a chin dot.
    auto nearest_front = [&](float x, float y) {
        std::uint32_t best = 0;
        float best_d = 1e30F;
        for (std::uint32_t v = 0; v < s.neutral_mm.size(); ++v) {
            const auto& p = s.neutral_mm[v];
            const float d = (p.x - x) * (p.x - x) + (p.y - y) * (p.y - y) - 0.5F * p.z;
            if (d < best_d) {
                best_d = d;
                best = v;
            }
        }
        return best;
    };
    for (int gy = 0; gy < 5; ++gy) {
        for (int gx = 0; gx < 5; ++gx) {
            const std::uint32_t v = nearest_front(-44.0F + 22.0F * static_cast<float>(gx),
                                                  70.0F - 30.0F * static_cast<float>(gy));
            bool dup = false;
            for (const auto& d : s.dots) {
                dup = dup || d.vertex == v;
            }
            if (!dup) {
                s.dots.push_back({v, 0});
            }
        }
    }
    const std::uint32_t lid_left = nearest_front(32.0F, 22.0F);  // +X: the subject's left
    const std::uint32_t lid_right = nearest_front(-32.0F, 22.0F);
    s.dots.push_back({lid_left, kDotLidLeft});
    s.dots.push_back({lid_right, kDotLidRight});
    s.dots.push_back({nearest_front(0.0F, -80.0F), 0});
    // Shapes: a blink moves the lid vertex down 6 mm; the jaw opens 15 mm.
    s.shapes.push_back({"EyeBlinkLeft", {lid_left}, {{0, -6.0F, 0}}});
    s.shapes.push_back({"EyeBlinkRight", {lid_right}, {{0, -6.0F, 0}}});
    Shape jaw{"JawOpen", {}, {}};
    for (std::uint32_t v = 0; v < s.neutral_mm.size(); ++v) {
        const auto& p = s.neutral_mm[v];
        if (p.y < -40.0F && p.z > 0.0F) {
            jaw.vertex.push_back(v);
            jaw.delta_mm.push_back({0, -15.0F * std::min(1.0F, (-40.0F - p.y) / 40.0F), 0});
        }
    }
    s.shapes.push_back(std::move(jaw));
    s.dot_radius_mm = 1.5F;
    // Skin: warm tone with a soft mottled pattern, darker "hair" on top.
    s.texture_width = 256;
    s.texture_height = 128;
    s.texture_rgb.resize(std::size_t{256} * 128 * 3);
    for (std::uint32_t row = 0; row < 128; ++row) {
        for (std::uint32_t col = 0; col < 256; ++col) {
            const float a = static_cast<float>(col) * 2.0F * pi / 256.0F;
            const float h = static_cast<float>(row);
            const float mottle = 0.85F + 0.15F * std::sin(7.0F * a) * std::sin(0.4F * h);
            const bool hair = row < 24;
            std::uint8_t* px = &s.texture_rgb[(std::size_t{row} * 256 + col) * 3];
            px[0] = static_cast<std::uint8_t>((hair ? 60.0F : 220.0F) * mottle);
            px[1] = static_cast<std::uint8_t>((hair ? 45.0F : 170.0F) * mottle);
            px[2] = static_cast<std::uint8_t>((hair ? 35.0F : 140.0F) * mottle);
        }
    }
    s.col_at_angle0 = 128.0F;
    s.cols_per_rad = 256.0F / (2.0F * pi);
    s.row_at_y0 = 64.0F;
    s.rows_per_mm = 128.0F / (2.0F * kB);
    // Performance: 4 s at 60 Hz; a blink (both eyes) from 2.0 to 2.3 s, the jaw
    // opening and closing once over the loop.
    s.performance.name = "procedural";
    s.performance.channels = {"EyeBlinkLeft", "EyeBlinkRight", "JawOpen"};
    for (int k = 0; k < 240; ++k) {
        const double t = k / 60.0;
        s.performance.times_s.push_back(t);
        const double blink = (t >= 2.0 && t <= 2.3) ? std::sin((t - 2.0) / 0.3 * std::numbers::pi) : 0.0;
        const double jaw_w = 0.5 - 0.5 * std::cos(t / 4.0 * 2.0 * std::numbers::pi);
        s.performance.weights.push_back(static_cast<float>(blink));
        s.performance.weights.push_back(static_cast<float>(blink));
        s.performance.weights.push_back(static_cast<float>(jaw_w));
    }
    return s;
}

Expected<Subject> subject_for(const std::string& data_dir, const std::string& performance) {
    if (data_dir.empty()) {
        return make_procedural_subject();
    }
    return load_subject(data_dir, performance);
}

}  // namespace emask::sim::render
