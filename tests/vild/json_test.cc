#include <cmath>

#include <gtest/gtest.h>

#include "vild/error.h"
#include "vild/json.h"

namespace vild {
namespace {

TEST(Json, RoundTrip) {
  Json j = Json::object();
  j.set("a", 1).set("b", "x\"y\n").set("c", Json::array_of(std::vector<double>{1.5, -2}));
  j.set("d", true).set("e", Json()).set("f", std::nan(""));
  const Json k = Json::parse(j.dump(2));
  EXPECT_EQ(k.at("a").as_int(), 1);
  EXPECT_EQ(k.at("b").as_string(), "x\"y\n");
  EXPECT_EQ(k.at("c").as_array()[0].as_number(), 1.5);
  EXPECT_TRUE(k.at("d").as_bool());
  EXPECT_TRUE(k.at("e").is_null());
  EXPECT_TRUE(k.at("f").is_null());  // NaN is written as null
  EXPECT_EQ(Json::parse(j.dump()).dump(), k.dump());
}

TEST(Json, ParseErrorsSayWhere) {
  EXPECT_THROW(Json::parse("{\"a\": }"), Error);
  EXPECT_THROW(Json::parse("[1, 2"), Error);
  EXPECT_THROW(Json::parse("1 2"), Error);
  EXPECT_THROW(Json::parse("{}").at("missing"), Error);
}

}  // namespace
}  // namespace vild
