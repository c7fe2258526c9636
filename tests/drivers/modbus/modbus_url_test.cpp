#include <gtest/gtest.h>

#include <string>

#include "emask/drivers/modbus_link.hpp"

namespace emask::drivers {
namespace {

bool mentions(const Status& st, const std::string& text) {
    return st.message().find(text) != std::string::npos;
}

TEST(ModbusUrl, ParsesRtuWithEveryField) {
    auto cfg = parse_modbus_url("rtu:/dev/ttyUSB0:19200:8E2:17:rs485", "light.modbus");
    ASSERT_TRUE(cfg) << cfg.status().message();
    EXPECT_EQ(cfg->transport, ModbusTransport::kRtu);
    EXPECT_EQ(cfg->device, "/dev/ttyUSB0");
    EXPECT_EQ(cfg->baud, 19200);
    EXPECT_EQ(cfg->data_bits, 8);
    EXPECT_EQ(cfg->parity, 'E');
    EXPECT_EQ(cfg->stop_bits, 2);
    EXPECT_EQ(cfg->slave_id, 17);
    EXPECT_TRUE(cfg->rs485);
    EXPECT_EQ(cfg->url, "rtu:/dev/ttyUSB0:19200:8E2:17:rs485");
    EXPECT_EQ(cfg->what, "light.modbus");

    auto plain = parse_modbus_url("rtu:/dev/ttyAMA0:115200:8N1:1", "light.modbus");
    ASSERT_TRUE(plain);
    EXPECT_FALSE(plain->rs485);
    EXPECT_EQ(plain->parity, 'N');
    EXPECT_EQ(plain->stop_bits, 1);
}

TEST(ModbusUrl, ParsesTcp) {
    auto cfg = parse_modbus_url("tcp:192.168.7.2:1502:3", "light.modbus");
    ASSERT_TRUE(cfg) << cfg.status().message();
    EXPECT_EQ(cfg->transport, ModbusTransport::kTcp);
    EXPECT_EQ(cfg->host, "192.168.7.2");
    EXPECT_EQ(cfg->port, 1502);
    EXPECT_EQ(cfg->slave_id, 3);
    auto dflt_unit = parse_modbus_url("tcp:127.0.0.1:502:255", "light.modbus");
    ASSERT_TRUE(dflt_unit) << dflt_unit.status().message();
    EXPECT_EQ(dflt_unit->slave_id, 255);
}

TEST(ModbusUrl, RejectsBaudRatesLibmodbusWouldTurnInto9600) {
    // 14400 and 2000000 are real UART rates but not in libmodbus 3.1.6's table.
    for (const char* url : {"rtu:/dev/ttyUSB0:14400:8N1:1", "rtu:/dev/ttyUSB0:2000000:8N1:1",
                            "rtu:/dev/ttyUSB0:0:8N1:1", "rtu:/dev/ttyUSB0:fast:8N1:1"}) {
        auto cfg = parse_modbus_url(url, "light.modbus");
        ASSERT_FALSE(cfg) << url;
        EXPECT_EQ(cfg.status().code(), StatusCode::kInvalidArgument);
        EXPECT_TRUE(mentions(cfg.status(), "light.modbus")) << cfg.status().message();
    }
    auto odd = parse_modbus_url("rtu:/dev/ttyUSB0:14400:8N1:1", "light.modbus");
    EXPECT_TRUE(mentions(odd.status(), "9600")) << odd.status().message();
    EXPECT_TRUE(mentions(odd.status(), "115200")) << "lists the supported rates: " << odd.status().message();
    // Every rate of the table is accepted, including the edges.
    for (const char* url :
         {"rtu:/dev/ttyUSB0:110:8N1:1", "rtu:/dev/ttyUSB0:4000000:8N1:1", "rtu:/dev/ttyUSB0:9600:8O1:1"}) {
        EXPECT_TRUE(parse_modbus_url(url, "light.modbus")) << url;
    }
}

TEST(ModbusUrl, RejectsBadSerialFormats) {
    for (const char* url : {"rtu:/dev/ttyUSB0:115200:8X1:1", "rtu:/dev/ttyUSB0:115200:7N1:1",
                            "rtu:/dev/ttyUSB0:115200:8N3:1", "rtu:/dev/ttyUSB0:115200:8n1:1",
                            "rtu:/dev/ttyUSB0:115200:8N:1", "rtu:/dev/ttyUSB0:115200:8N1x:1"}) {
        auto cfg = parse_modbus_url(url, "light.modbus");
        ASSERT_FALSE(cfg) << url;
        EXPECT_EQ(cfg.status().code(), StatusCode::kInvalidArgument) << url;
        EXPECT_TRUE(mentions(cfg.status(), "light.modbus")) << cfg.status().message();
    }
    EXPECT_TRUE(mentions(parse_modbus_url("rtu:/dev/ttyUSB0:115200:8X1:1", "k").status(), "parity"));
}

TEST(ModbusUrl, RejectsSlaveIdsOutside1To247) {
    for (const char* url :
         {"rtu:/dev/ttyUSB0:115200:8N1:0", "rtu:/dev/ttyUSB0:115200:8N1:248",
          "rtu:/dev/ttyUSB0:115200:8N1:255", "tcp:127.0.0.1:1502:0", "tcp:127.0.0.1:1502:248",
          "tcp:127.0.0.1:1502:256", "rtu:/dev/ttyUSB0:115200:8N1:"}) {
        auto cfg = parse_modbus_url(url, "light.modbus");
        ASSERT_FALSE(cfg) << url;
        EXPECT_EQ(cfg.status().code(), StatusCode::kInvalidArgument) << url;
        EXPECT_TRUE(mentions(cfg.status(), "light.modbus")) << cfg.status().message();
    }
    EXPECT_TRUE(parse_modbus_url("rtu:/dev/ttyUSB0:115200:8N1:247", "k"));
    EXPECT_TRUE(parse_modbus_url("rtu:/dev/ttyUSB0:115200:8N1:1", "k"));
    EXPECT_TRUE(
        mentions(parse_modbus_url("rtu:/dev/ttyUSB0:115200:8N1:0", "light.modbus").status(), "slave id"));
}

TEST(ModbusUrl, RejectsOtherMalformedUrls) {
    for (const char* url : {"udp:127.0.0.1:1502:1", "tcp:localhost:1502:1", "tcp:127.0.0.1:0:1",
                            "tcp:127.0.0.1:65536:1", "tcp:127.0.0.1:1502", "rtu:/dev/ttyUSB0:115200:8N1",
                            "rtu:/dev/ttyUSB0:115200:8N1:1:rs232", "rtu::115200:8N1:1", "rtu:/dev/ttyUSB0"}) {
        auto cfg = parse_modbus_url(url, "light.modbus");
        ASSERT_FALSE(cfg) << url;
        EXPECT_EQ(cfg.status().code(), StatusCode::kInvalidArgument) << url;
        EXPECT_TRUE(mentions(cfg.status(), "light.modbus")) << cfg.status().message();
    }
}

TEST(ModbusUrl, OpenRejectsBadUrlsBeforeTouchingAnything) {
    for (const char* url : {"rtu:/dev/ttyNOPE:14400:8N1:1", "rtu:/dev/ttyNOPE:115200:8Q1:1",
                            "rtu:/dev/ttyNOPE:115200:8N1:300"}) {
        auto link = open_modbus_link(url, "light.modbus");
        ASSERT_FALSE(link) << url;
        // kInvalidArgument, not kNotFound: the URL is checked first.
        EXPECT_EQ(link.status().code(), StatusCode::kInvalidArgument) << link.status().message();
    }
}

TEST(ModbusUrl, MissingSerialDeviceIsNotFoundNamingDeviceAndKey) {
    auto link = open_modbus_link("rtu:/dev/ttyNOPE:115200:8N1:1", "light.modbus");
    ASSERT_FALSE(link);
    EXPECT_EQ(link.status().code(), StatusCode::kNotFound) << link.status().message();
    EXPECT_TRUE(mentions(link.status(), "/dev/ttyNOPE")) << link.status().message();
    EXPECT_TRUE(mentions(link.status(), "light.modbus")) << link.status().message();
}

TEST(ModbusUrl, ExceptionCodesHaveNames) {
    EXPECT_STREQ(modbus_exception_name(1), "illegal function");
    EXPECT_STREQ(modbus_exception_name(2), "illegal data address");
    EXPECT_STREQ(modbus_exception_name(3), "illegal data value");
    EXPECT_STREQ(modbus_exception_name(4), "server device failure");
    EXPECT_STREQ(modbus_exception_name(6), "server device busy");
    EXPECT_STREQ(modbus_exception_name(11), "gateway target device failed to respond");
    EXPECT_STREQ(modbus_exception_name(9), "unknown exception");
    EXPECT_STREQ(modbus_exception_name(0), "unknown exception");
}

}  // namespace
}  // namespace emask::drivers
