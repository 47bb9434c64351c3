// Training on one's own map without a configuration: the shipped recipe, the
// bounding-box normalisation rule, the goal check's message, and the
// documented configuration that `train --write-config` writes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include <diffeocert/src/error.h>
#include <diffeocert/train/own_map.h>

namespace diffeocert::train {
namespace {

const std::string kModels = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/";

TEST(OwnMapTest, ShippedRecipeIsTheShippedModelsConfiguration) {
  EXPECT_EQ(TrainConfigToJson(ShippedRecipe(), -1),
            TrainConfigToJson(ReadTrainConfig(kModels + "corridor.train.json"), -1));
}

TEST(OwnMapTest, OwnMapRecipeIsTheShippedOneWithSquareRootLabels) {
  // The single ball on an own map trains on cost-to-go^0.5 (docs/own-map.md:
  // the office of three rooms joined by doors covers 3.1% with linear labels at
  // 400 epochs, 91% with these); everything else is the shipped recipe, and a
  // sphere world keeps the linear labels.
  TrainConfig expected = ReadTrainConfig(kModels + "corridor.train.json");
  EXPECT_EQ(expected.label_power, 1.0);
  expected.label_power = 0.5;
  EXPECT_EQ(TrainConfigToJson(OwnMapRecipe(false), -1), TrainConfigToJson(expected, -1));
  EXPECT_EQ(TrainConfigToJson(OwnMapRecipe(true), -1), TrainConfigToJson(ShippedRecipe(), -1));
  EXPECT_EQ(ShippedRecipe().label_power, 1.0);  // the corridor's shipped recipe is untouched
}

TEST(OwnMapTest, BoxNormalisationIsTheCorridorsOnTheCorridorsBox) {
  const Normalization n = NormalizationForBox(SafeSet::Corridor().BoundingBox());
  EXPECT_EQ(n.scale(0), 1.0 / 16);
  EXPECT_EQ(n.scale(1), 1.0 / 16);
  EXPECT_EQ(n.offset(0), 0.5);
  EXPECT_EQ(n.offset(1), 0.5);
}

TEST(OwnMapTest, BoxNormalisationMapsTheBoxIntoTheUnitSquareCentred) {
  // A 30 x 10 box at [100, 130] x [-20, -10]: the long side spans [0, 1], the
  // short one [1/3, 2/3], the centre (115, -15) lands on (0.5, 0.5).
  const Normalization n = NormalizationForBox(Box{Point2(100, -20), Point2(130, -10)});
  const Eigen::Vector2d lo = n.ToModel(Eigen::VectorXd(Eigen::Vector2d(100, -20)));
  const Eigen::Vector2d hi = n.ToModel(Eigen::VectorXd(Eigen::Vector2d(130, -10)));
  const Eigen::Vector2d mid = n.ToModel(Eigen::VectorXd(Eigen::Vector2d(115, -15)));
  EXPECT_NEAR(lo.x(), 0, 1e-14);
  EXPECT_NEAR(hi.x(), 1, 1e-14);
  EXPECT_NEAR(lo.y(), 1.0 / 3, 1e-14);
  EXPECT_NEAR(hi.y(), 2.0 / 3, 1e-14);
  EXPECT_NEAR(mid.x(), 0.5, 1e-14);
  EXPECT_NEAR(mid.y(), 0.5, 1e-14);
  EXPECT_EQ(n.scale(0), n.scale(1));
}

TEST(OwnMapTest, ConfigForMapRecordsBoxGoalAndNormalisation) {
  const SafeSet room = SafeSet::ParseWkt("POLYGON((0 0, 20 0, 20 10, 0 10, 0 0))", "room");
  const TrainConfig c = ConfigForMap(ShippedRecipe(), "room.wkt", room, Eigen::Vector2d(15, 5));
  const nlohmann::json j = nlohmann::json::parse(TrainConfigToJson(c));
  EXPECT_EQ(j["safe_set"], "room.wkt");
  EXPECT_EQ(j["goal_world"], nlohmann::json::array({15.0, 5.0}));
  EXPECT_EQ(j["data"]["box"]["lo"], nlohmann::json::array({0.0, 0.0}));
  EXPECT_EQ(j["data"]["box"]["hi"], nlohmann::json::array({20.0, 10.0}));
  EXPECT_EQ(j["normalization"]["scale"], nlohmann::json::array({0.05, 0.05}));
  EXPECT_EQ(j["normalization"]["offset"], nlohmann::json::array({0.0, 0.25}));
  // Everything else is the shipped recipe.
  EXPECT_EQ(c.epochs, 2000);
  EXPECT_EQ(c.distortion_weight, 1.0);
}

TEST(OwnMapTest, GoalOutsideTheMapNamesTheExtentAndTheFix) {
  const SafeSet room = SafeSet::ParseWkt("POLYGON((0 0, 20 0, 20 10, 0 10, 0 0))", "room");
  EXPECT_NO_THROW(CheckGoalInside(room, "room.wkt", Eigen::Vector2d(15, 5), "--goal"));
  try {
    CheckGoalInside(room, "room.wkt", Eigen::Vector2d(0, 6), "the shipped recipe's goal_world");
    FAIL() << "(0, 6) lies on the room's wall";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_EQ(std::string(e.what()),
              "goal (0, 6) from the shipped recipe's goal_world is on the boundary of the safe set room.wkt (its "
              "extent: x in [0, 20], y in [0, 10]); pass --goal X,Y with a point strictly inside it (or set "
              "goal_world in the --config file)");
  }
  EXPECT_THROW(CheckGoalInside(room, "room.wkt", Eigen::Vector2d(-3, 6), "--goal"), Error);
}

// Every key path of a configuration's JSON ("data.labels" for nested ones).
std::set<std::string> KeyPaths(const nlohmann::json& j) {
  std::set<std::string> keys;
  for (const auto& [k, v] : j.items()) {
    if (v.is_object() && (k == "data" || k == "sphere_world"))
      for (const auto& [k2, v2] : v.items()) keys.insert(k + "." + k2);
    else
      keys.insert(k);
  }
  return keys;
}

TEST(OwnMapTest, EveryFieldHasOneDescriptionAndTheDocumentedFileReadsBack) {
  const nlohmann::json j = nlohmann::json::parse(TrainConfigToJson(ShippedRecipe()));
  std::set<std::string> documented;
  for (const auto& [k, v] : TrainConfigFieldDocs()) {
    documented.insert(k);
    EXPECT_GT(v.size(), 10u) << k;
  }
  EXPECT_EQ(KeyPaths(j), documented);
  EXPECT_EQ(documented.size(), 56u);
  const SafeSet room = SafeSet::ParseWkt("POLYGON((0 0, 20 0, 20 10, 0 10, 0 0))", "room");
  const TrainConfig c = ConfigForMap(ShippedRecipe(), "room.wkt", room, Eigen::Vector2d(15, 5));
  const std::string text = TrainConfigToDocumentedJson(c);
  EXPECT_NE(text.find("\"_doc\""), std::string::npos);
  EXPECT_NE(text.find("scale = 1 / max(width, height)"), std::string::npos);
  EXPECT_EQ(TrainConfigToJson(TrainConfigFromJson(text, "documented.json")), TrainConfigToJson(c));
}

}  // namespace
}  // namespace diffeocert::train
