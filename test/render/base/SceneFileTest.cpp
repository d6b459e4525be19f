//===- SceneFileTest.cpp - reading Mitsuba 3 scene files ---------------------------===//
//
// The parts of the format a scene uses, read into plugins: parameters and
// their defaults, includes and search paths, references to ids declared
// later, aliases, transforms composed in file order, every property tag,
// the colour conversions of Mitsuba's RGB variants, scenes of version 0.x,
// shape groups and instances, and the properties plugins do not read. (The
// command line's messages for bad files are test/tools/luisa-render-bad-
// scenes.test.)
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <luisa/render/base/spectrum.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace luisa;
using namespace luisa::render;
using namespace luisa::render::test;
namespace fs = std::filesystem;

namespace {

class SceneFileTest : public ::testing::Test {
protected:
  void SetUp() override {
    _dir = fs::temp_directory_path() / ("luisa-scene-files-" + std::to_string(::getpid()));
    fs::create_directories(_dir / "fragments");
    fs::create_directories(_dir / "meshes");
  }
  void TearDown() override { fs::remove_all(_dir); }
  fs::path write(const std::string &name, const std::string &text) {
    std::ofstream{_dir / name} << text;
    return _dir / name;
  }
  fs::path _dir;
};

const char *sensor = R"(<sensor type="perspective"><float name="fov" value="30"/>
  <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
  <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler></sensor>)";

std::string light(const std::string &inner = "") {
  return R"(<shape type="rectangle">)" + inner + R"(<emitter type="area"/></shape>)";
}

} // namespace

TEST_F(SceneFileTest, ParametersDefaultsAndTheCommandLine) {
  fs::path file = write("a.xml", std::string(R"(<scene version="3.0.0">
    <default name="res" value="16"/><default name="spp" value="4"/>)") + sensor + light() +
                                     "</scene>");
  std::unique_ptr<Scene> scene = Scene::load(file);
  EXPECT_EQ(scene->camera()->film()->size().x, 16u);
  EXPECT_EQ(scene->camera()->sampler()->sample_count(), 4u);
  SceneParameter parameters[] = {{"spp", "9"}, {"res", "7"}};
  scene = Scene::load(file, parameters);
  EXPECT_EQ(scene->camera()->film()->size().y, 7u);
  EXPECT_EQ(scene->camera()->sampler()->sample_count(), 9u);
}

TEST_F(SceneFileTest, IncludesPathsAndForwardReferences) {
  // Mitsuba resolves files against the <path> entries and the scene's own
  // directory (not an included file's), and references to ids declared
  // anywhere, even after their use.
  write("meshes/tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write("fragments/shapes.xml", R"(<scene version="3.0.0">
    <shape type="obj"><string name="filename" value="meshes/tri.obj"/><ref id="red"/>
      <ref id="lamp"/></shape></scene>)");
  fs::path file = write("b.xml", std::string(R"(<scene version="3.0.0">
    <default name="res" value="4"/><default name="spp" value="1"/>)") + sensor + R"(
    <include filename="fragments/shapes.xml"/>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf>
    <emitter type="area" id="lamp"><rgb name="radiance" value="2"/></emitter>
    <alias id="red" as="crimson"/>
    <shape type="rectangle"><ref id="crimson"/></shape></scene>)");
  std::unique_ptr<Scene> scene = Scene::load(file);
  ASSERT_EQ(scene->instances().size(), 2u);
  EXPECT_EQ(scene->instances()[0].mesh->triangles.size(), 1u);
  EXPECT_EQ(scene->instances()[0].material, scene->instances()[1].material);
  ASSERT_EQ(scene->lights().size(), 1u);
  EXPECT_EQ(scene->statistics().files, 2u);
}

TEST_F(SceneFileTest, TransformsComposeInFileOrder) {
  fs::path file = write("c.xml", std::string(R"(<scene version="3.0.0">
    <default name="res" value="4"/><default name="spp" value="1"/>)") + sensor + R"(
    <shape type="rectangle"><transform name="to_world">
      <scale x="2" y="3" z="4"/>
      <rotate z="1" angle="90"/>
      <translate value="1 2 3"/>
      <matrix value="1 0 0 10  0 1 0 0  0 0 1 0  0 0 0 1"/>
    </transform><emitter type="area"/></shape></scene>)");
  std::unique_ptr<Scene> scene = Scene::load(file);
  const Transform &t = scene->instances()[0].to_world;
  // (1, 0, 0) -> scaled (2, 0, 0) -> rotated (0, 2, 0) -> (1, 4, 3) -> (11, 4, 3).
  double3 p = t.apply_point(double3{1.0, 0.0, 0.0});
  EXPECT_NEAR(p.x, 11.0, 1e-12);
  EXPECT_NEAR(p.y, 4.0, 1e-12);
  EXPECT_NEAR(p.z, 3.0, 1e-12);
}

TEST_F(SceneFileTest, ColoursAndSpectraAsMitsubasRgbVariants) {
  fs::path file = write("d.xml", std::string(R"(<scene version="3.0.0">
    <default name="res" value="4"/><default name="spp" value="1"/>)") + sensor + R"(
    <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.25"/></bsdf>
    <bsdf type="diffuse" id="flat"><spectrum name="reflectance" value="400:0.5, 700:0.5"/></bsdf>
    <bsdf type="diffuse" id="number"><float name="reflectance" value="0.3"/></bsdf>
    <shape type="rectangle"><ref id="grey"/><emitter type="area">
      <spectrum name="radiance" value="1"/></emitter></shape>
    <shape type="rectangle"><ref id="flat"/></shape>
    <shape type="rectangle"><ref id="number"/></shape></scene>)");
  std::unique_ptr<Scene> scene = Scene::load(file);
  // A constant reflectance spectrum is grey under D65 (to the CIE tables'
  // precision); a constant emission spectrum is XYZ (1, 1, 1) in sRGB.
  double3 flat = to_linear_srgb(SpectrumValue{{400.0, 700.0}, {0.5, 0.5}}, SpectrumUsage::ALBEDO);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(flat[c], 0.5, 0.01) << c;
  double3 white = to_linear_srgb(SpectrumValue{{}, {1.0}}, SpectrumUsage::EMISSION);
  double3 expected = xyz_to_linear_srgb({1.0, 1.0, 1.0});
  for (int c = 0; c < 3; ++c)
    EXPECT_DOUBLE_EQ(white[c], expected[c]);
  EXPECT_GT(white.x, white.y); // purple-ish, as Mitsuba says
  // The luminance of a constant spectrum under D65 is the constant.
  EXPECT_NEAR(luminance(flat), 0.5, 1e-3);
  EXPECT_EQ(scene->instances().size(), 3u);
}

TEST_F(SceneFileTest, Version0ScenesAreUpgraded) {
  fs::path file = write("e.xml", R"(<scene version="0.6.0">
    <sensor type="perspective"><float name="fov" value="30"/>
      <transform name="toWorld"><lookAt origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
      <sampler type="independent"><integer name="sampleCount" value="3"/></sampler></sensor>
    <shape type="rectangle"><emitter type="area"/></shape></scene>)");
  std::unique_ptr<Scene> scene = Scene::load(file);
  EXPECT_EQ(scene->camera()->sampler()->sample_count(), 3u);
  EXPECT_NEAR(scene->camera()->to_world()(2, 3), -5.0, 1e-12);
}

TEST_F(SceneFileTest, ShapeGroupsAreInstancedWithSharedMeshes) {
  fs::path file = write("f.xml", std::string(R"(<scene version="3.0.0">
    <default name="res" value="4"/><default name="spp" value="1"/>)") + sensor + R"(
    <shape type="shapegroup" id="group">
      <shape type="cube"><transform name="to_world"><scale value="0.5"/></transform></shape>
      <shape type="sphere"><float name="radius" value="0.25"/></shape>
    </shape>
    <shape type="instance"><ref id="group"/><transform name="to_world"><translate x="2"/></transform></shape>
    <shape type="instance"><ref id="group"/><transform name="to_world"><translate x="-2"/></transform></shape>
    )" + light() + "</scene>");
  std::unique_ptr<Scene> scene = Scene::load(file);
  const auto &instances = scene->instances();
  ASSERT_EQ(instances.size(), 5u); // 2 x (cube, sphere) + the light
  EXPECT_EQ(instances[0].mesh.get(), instances[2].mesh.get());
  EXPECT_EQ(instances[1].kind, GeometryKind::SPHERE);
  EXPECT_NEAR(instances[0].to_world.apply_point(double3{1.0, 0.0, 0.0}).x, 2.5, 1e-12);
  EXPECT_NEAR(instances[3].to_world.apply_point(double3{1.0, 0.0, 0.0}).x, -1.75, 1e-12);
}

TEST_F(SceneFileTest, PropertiesNoPluginReadsAreErrors) {
  fs::path file = write("g.xml", std::string(R"(<scene version="3.0.0">
    <default name="res" value="4"/><default name="spp" value="1"/>)") + sensor + R"(
    <shape type="rectangle"><bsdf type="diffuse"><float name="alpha" value="0.1"/>
      <string name="colour" value="red"/></bsdf></shape></scene>)");
  try {
    (void)Scene::load(file);
    FAIL() << "expected a SceneError";
  } catch (const SceneError &e) {
    std::string m = e.what();
    EXPECT_NE(m.find("g.xml:5: error: bsdf 'diffuse' does not use these properties"), std::string::npos) << m;
    EXPECT_NE(m.find("float 'alpha'"), std::string::npos) << m;
    EXPECT_NE(m.find("string 'colour'"), std::string::npos) << m;
  }
}

TEST_F(SceneFileTest, ErrorsNameTheIncludedFileAndLine) {
  write("fragments/bad.xml", "<scene version=\"3.0.0\">\n\n  <bsdf type=\"diffuse\">\n"
                             "    <rgb name=\"reflectance\" value=\"1, 2\"/>\n  </bsdf>\n</scene>");
  fs::path file = write("h.xml", R"(<scene version="3.0.0"><include filename="fragments/bad.xml"/></scene>)");
  try {
    (void)Scene::load(file);
    FAIL() << "expected a SceneError";
  } catch (const SceneError &e) {
    EXPECT_NE(std::string(e.what()).find("bad.xml:4: error: <rgb> needs one or three numbers, got 2"),
              std::string::npos)
        << e.what();
    EXPECT_EQ(e.location().line, 4u);
  }
}
