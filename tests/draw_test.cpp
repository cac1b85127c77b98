// `blocksim draw`: every shipped diagram drawn, checked through Graphviz's own reader
// (`dot -Tjson`): one node per block, one edge per connection, every name shown; an
// algebraic loop marks exactly its blocks; hostile text neither breaks nor injects.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "app/draw.hpp"
#include "blocks/standard_blocks.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;

// Graphviz's reading of a DOT file, as JSON (nodes, clusters, edges, rendered text).
nlohmann::json graphviz_json(const fs::path& dot_file) {
  const std::string cmd = "dot -Tjson '" + dot_file.string() + "' 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return {};
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) text.append(buf, n);
  const int rc = ::pclose(p);
  EXPECT_EQ(rc, 0) << text;
  return nlohmann::json::parse(text, nullptr, false);
}

struct Drawn {
  std::vector<nlohmann::json> nodes, clusters;
  std::size_t edges = 0;
};
Drawn read_drawing(const nlohmann::json& g) {
  Drawn d;
  for (const auto& o : g.value("objects", nlohmann::json::array()))
    (o.contains("nodes") || o.value("name", "").rfind("cluster", 0) == 0 ? d.clusters : d.nodes).push_back(o);
  d.edges = g.value("edges", nlohmann::json::array()).size();
  return d;
}

bool graphviz_available() { return std::system("dot -V > /dev/null 2>&1") == 0; }

TEST(Draw, EveryShippedDiagramDrawsWithOneNodePerBlockAndOneEdgePerConnection) {
  if (!graphviz_available()) GTEST_SKIP() << "Graphviz (dot) is not installed";
  BlockRegistry reg;
  register_standard_blocks(reg);
  int drawn = 0;
  std::vector<fs::path> files;
  for (const char* dir : {"diagrams", "diagrams/stiff"})
    for (const auto& e : fs::directory_iterator(source_path(dir)))
      if (e.path().extension() == ".json") files.push_back(e.path());
  for (const auto& file : files) {
    const fs::directory_entry e(file);
    const DiagramForDrawing d = load_for_drawing(e.path().string(), reg);
    ASSERT_TRUE(d.problems.empty()) << e.path();
    std::size_t connections = 0;
    for (const auto& ins : d.wiring.sources)
      for (const auto& s : ins) connections += s.valid();
    const fs::path out = fs::path(::testing::TempDir()) / (e.path().stem().string() + ".dot");
    const auto r = cli({"draw", e.path().string(), "--out", out.string()});
    ASSERT_EQ(r.rc, 0) << r.err;
    const Drawn g = read_drawing(graphviz_json(out));
    EXPECT_EQ(g.nodes.size(), d.wiring.blocks.size()) << e.path();
    EXPECT_EQ(g.edges, connections) << e.path();
    EXPECT_EQ(g.clusters.size(), d.spec.instances.size()) << e.path();
    std::string labels;
    for (const auto& n : g.nodes) labels += n.value("label", "");
    for (const auto& name : d.wiring.names)
      EXPECT_NE(labels.find("<b>" + name.substr(name.rfind('/') + 1) + "</b>"), std::string::npos) << name;
    ++drawn;
  }
  EXPECT_GE(drawn, 10);
  // SVG through the real dot, too.
  const fs::path svg = fs::path(::testing::TempDir()) / "fig5.svg";
  const auto r = cli({"draw", source_path("diagrams/fig5_nmpc_estimator49.json"), "--out", svg.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(slurp(svg).find("<svg"), std::string::npos);
}

TEST(Draw, SubsystemsAreBoxesOrSingleBlocksBelowTheDepth) {
  if (!graphviz_available()) GTEST_SKIP() << "Graphviz (dot) is not installed";
  const fs::path out = fs::path(::testing::TempDir()) / "fig5_depth0.dot";
  const auto r =
      cli({"draw", source_path("diagrams/fig5_nmpc_estimator49.json"), "--depth", "0", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const Drawn g = read_drawing(graphviz_json(out));
  EXPECT_EQ(g.clusters.size(), 0u);
  // ref, disturbance, plant, tracking_error, observer_error and the controller as one block.
  EXPECT_EQ(g.nodes.size(), 6u);
  std::string labels;
  for (const auto& n : g.nodes) labels += n.value("label", "");
  EXPECT_NE(labels.find("subsystem nmpc_observer_estimator49.json"), std::string::npos);
  EXPECT_EQ(labels.find("<b>law</b>"), std::string::npos) << "an inner block drawn";
  const fs::path flat = fs::path(::testing::TempDir()) / "fig5_flat.dot";
  ASSERT_EQ(cli({"draw", source_path("diagrams/fig5_nmpc_estimator49.json"), "--flat", "--out", flat.string()}).rc, 0);
  const Drawn f = read_drawing(graphviz_json(flat));
  EXPECT_EQ(f.clusters.size(), 0u);
  EXPECT_EQ(f.nodes.size(), 9u);
  labels.clear();
  for (const auto& n : f.nodes) labels += n.value("label", "");
  EXPECT_NE(labels.find("<b>controller/law</b>"), std::string::npos);
}

TEST(Draw, AnAlgebraicLoopMarksExactlyItsBlocksInRed) {
  if (!graphviz_available()) GTEST_SKIP() << "Graphviz (dot) is not installed";
  // a -> b -> c -> a through gains (feedthrough), fed by a sum from a source outside the loop.
  const fs::path dir = fs::path(::testing::TempDir()) / "draw_loop";
  fs::create_directories(dir);
  std::ofstream(dir / "loop.json") << R"({"name": "loop", "blocks": [
      {"name": "src", "type": "constant", "params": {"value": 1}},
      {"name": "a", "type": "sum", "params": {"signs": "++"}},
      {"name": "b", "type": "gain", "params": {"k": 0.5}},
      {"name": "c", "type": "gain", "params": {"k": 0.5}},
      {"name": "out", "type": "gain"}],
    "connections": [{"from": "src.y", "to": "a.u1"}, {"from": "a.y", "to": "b.u"}, {"from": "b.y", "to": "c.u"},
                    {"from": "c.y", "to": "a.u2"}, {"from": "c.y", "to": "out.u"}]})";
  const auto r = cli({"draw", (dir / "loop.json").string(), "--out", (dir / "loop.dot").string()});
  EXPECT_EQ(r.rc, 2) << "the diagram does not check: " << r.err;
  EXPECT_NE(r.err.find("algebraic loop"), std::string::npos) << r.err;
  const Drawn g = read_drawing(graphviz_json(dir / "loop.dot"));
  ASSERT_EQ(g.nodes.size(), 5u);
  std::set<std::string> red;
  for (const auto& n : g.nodes) {
    const std::string label = n.value("label", "");
    if (label.find("color=\"red\"") == std::string::npos) continue;
    const auto b = label.find("<b>") + 3;
    red.insert(label.substr(b, label.find("</b>") - b));
  }
  EXPECT_EQ(red, (std::set<std::string>{"a", "b", "c"}));
  // And the three wires of the cycle, no other.
  const std::string dot = slurp(dir / "loop.dot");
  std::size_t red_edges = 0;
  for (auto at = dot.find("penwidth=2"); at != std::string::npos; at = dot.find("penwidth=2", at + 1)) ++red_edges;
  EXPECT_EQ(red_edges, 3u);
}

TEST(Draw, HostileTextNeitherBreaksTheDrawingNorInjectsIntoIt) {
  if (!graphviz_available()) GTEST_SKIP() << "Graphviz (dot) is not installed";
  // The diagram's name and a subsystem file's name reach the drawing; both are hostile.
  const std::string name = R"(x" ]; n0 -> n1 [label="pwned"]; <b>{|}</b> & \ ' > <)";
  const std::string sub_file = R"(sub "<i>{|}<i>" & x.json)";  // no slash: it is a file name
  const fs::path dir = fs::path(::testing::TempDir()) / "draw_hostile";
  fs::create_directories(dir);
  std::ofstream(dir / sub_file) << R"({"name": "s", "interface": {"inputs": {"u": "g.u"}, "outputs": {"y": "g.y"}},
      "blocks": [{"name": "g", "type": "gain"}]})";
  nlohmann::json d = {{"name", name},
                      {"blocks", {{{"name", "src"}, {"type", "constant"}}, {{"name", "s"}, {"subsystem", sub_file}}}},
                      {"connections", {{{"from", "src.y"}, {"to", "s.u"}}}}};
  std::ofstream(dir / "d.json") << d.dump();
  const auto r = cli({"draw", (dir / "d.json").string(), "--out", (dir / "d.dot").string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const nlohmann::json gj = graphviz_json(dir / "d.dot");
  ASSERT_TRUE(gj.is_object()) << slurp(dir / "d.dot");
  const Drawn g = read_drawing(gj);
  EXPECT_EQ(g.nodes.size(), 2u) << "a node was injected";
  EXPECT_EQ(g.edges, 1u) << "an edge was injected";
  EXPECT_EQ(g.clusters.size(), 1u);
  // Graphviz renders the name as the very text given (its label drawing holds it whole).
  std::string rendered;
  for (const auto& op : gj.value("_ldraw_", nlohmann::json::array()))
    if (op.value("op", "") == "T") rendered += op.value("text", "");
  EXPECT_EQ(rendered, name);
  for (const auto& e : gj.value("edges", nlohmann::json::array())) EXPECT_NE(e.value("label", ""), "pwned");
  EXPECT_EQ(dot_html("a<b>&\"'\n"), "a&lt;b&gt;&amp;&quot;&#39; ");
}

}  // namespace
}  // namespace blocksim::testing
