// Discovery without hardware: sim sockets are listening Unix sockets in a
// temp dir (USB left out), and the choice rules of resolve_device.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "device/discovery.hpp"

namespace emask::host::device {
namespace {

namespace fs = std::filesystem;
using drivers::StatusCode;

// A SOCK_SEQPACKET socket listening at `path`, as emask-sim's link does.
class Listener {
public:
    explicit Listener(const std::string& path) : path_(path) {
        fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
        ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
              ::listen(fd_, 4) == 0;
    }
    ~Listener() {
        if (fd_ >= 0) ::close(fd_);
        ::unlink(path_.c_str());
    }
    bool ok() const { return ok_; }

private:
    std::string path_;
    int fd_ = -1;
    bool ok_ = false;
};

class Discovery : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("emask-disc-" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        ::unsetenv("EMASK_DEVICE");
        options_.include_usb = false;
        options_.sim_sockets = {sock("a"), sock("b")};
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string sock(const char* name) const { return (dir_ / (std::string(name) + ".sock")).string(); }

    fs::path dir_;
    DiscoveryOptions options_;
};

TEST_F(Discovery, NoApplianceNamesWhereItLooked) {
    auto r = resolve_device({}, options_);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
    EXPECT_NE(r.status().message().find("no appliance found"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(sock("a")), std::string::npos) << r.status().message();
    auto list = list_devices(options_);
    ASSERT_TRUE(list);
    EXPECT_TRUE(list->empty());
}

TEST_F(Discovery, OneSimSocketIsChosen) {
    Listener a(sock("a"));
    ASSERT_TRUE(a.ok());
    auto list = list_devices(options_);
    ASSERT_TRUE(list) << list.status().message();
    ASSERT_EQ(list->size(), 1U);
    EXPECT_EQ((*list)[0].url, "hidsock:" + sock("a"));
    EXPECT_EQ((*list)[0].transport, "sim");
    EXPECT_EQ((*list)[0].product, "emask-sim");
    EXPECT_EQ((*list)[0].path, sock("a"));
    auto r = resolve_device({}, options_);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(*r, "hidsock:" + sock("a"));
}

TEST_F(Discovery, AStaleSocketFileIsNoAppliance) {
    { Listener gone(sock("a")); }
    // The listener closed, its file stays (as after emask-sim was killed).
    {
        const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strncpy(addr.sun_path, sock("a").c_str(), sizeof addr.sun_path - 1);
        ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
        ::close(fd);  // bound, never listening: connect() is refused
    }
    ASSERT_TRUE(fs::exists(sock("a")));
    auto list = list_devices(options_);
    ASSERT_TRUE(list);
    EXPECT_TRUE(list->empty());
}

TEST_F(Discovery, TwoAppliancesMustBeChosenBetween) {
    Listener a(sock("a"));
    Listener b(sock("b"));
    ASSERT_TRUE(a.ok() && b.ok());
    auto r = resolve_device({}, options_);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find("2 appliances found"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("--device"), std::string::npos);
    EXPECT_NE(r.status().message().find("hidsock:" + sock("b")), std::string::npos);

    auto chosen = resolve_device({"hidsock:" + sock("b"), ""}, options_);
    ASSERT_TRUE(chosen);
    EXPECT_EQ(*chosen, "hidsock:" + sock("b"));

    ::setenv("EMASK_DEVICE", ("hidsock:" + sock("a")).c_str(), 1);
    auto from_env = resolve_device({}, options_);
    ::unsetenv("EMASK_DEVICE");
    ASSERT_TRUE(from_env);
    EXPECT_EQ(*from_env, "hidsock:" + sock("a"));
}

TEST_F(Discovery, AnUnknownSerialIsNamedWithThoseThere) {
    Listener a(sock("a"));
    auto r = resolve_device({"", "EM-0042"}, options_);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
    EXPECT_NE(r.status().message().find("EM-0042"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("serials present: none"), std::string::npos) << r.status().message();
}

TEST(DefaultDiscovery, FollowsEmaskSimDir) {
    ::setenv("EMASK_SIM_DIR", "/run/some-sim", 1);
    EXPECT_EQ(default_discovery().sim_sockets, (std::vector<std::string>{"/run/some-sim/hid.sock"}));
    ::unsetenv("EMASK_SIM_DIR");
    EXPECT_EQ(default_discovery().sim_sockets, (std::vector<std::string>{"/tmp/emask-sim/hid.sock"}));
    EXPECT_TRUE(default_discovery().include_usb);
}

}  // namespace
}  // namespace emask::host::device
