#include <diffeocert/src/sphere_world.h>

#include <gtest/gtest.h>

#include <diffeocert/src/error.h>

namespace diffeocert {
namespace {

TEST(SphereWorldJson, RoundTripsEveryBit) {
  SphereWorld world;
  world.disks.push_back({Eigen::Vector2d(0.1, -1.0 / 3.0), 0.2 + 1e-17, Eigen::Vector2d(2.5, 6.0)});
  world.disks.push_back({Eigen::Vector2d(1e-300, 5e300), 1e-308, Eigen::Vector2d(-0.0, 7.125)});
  const SphereWorld back = ParseSphereWorldJson(SphereWorldToJson(world), "t");
  ASSERT_EQ(back.disks.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.disks[i].center, world.disks[i].center);
    EXPECT_EQ(back.disks[i].radius, world.disks[i].radius);
    EXPECT_EQ(back.disks[i].hole_world, world.disks[i].hole_world);
  }
  EXPECT_TRUE(ParseSphereWorldJson("{\"disks\": []}", "t").empty());
}

TEST(SphereWorldJson, NamesTheFieldAtFault) {
  const auto message = [](const std::string& text) {
    try {
      ParseSphereWorldJson(text, "m.safetensors");
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::kDataError);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("{\"disks\": [{\"center\": [0, 0], \"radius\": 0, \"hole_world\": [1, 1]}]}"),
            "m.safetensors: sphere_world.disks[0].radius: expected a finite number > 0");
  EXPECT_EQ(message("{\"disks\": [{\"center\": [0], \"radius\": 1, \"hole_world\": [1, 1]}]}"),
            "m.safetensors: sphere_world.disks[0].center: expected [x, y]");
  EXPECT_EQ(message("{\"disks\": [{\"center\": [0, 0], \"radius\": 1}]}"),
            "m.safetensors: sphere_world.disks[0]: missing \"hole_world\"");
  EXPECT_EQ(message("[1]"), "m.safetensors: sphere_world: expected an object with an array \"disks\"");
}

}  // namespace
}  // namespace diffeocert
