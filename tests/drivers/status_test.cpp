#include <gtest/gtest.h>

#include <cerrno>

#include "emask/drivers/status.hpp"
#include "emask/drivers/unique_fd.hpp"

#include <fcntl.h>

namespace emask::drivers {
namespace {

TEST(Status, FromErrnoMapsCodesAndKeepsTheWhat) {
    EXPECT_EQ(Status::from_errno(ENOENT, "open /dev/hidg0").code(), StatusCode::kNotFound);
    EXPECT_EQ(Status::from_errno(ENODEV, "x").code(), StatusCode::kNotFound);
    EXPECT_EQ(Status::from_errno(EACCES, "x").code(), StatusCode::kPermission);
    EXPECT_EQ(Status::from_errno(ETIMEDOUT, "x").code(), StatusCode::kTimeout);
    EXPECT_EQ(Status::from_errno(ESHUTDOWN, "x").code(), StatusCode::kDisconnected);
    EXPECT_EQ(Status::from_errno(EIO, "x").code(), StatusCode::kIo);
    const Status s = Status::from_errno(ENOENT, "open /dev/hidg0");
    EXPECT_EQ(s.message().rfind("open /dev/hidg0: ", 0), 0U) << s.message();
}

TEST(Status, PrefixOnlyTouchesErrors) {
    Status ok;
    ok.prefix("hid");
    EXPECT_TRUE(ok.is_ok());
    EXPECT_TRUE(ok.message().empty());
    Status bad(StatusCode::kTimeout, "no reply");
    bad.prefix("light.modbus");
    EXPECT_EQ(bad.message(), "light.modbus: no reply");
}

TEST(UniqueFd, ClosesOnDestructionAndMove) {
    int raw = ::open("/dev/null", O_RDONLY);
    ASSERT_GE(raw, 0);
    {
        UniqueFd a(raw);
        UniqueFd b(std::move(a));
        EXPECT_FALSE(a.valid());
        EXPECT_EQ(b.get(), raw);
    }
    errno = 0;
    EXPECT_EQ(::fcntl(raw, F_GETFD), -1) << "fd must be closed";
    EXPECT_EQ(errno, EBADF);
}

}  // namespace
}  // namespace emask::drivers
