// GPIO pure parts: role names, line references, config validation, the
// edge filter (loss detection and debounce).
#include <gtest/gtest.h>

#include "emask/drivers/gpio.hpp"
#include "gpio/edge_filter.hpp"

namespace emask::drivers {
namespace {

GpioLineConfig line(std::string_view text) {
    auto ref = parse_gpio_line(text, "test");
    EXPECT_TRUE(ref) << ref.status().message();
    GpioLineConfig c;
    c.line = ref ? *ref : GpioLineRef{};
    return c;
}

GpioConfig minimal() {
    GpioConfig c;
    c.set(GpioRole::kEstop, line("GPIO4"));
    c.set(GpioRole::kLightEnable, line("17"));
    return c;
}

TEST(GpioRoles, NamesDirectionsAndMandatoryRoles) {
    for (GpioRole r : kAllGpioRoles) EXPECT_EQ(gpio_role_from_string(to_string(r)), r);
    EXPECT_FALSE(gpio_role_from_string("e-stop"));
    EXPECT_TRUE(is_output_role(GpioRole::kStrobe));
    EXPECT_TRUE(is_output_role(GpioRole::kStatusLed));
    EXPECT_FALSE(is_output_role(GpioRole::kEstop));
    EXPECT_FALSE(is_output_role(GpioRole::kStartButton));
    EXPECT_TRUE(is_mandatory_role(GpioRole::kEstop));
    EXPECT_TRUE(is_mandatory_role(GpioRole::kLightEnable));
    EXPECT_FALSE(is_mandatory_role(GpioRole::kStartButton));
    EXPECT_EQ(gpio_bias_from_string("pull-up"), GpioBias::kPullUp);
    EXPECT_FALSE(gpio_bias_from_string("up"));
}

TEST(GpioLineRef, NameOrOffset) {
    auto off = parse_gpio_line("17", "gpio.strobe");
    ASSERT_TRUE(off);
    EXPECT_EQ(off->offset, 17U);
    EXPECT_TRUE(off->name.empty());
    EXPECT_EQ(off->text(), "17");
    auto name = parse_gpio_line("GPIO17", "gpio.strobe");
    ASSERT_TRUE(name);
    EXPECT_FALSE(name->offset);
    EXPECT_EQ(name->name, "GPIO17");
    auto empty = parse_gpio_line("", "gpio.strobe");
    ASSERT_FALSE(empty);
    EXPECT_NE(empty.status().message().find("gpio.strobe"), std::string::npos);
    EXPECT_FALSE(parse_gpio_line("65536", "k"));
    EXPECT_TRUE(parse_gpio_line("65535", "k"));
    EXPECT_FALSE(parse_gpio_line("99999999999999999999", "k"));
}

TEST(GpioConfigCheck, MinimalIsValid) { EXPECT_TRUE(validate_gpio_config(minimal(), "gpio")); }

TEST(GpioConfigCheck, MissingMandatoryRole) {
    GpioConfig c = minimal();
    c.roles[static_cast<std::size_t>(GpioRole::kEstop)].reset();
    const Status s = validate_gpio_config(c, "board.gpio");
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("board.gpio.estop: missing"), std::string::npos) << s.message();
    GpioConfig d = minimal();
    d.roles[static_cast<std::size_t>(GpioRole::kLightEnable)].reset();
    EXPECT_NE(validate_gpio_config(d, "gpio").message().find("gpio.light_enable"), std::string::npos);
}

TEST(GpioConfigCheck, DuplicateLines) {
    GpioConfig c = minimal();
    c.set(GpioRole::kStartButton, line("GPIO4"));
    const Status s = validate_gpio_config(c, "gpio");
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("gpio.start_button: line GPIO4 is also gpio.estop"), std::string::npos)
        << s.message();
    GpioConfig d = minimal();
    d.set(GpioRole::kStrobe, line("17"));
    EXPECT_NE(validate_gpio_config(d, "gpio").message().find("is also gpio.light_enable"), std::string::npos);
    // A name and a number may still be the same line: caught after resolving
    // (see GpioRolesTest.DuplicateAfterResolvingNameAndOffset).
    GpioConfig e = minimal();
    e.set(GpioRole::kStrobe, line("GPIO17"));
    EXPECT_TRUE(validate_gpio_config(e, "gpio"));
}

TEST(GpioConfigCheck, DirectionMustMatchTheRole) {
    GpioConfig c = minimal();
    GpioLineConfig estop = line("GPIO4");
    estop.direction = GpioDirection::kOutput;
    c.set(GpioRole::kEstop, estop);
    const Status s = validate_gpio_config(c, "gpio");
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("gpio.estop: configured as output, but estop is an input role"),
              std::string::npos)
        << s.message();
    GpioConfig d = minimal();
    GpioLineConfig led = line("22");
    led.direction = GpioDirection::kInput;
    d.set(GpioRole::kStatusLed, led);
    EXPECT_NE(validate_gpio_config(d, "gpio").message().find("configured as input"), std::string::npos);
    GpioConfig ok = minimal();
    GpioLineConfig led_ok = line("22");
    led_ok.direction = GpioDirection::kOutput;
    ok.set(GpioRole::kStatusLed, led_ok);
    EXPECT_TRUE(validate_gpio_config(ok, "gpio"));
}

TEST(GpioConfigCheck, OutputOnlyAndInputOnlySettings) {
    GpioConfig c = minimal();
    GpioLineConfig estop = line("GPIO4");
    estop.initial_active = true;
    c.set(GpioRole::kEstop, estop);
    EXPECT_NE(validate_gpio_config(c, "gpio").message().find("initial value"), std::string::npos);
    GpioConfig d = minimal();
    GpioLineConfig strobe = line("23");
    strobe.debounce_us = 1000;
    d.set(GpioRole::kStrobe, strobe);
    EXPECT_NE(validate_gpio_config(d, "gpio").message().find("debounce_us"), std::string::npos);
    GpioConfig e = minimal();
    e.set(GpioRole::kStatusLed, GpioLineConfig{});
    EXPECT_NE(validate_gpio_config(e, "gpio").message().find("gpio.status_led: no line"), std::string::npos);
    GpioConfig f = minimal();
    f.consumer.clear();
    EXPECT_NE(validate_gpio_config(f, "gpio").message().find("gpio.consumer"), std::string::npos);
}

using gpio_internal::EdgeFilter;

TEST(GpioEdgeFilter, PassesAlternatingEdgesAndFlagsRepeats) {
    EdgeFilter f;
    f.seed(false);
    EXPECT_TRUE(f.on_edge(GpioEdge::kRising, 100).deliver);
    EXPECT_TRUE(f.on_edge(GpioEdge::kFalling, 200).deliver);
    const auto repeat = f.on_edge(GpioEdge::kFalling, 300);  // the rising between was lost
    EXPECT_TRUE(repeat.deliver);                             // no debounce: raw passthrough
    EXPECT_TRUE(repeat.after_loss);
    EXPECT_EQ(f.suspected_lost(), 1U);
    EXPECT_FALSE(f.on_edge(GpioEdge::kRising, 400).after_loss);  // reported once
    EdgeFilter seeded;
    seeded.seed(true);  // line already high: a rising edge means a falling one was lost
    EXPECT_TRUE(seeded.on_edge(GpioEdge::kRising, 10).after_loss);
}

TEST(GpioEdgeFilter, DebounceDeliversFirstEdgeAndSettlesTheRest) {
    EdgeFilter f(1000);
    f.seed(false);
    EXPECT_TRUE(f.on_edge(GpioEdge::kRising, 10'000).deliver);    // at once, no added latency
    EXPECT_FALSE(f.on_edge(GpioEdge::kFalling, 10'100).deliver);  // bounce
    EXPECT_FALSE(f.on_edge(GpioEdge::kRising, 10'200).deliver);
    EXPECT_FALSE(f.on_edge(GpioEdge::kFalling, 10'300).deliver);  // button actually released
    EXPECT_EQ(f.debounced(), 3U);
    ASSERT_TRUE(f.deadline());
    EXPECT_EQ(*f.deadline(), 11'000U);
    EXPECT_FALSE(f.settle(10'999, false));  // not yet
    const auto settled = f.settle(11'000, false);
    ASSERT_TRUE(settled);
    EXPECT_EQ(settled->edge, GpioEdge::kFalling);
    EXPECT_EQ(settled->timestamp_us, 10'300U);  // when it really happened
    EXPECT_FALSE(f.deadline());
    EXPECT_EQ(f.suspected_lost(), 0U);
}

TEST(GpioEdgeFilter, DebounceSettlingOnTheSameLevelEmitsNothing) {
    EdgeFilter f(1000);
    f.seed(false);
    EXPECT_TRUE(f.on_edge(GpioEdge::kRising, 0).deliver);
    EXPECT_FALSE(f.on_edge(GpioEdge::kFalling, 50).deliver);
    EXPECT_FALSE(f.on_edge(GpioEdge::kRising, 60).deliver);
    EXPECT_FALSE(f.settle(5000, true));
    EXPECT_FALSE(f.deadline());
    // Outside the window, an edge to the already delivered level is held back.
    EXPECT_FALSE(f.on_edge(GpioEdge::kRising, 9000).deliver);
    EXPECT_TRUE(f.on_edge(GpioEdge::kFalling, 9500).deliver);
}

}  // namespace
}  // namespace emask::drivers
