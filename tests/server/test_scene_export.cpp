// The scene a browser draws (server/scene_export.h): the L-shape's nodes, elements,
// section and frames against the config and MISSION.md, 1-based node numbers, and
// the JSON surviving a round trip as text.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "model/mechanism.h"
#include "server/scene_export.h"

using namespace flexlab;
using nlohmann::json;

namespace test_scene_export {

const std::string kMech = std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/";

Eigen::Vector3d vec3(const json& j) {
  EXPECT_EQ(j.size(), 3u);
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

Eigen::Matrix3d mat3(const json& j) {
  EXPECT_EQ(j.size(), 3u);
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(j[i].size(), 3u);
    for (int k = 0; k < 3; ++k) R(i, k) = j[i][k].get<double>();
  }
  return R;
}

TEST(SceneExport, LShapeNodesElementsAndSection) {
  const Mechanism m = load_mechanism(kMech + "lshape.json");
  const json s = json::parse(scene_json(m).dump());  // as the browser receives it
  EXPECT_EQ(s["name"], "lshape");
  // MISSION.md: 2 elements per link, nodes 1..5 (1 at the motor, 3 at the joint, 5 at the tip).
  ASSERT_EQ(s["nodes"].size(), 5u);
  ASSERT_EQ(static_cast<int>(s["nodes"].size()), m.num_nodes());
  ASSERT_EQ(s["elements"].size(), 4u);
  ASSERT_EQ(s["elements"].size(), m.elements.size());
  EXPECT_EQ(s["point_nodes"]["hub"], 1);
  EXPECT_EQ(s["point_nodes"]["joint"], 3);
  EXPECT_EQ(s["point_nodes"]["tip"], 5);
  EXPECT_EQ(s["tip_node"], 5);
  EXPECT_EQ(s["bodies"], json::array({"arm"}));
  EXPECT_LT((vec3(s["gravity"]) - Eigen::Vector3d(0, -9.81, 0)).norm(), 1e-15);

  for (int n = 0; n < 5; ++n) {
    const json& node = s["nodes"][n];
    EXPECT_EQ(node["id"], n + 1);
    EXPECT_EQ(node["body"], 0);
    EXPECT_EQ(node["fixed"], n == 0) << "node " << n + 1;  // only the hub's six are removed
    EXPECT_EQ(vec3(node["position0"]), m.node_position0[n]);
  }
  EXPECT_LT((vec3(s["nodes"][4]["position0"]) - Eigen::Vector3d(0.5, 0, 0.5)).norm(), 1e-15);

  for (size_t e = 0; e < s["elements"].size(); ++e) {
    SCOPED_TRACE("element " + std::to_string(e));
    const json& el = s["elements"][e];
    ASSERT_EQ(el["nodes"].size(), 2u);
    const int a = el["nodes"][0], b = el["nodes"][1];
    ASSERT_GE(a, 1);
    ASSERT_GE(b, 1);
    ASSERT_LE(a, 5);
    ASSERT_LE(b, 5);
    const Eigen::Vector3d pa = vec3(s["nodes"][a - 1]["position0"]);
    const Eigen::Vector3d pb = vec3(s["nodes"][b - 1]["position0"]);
    EXPECT_NEAR(el["length"].get<double>(), (pb - pa).norm(), 1e-15);
    EXPECT_NEAR(el["length"].get<double>(), 0.25, 1e-15);
    EXPECT_EQ(el["body"], 0);
    // Section 30 mm × 10 mm (MISSION.md, Table 2.1).
    EXPECT_DOUBLE_EQ(el["width"].get<double>(), 0.03);
    EXPECT_DOUBLE_EQ(el["thickness"].get<double>(), 0.01);
    const Eigen::Matrix3d R0 = mat3(el["R0"]);
    EXPECT_LT((R0.transpose() * R0 - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R0.determinant(), 1.0, 1e-14);
    // Local x runs from the first node to the second; the 30 mm side (local y)
    // is tangential, +Y at q = 0, on both links.
    EXPECT_LT((R0.col(0) - (pb - pa).normalized()).norm(), 1e-14);
    EXPECT_LT((R0.col(1) - Eigen::Vector3d::UnitY()).norm(), 1e-14);
    EXPECT_EQ(R0, m.elements[e].R0);  // row-major: R0[i][j] = R0(i, j)
  }

  ASSERT_EQ(s["joints"].size(), 1u);
  const json& j = s["joints"][0];
  EXPECT_EQ(j["name"], "q");
  EXPECT_EQ(vec3(j["axis0"]), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(vec3(j["point0"]), Eigen::Vector3d::Zero());
  EXPECT_TRUE(j["parent_body"].is_null());
  EXPECT_EQ(j["child_body"], 0);
}

TEST(SceneExport, TwoLinkBodiesAndJoints) {
  const Mechanism m = load_mechanism(kMech + "two_link.json");
  const json s = scene_json(m);
  EXPECT_EQ(s["bodies"], json::array({"link_a", "link_b"}));
  ASSERT_EQ(s["joints"].size(), 2u);
  EXPECT_TRUE(s["joints"][0]["parent_body"].is_null());
  EXPECT_EQ(s["joints"][1]["parent_body"], 0);
  EXPECT_EQ(s["joints"][1]["child_body"], 1);
  const int elbow = s["point_nodes"]["elbow"];
  EXPECT_EQ(s["nodes"][elbow - 1]["body"], 1);  // a shared node rides on the later (child) body
  EXPECT_FALSE(s["nodes"][elbow - 1]["fixed"]);
  for (const json& el : s["elements"]) {
    for (const json& id : el["nodes"]) EXPECT_EQ(s["nodes"][id.get<int>() - 1]["id"], id);
  }
}

TEST(SceneExport, NoTipIsNull) {
  std::ifstream in(kMech + "clamped_beam.json");
  json c = json::parse(in);
  c["points"]["end"] = c["points"]["tip"];
  c["points"].erase("tip");
  c["bodies"][0]["beams"][0]["to"] = "end";
  const json s = scene_json(mechanism_from_json(c));
  EXPECT_TRUE(s["tip_node"].is_null());
  EXPECT_EQ(s["point_nodes"].count("tip"), 0u);
  EXPECT_EQ(s["elements"].size(), 8u);
}

}  // namespace test_scene_export
