#include "eyelevel/synth/catalogue.h"

#include <gtest/gtest.h>
#include <zip.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

constexpr const char* kMissingCatalogues =
    "the Sweet Home 3D furniture catalogues (/usr/share/sweethome3d/furniture/*.sh3f, Debian "
    "package sweethome3d-furniture) are not installed: run scripts/setup-deps.sh";

const std::set<int> kAllowedLabels = {1, 5, 6, 7, 8, 9, 10};

// The default catalogues, loaded once for the whole suite; nullptr when not installed.
const FurnitureCatalogue* DefaultCatalogue() {
  static const std::optional<FurnitureCatalogue> catalogue =
      []() -> std::optional<FurnitureCatalogue> {
    const std::vector<std::filesystem::path> files = FurnitureCatalogue::DefaultFiles();
    if (files.empty()) return std::nullopt;
    return FurnitureCatalogue::Load(files, 64);
  }();
  return catalogue ? &*catalogue : nullptr;
}

// Index of the entry with this id, or of the first one with this name (and category); -1.
int FindId(const FurnitureCatalogue& catalogue, const std::string& id) {
  for (size_t i = 0; i < catalogue.entries().size(); ++i) {
    if (catalogue.entries()[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

int FindName(const FurnitureCatalogue& catalogue, const std::string& name,
             const std::string& category = "") {
  for (size_t i = 0; i < catalogue.entries().size(); ++i) {
    const CatalogueEntry& e = catalogue.entries()[i];
    if (e.name == name && (category.empty() || e.category == category)) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

// Checks the invariants ModelMesh documents; `what` names the model in failure messages.
void ExpectValidMesh(const ModelMesh& mesh, const Eigen::Vector3f& size_m, int max_texture_size,
                     const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_GT(mesh.num_triangles(), 0u);
  ASSERT_FALSE(mesh.materials.empty());
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  ASSERT_EQ(mesh.uvs.size(), mesh.positions.size());
  ASSERT_EQ(mesh.indices.size(), 3 * mesh.num_triangles());
  for (const uint32_t index : mesh.indices) ASSERT_LT(index, mesh.positions.size());
  for (const int m : mesh.triangle_material) {
    ASSERT_GE(m, 0);
    ASSERT_LT(m, static_cast<int>(mesh.materials.size()));
  }
  // The bounding box is the catalogue size: x and z centred on 0, the bottom on y = 0. An axis
  // on which the model is flat (no extent) stays flat instead.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY);
  Eigen::Vector3f hi = -lo;
  for (const Eigen::Vector3f& p : mesh.positions) {
    ASSERT_TRUE(p.allFinite());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (int a = 0; a < 3; ++a) {
    const float extent = hi[a] - lo[a];
    if (extent > 1e-6f) {
      EXPECT_NEAR(extent, size_m[a], 1e-4f) << "axis " << a;
    }
  }
  EXPECT_NEAR(lo.x() + hi.x(), 0.0f, 1e-4f);
  EXPECT_NEAR(lo.z() + hi.z(), 0.0f, 1e-4f);
  EXPECT_NEAR(lo.y(), 0.0f, 1e-4f);
  for (const Eigen::Vector3f& n : mesh.normals) {
    ASSERT_TRUE(n.allFinite());
    ASSERT_NEAR(n.norm(), 1.0f, 1e-3f);
  }
  for (const Eigen::Vector2f& uv : mesh.uvs) ASSERT_TRUE(uv.allFinite());
  for (const ModelMaterial& m : mesh.materials) {
    EXPECT_GE(m.texture, -1);
    EXPECT_LT(m.texture, static_cast<int>(mesh.textures.size()));
    EXPECT_GE(m.opacity, 0.0f);
    EXPECT_LE(m.opacity, 1.0f);
    EXPECT_TRUE((m.diffuse.array() >= 0.0f).all() && (m.diffuse.array() <= 1.0f).all())
        << m.name << ": " << m.diffuse.transpose();
  }
  for (const ImageF& t : mesh.textures) {
    EXPECT_EQ(t.channels(), 3);
    EXPECT_GT(t.width(), 0);
    EXPECT_GT(t.height(), 0);
    EXPECT_LE(t.width(), max_texture_size);
    EXPECT_LE(t.height(), max_texture_size);
  }
}

// ---------------------------------------------------------------------------------------------
// Synthetic catalogues

// Writes a zip file holding `files` (name -> bytes).
void WriteZip(const std::filesystem::path& path, const std::map<std::string, std::string>& files) {
  int code = 0;
  zip_t* zip = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  ASSERT_NE(zip, nullptr) << path << ": zip error " << code;
  for (const auto& [name, data] : files) {
    zip_source_t* source = zip_source_buffer(zip, data.data(), data.size(), 0);
    ASSERT_NE(source, nullptr);
    ASSERT_GE(zip_file_add(zip, name.c_str(), source, ZIP_FL_OVERWRITE), 0) << name;
  }
  ASSERT_EQ(zip_close(zip), 0) << path;
}

void WriteFile(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

// A PNG of one colour (8-bit RGB values).
std::string SolidPng(int width, int height, int r, int g, int b) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(b, g, r));
  std::vector<uchar> bytes;
  EXPECT_TRUE(cv::imencode(".png", image, bytes));
  return std::string(bytes.begin(), bytes.end());
}

// Raw box [0,2] x [0,1] x [0,4] (OBJ units) with normals and uvs, in material "wood".
std::string BoxObj() {
  return R"(# a box
mtllib box.mtl
v 0 0 0
v 2 0 0
v 2 1 0
v 0 1 0
v 0 0 4
v 2 0 4
v 2 1 4
v 0 1 4
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn -1 0 0
vn 1 0 0
vn 0 -1 0
vn 0 1 0
usemtl wood
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 5/2/3 8/3/3 4/4/3
f 2/1/4 3/4/4 7/3/4 6/2/4
f 1/1/5 2/2/5 6/3/5 5/4/5
f 4/1/6 8/4/6 7/3/6 3/2/6
)";
}

// A tetrahedron without normals (flat shading); faces in no material and in every material of
// TetraMtl() (a few faces repeated).
std::string TetraObj() {
  return R"(mtllib ./mat/tetra.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 3 2
usemtl plain
f 1 2 4
usemtl glass
f 1 4 3
usemtl textured
f 2 3 4
usemtl textured_again
f 2 3 4
usemtl windows_path
f 2 3 4
usemtl missing_texture
f 1 2 4
usemtl broken_texture
f 1 2 4
usemtl emissive
f 1 3 2
)";
}

// An octahedron in one smoothing group, without normals: smooth vertex normals.
std::string OctaObj() {
  return R"(v 1 0 0
v -1 0 0
v 0 1 0
v 0 -1 0
v 0 0 1
v 0 0 -1
s 1
f 1 3 5
f 3 2 5
f 2 4 5
f 4 1 5
f 3 1 6
f 2 3 6
f 4 2 6
f 1 4 6
)";
}

// Texture paths are relative to the OBJ's folder (models/tetra/), not to the MTL's.
std::string TetraMtl() {
  return R"(newmtl plain
Kd 0.5 0.25 1.0
Ks 0.5 0.5 0.5
Ns 40
d 1
newmtl glass
Kd 0.8 0.8 0.8
Tr 0.75
newmtl textured
Kd 1 1 1
map_Kd tex/orange.png
newmtl textured_again
map_Kd ./tex/../tex/orange.png
newmtl windows_path
map_Kd C:\Users\someone\Desktop\green.png
newmtl missing_texture
map_Kd nowhere.jpg
newmtl broken_texture
map_Kd broken.gif
newmtl emissive
Ke 1 0.5 0
newmtl unused
Kd 1 0 0
)";
}

// The properties of the synthetic catalogue (ISO 8859-1, with escapes and comments).
std::string Properties() {
  return "# Comment line with name#9=ignored\n"
         "! another comment\n"
         "id=Test#catalogue\n"
         "license=Test license\n"
         "\n"
         "id#1=Test#box\n"
         "name#1=Caf\\u00e9 \\: box\n"
         "category#1=Living room\n"
         "model#1=/models/box/box.obj\n"
         "width#1=10\n"
         "depth#1=20\n"
         "height#1=30\n"
         "elevation#1=5\n"
         "dropOnTopElevation#1=25\n"
         "modelRotation#1=0 0 1 0 1 0 -1 0 0\n"
         "creator#1=Someone\n"
         "\n"
         "id#2=Test#tetra\n"
         "name#2=Th\xe9 \\\n"
         "      table\n"
         "category#2=Kitchen\n"
         "model#2=/models/tetra/tetra.obj\n"
         "width#2=40\n"
         "depth#2=60\n"
         "height#2=50\n"
         "modelRotation#2=0.97437 0 0.224951 0 1 0 -0.224951 0 0.97437\n"
         "doorOrWindow#2=true\n"
         "\n"
         "id#3 = Test#missing\n"
         "name#3 : Missing model\n"
         "category#3=Miscellaneous\n"
         "model#3=/models/missing/missing.obj\n"
         "width#3=10\n"
         "depth#3=10\n"
         "height#3=10\n"
         "\n"
         "id#4=Test#garbage\n"
         "name#4=Garbage\n"
         "category#4=Miscellaneous\n"
         "model#4=/models/garbage/garbage.obj\n"
         "width#4=10\n"
         "depth#4=10\n"
         "height#4=10\n"
         "\n"
         "id#5=Test#nosize\n"
         "name#5=No size\n"
         "category#5=Miscellaneous\n"
         "model#5=/models/box/box.obj\n"
         "width#5=10\n"
         "\n"
         "id#6=Test#3ds\n"
         "name#6=Other format\n"
         "category#6=Miscellaneous\n"
         "model#6=/models/other/other.3ds\n"
         "width#6=10\n"
         "depth#6=10\n"
         "height#6=10\n"
         "\n"
         "id#7=Test#octa\n"
         "name#7=Staircase\n"
         "category#7=Staircases\n"
         "model#7=/models/octa/octa.obj\n"
         "width#7=100\n"
         "depth#7=100\n"
         "height#7=100\n"
         "staircaseCutOutShape#7=M0,0 v1 h1 v-1 z\n"
         "lightSourceX#7=1 2\n"
         "\n"
         "id#8=Test#flat\n"
         "name#8=Parking slot\n"
         "category#8=Exterior\n"
         "model#8=/models/flat/flat.obj\n"
         "width#8=250\n"
         "depth#8=500\n"
         "height#8=0.3\n"
         "\n"
         "id#9=Test#empty\n"
         "name#9=Empty\n"
         "category#9=Miscellaneous\n"
         "model#9=/models/empty/empty.obj\n"
         "width#9=10\n"
         "depth#9=10\n"
         "height#9=10\n"
         "dropOnTopElevation#-1\n";
}

// Writes the synthetic catalogue to `path`.
void WriteTestCatalogue(const std::filesystem::path& path) {
  std::mt19937 random(42);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(random() & 0xFF);
  WriteZip(path, {{"PluginFurnitureCatalog.properties", Properties()},
                  {"models/box/box.obj", BoxObj()},
                  {"models/box/box.mtl", "newmtl wood\nKd 0.2 0.4 0.6\n"},
                  {"models/tetra/tetra.obj", TetraObj()},
                  {"models/tetra/mat/tetra.mtl", TetraMtl()},
                  {"models/tetra/tex/orange.png", SolidPng(100, 40, 255, 128, 0)},
                  {"models/tetra/green.png", SolidPng(8, 8, 0, 255, 0)},
                  {"models/tetra/broken.gif", "GIF89a not really a gif"},
                  {"models/garbage/garbage.obj", garbage},
                  {"models/octa/octa.obj", OctaObj()},
                  {"models/flat/flat.obj", "v 0 0 0\nv 1 0 0\nv 1 0 2\nv 0 0 2\nf 1 4 3 2\n"},
                  {"models/empty/empty.obj", "# nothing here\nv 1 2 3\n"}});
}

class SyntheticCatalogueTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_ / "test.sh3f";
    WriteTestCatalogue(path_);
    catalogue_ = FurnitureCatalogue::Load({path_}, 16);
  }
  const CatalogueEntry& Entry(const std::string& id) {
    const int i = FindId(catalogue_, id);
    EXPECT_GE(i, 0) << id;
    return catalogue_.entries().at(static_cast<size_t>(std::max(i, 0)));
  }
  int Index(const std::string& id) { return FindId(catalogue_, id); }

  TempDir dir_{"eyelevel_catalogue_"};
  std::filesystem::path path_;
  FurnitureCatalogue catalogue_;
};

// ---------------------------------------------------------------------------------------------
// Labels

TEST(CatalogueLabelTest, MapsCategoriesAndNamesCaseInsensitively) {
  const Eigen::Vector3f large(1.0f, 1.0f, 1.0f), small(0.1f, 0.2f, 0.1f);
  struct Case {
    const char* category;
    const char* name;
    Eigen::Vector3f size;
    int label;
  };
  const std::vector<Case> cases = {
      {"Bedroom", "Bed", Eigen::Vector3f(1.4f, 0.9f, 2.1f), 5},
      {"Living room", "Sofa 3 seats", Eigen::Vector3f(2.2f, 0.9f, 0.7f), 5},
      {"Characters", "Sitting female", large, 8},
      {"Characters", "Cat", small, 8},
      {"Vehicles", "Ford Focus", Eigen::Vector3f(2.0f, 1.5f, 4.4f), 9},
      {"Exterior", "Motorbike", Eigen::Vector3f(0.9f, 0.7f, 0.3f), 9},
      {"Bedroom", "Car model", Eigen::Vector3f(0.13f, 0.13f, 0.27f), 6},
      {"Exterior", "PALM TREE", Eigen::Vector3f(3.5f, 11.0f, 3.1f), 7},
      {"Living room", "Tulips", Eigen::Vector3f(0.3f, 0.4f, 0.3f), 7},
      {"Exterior", "High hedge", large, 7},
      {"Doors and windows", "Door", Eigen::Vector3f(0.9f, 2.1f, 0.14f), 10},
      {"Staircases", "Spiral staircase", large, 10},
      {"Exterior", "Porch column", Eigen::Vector3f(0.33f, 2.5f, 0.33f), 10},
      {"Miscellaneous", "Fence", large, 10},
      {"Exterior", "Garden wall", large, 10},
      {"Lights", "Street lamp", Eigen::Vector3f(0.4f, 2.5f, 0.4f), 10},
      {"Lights", "Lamp", Eigen::Vector3f(0.4f, 1.4f, 0.6f), 6},
      {"Lights", "Chandelier lamp", large, 6},
      {"Living room", "Oriental rug", Eigen::Vector3f(1.9f, 0.03f, 2.6f), 6},
      {"Miscellaneous", "Doormat", Eigen::Vector3f(0.6f, 0.01f, 0.3f), 6},
      {"Kitchen", "Refrigerator", Eigen::Vector3f(0.9f, 1.7f, 0.95f), 5},
      {"Kitchen", "Lower cabinet", Eigen::Vector3f(0.6f, 0.9f, 0.6f), 5},
      {"Kitchen", "Coffee machine", Eigen::Vector3f(0.58f, 0.36f, 0.4f), 6},
      {"Kitchen", "Bowl with fruits", Eigen::Vector3f(0.32f, 0.14f, 0.34f), 6},
      {"Kitchen", "Wine bottle", Eigen::Vector3f(0.08f, 0.3f, 0.08f), 6},
      {"Miscellaneous", "Pool table", Eigen::Vector3f(2.6f, 0.8f, 1.4f), 5},
      {"Miscellaneous", "Crate", Eigen::Vector3f(0.6f, 0.6f, 0.6f), 6},
      {"Miscellaneous", "Table fan", Eigen::Vector3f(0.27f, 0.4f, 0.22f), 6},
      {"Living room", "Grand piano", Eigen::Vector3f(1.3f, 1.8f, 1.7f), 5},
      {"Living room", "TV", Eigen::Vector3f(0.78f, 0.5f, 0.14f), 6},
      {"Living room", "TV stand", Eigen::Vector3f(1.35f, 0.5f, 0.47f), 5},
      {"Exterior", "Parking slot 45\xc2\xb0", Eigen::Vector3f(8.0f, 0.003f, 4.9f), 1},
      {"Exterior", "Child swing", Eigen::Vector3f(1.6f, 1.8f, 1.6f), 5},
      {"Exterior", "Hose reel", Eigen::Vector3f(0.34f, 0.46f, 0.27f), 6},
      {"Office", "Stapler", Eigen::Vector3f(0.03f, 0.035f, 0.12f), 6},
      {"Bathroom", "Washbasin", Eigen::Vector3f(0.6f, 0.9f, 0.45f), 5},
      {"Bathroom", "Toilet brush", Eigen::Vector3f(0.1f, 0.39f, 0.13f), 6},
      {"Some new category", "Mystery thing", large, 5},
      {"", "", large, 5},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(CatalogueLabel(c.category, c.name, c.size), c.label) << c.category << " / " << c.name;
  }
  // Anything under 0.35 m is an object, whatever its name (outside the whole-category rules).
  EXPECT_EQ(CatalogueLabel("Living room", "Chair", Eigen::Vector3f(0.2f, 0.3f, 0.2f)), 6);
}

// ---------------------------------------------------------------------------------------------
// The installed catalogues

TEST(FurnitureCatalogueTest, DefaultFilesAreSortedSh3fFiles) {
  const std::vector<std::filesystem::path> files = FurnitureCatalogue::DefaultFiles();
  ASSERT_FALSE(files.empty()) << kMissingCatalogues;
  EXPECT_TRUE(std::is_sorted(files.begin(), files.end()));
  for (const auto& f : files) EXPECT_EQ(f.extension(), ".sh3f") << f;
}

TEST(FurnitureCatalogueTest, DefaultCataloguesHaveManyEntriesAllWithAllowedLabels) {
  const FurnitureCatalogue* catalogue = DefaultCatalogue();
  ASSERT_NE(catalogue, nullptr) << kMissingCatalogues;
  const std::vector<CatalogueEntry>& entries = catalogue->entries();
  EXPECT_GT(entries.size(), 700u);
  std::set<std::string> ids;
  std::map<std::string, std::set<int>> labels_of_category;
  for (const CatalogueEntry& e : entries) {
    SCOPED_TRACE(e.id);
    EXPECT_TRUE(ids.insert(e.id).second) << "duplicate id";
    EXPECT_EQ(kAllowedLabels.count(e.label), 1u) << int{e.label};
    EXPECT_EQ(e.label, CatalogueLabel(e.category, e.name, e.size_m));
    EXPECT_FALSE(e.name.empty());
    EXPECT_FALSE(e.category.empty());
    EXPECT_FALSE(e.license.empty());
    EXPECT_TRUE((e.size_m.array() > 0.0f).all()) << e.size_m.transpose();
    EXPECT_TRUE(e.model_path.size() > 4 && e.model_path.front() != '/' &&
                e.model_path.substr(e.model_path.size() - 4) == ".obj")
        << e.model_path;
    EXPECT_TRUE(std::filesystem::exists(e.catalogue)) << e.catalogue;
    labels_of_category[e.category].insert(e.label);
  }
  // Every category maps to allowed labels, also for a name that says nothing.
  EXPECT_GE(labels_of_category.size(), 10u);
  for (const auto& [category, labels] : labels_of_category) {
    const int fallback = CatalogueLabel(category, "Thing", Eigen::Vector3f(1.0f, 1.0f, 1.0f));
    EXPECT_EQ(kAllowedLabels.count(fallback), 1u) << category;
    for (const int label : labels) EXPECT_EQ(kAllowedLabels.count(label), 1u) << category;
  }
  // Whole categories.
  EXPECT_EQ(labels_of_category["Characters"], std::set<int>{8});
  EXPECT_EQ(labels_of_category["Vehicles"], std::set<int>{9});
  EXPECT_EQ(labels_of_category["Doors and windows"], std::set<int>{10});
  EXPECT_EQ(labels_of_category["Staircases"], std::set<int>{10});
  for (const int label : labels_of_category["Lights"]) EXPECT_TRUE(label == 6 || label == 10);
  // Every class the catalogues can provide occurs, and the helpers agree with the entries.
  for (const int label : kAllowedLabels) {
    const std::vector<int> with = catalogue->WithLabel(static_cast<uint8_t>(label));
    EXPECT_FALSE(with.empty()) << label;
    for (const int i : with) EXPECT_EQ(entries[i].label, label);
  }
  const std::vector<int> kitchen = catalogue->InCategory("Kitchen");
  EXPECT_GT(kitchen.size(), 50u);
  for (const int i : kitchen) EXPECT_EQ(entries[i].category, "Kitchen");
}

TEST(FurnitureCatalogueTest, KnownModelsGetTheirLabelsAndFlags) {
  const FurnitureCatalogue* catalogue = DefaultCatalogue();
  ASSERT_NE(catalogue, nullptr) << kMissingCatalogues;
  const std::vector<CatalogueEntry>& entries = catalogue->entries();
  auto label_of_id = [&](const std::string& id) {
    const int i = FindId(*catalogue, id);
    EXPECT_GE(i, 0) << id << " not found";
    return i < 0 ? -1 : int{entries[i].label};
  };
  auto label_of_name = [&](const std::string& name, const std::string& category) {
    const int i = FindName(*catalogue, name, category);
    EXPECT_GE(i, 0) << name << " (" << category << ") not found";
    return i < 0 ? -1 : int{entries[i].label};
  };
  EXPECT_EQ(label_of_id("Blend Swap CC-0#bed1"), 5);
  EXPECT_EQ(label_of_name("Bed", "Bedroom"), 5);
  EXPECT_EQ(label_of_name("Male", "Characters"), 8);
  EXPECT_EQ(label_of_name("Ford Focus", "Vehicles"), 9);
  EXPECT_EQ(label_of_name("Palm tree", "Exterior"), 7);
  EXPECT_EQ(label_of_name("Door", "Doors and windows"), 10);
  EXPECT_EQ(label_of_name("Lamp", "Lights"), 6);
  EXPECT_EQ(label_of_name("Oriental rug", "Living room"), 6);
  EXPECT_EQ(label_of_name("Refrigerator", "Kitchen"), 5);
  EXPECT_EQ(label_of_name("Porch column", "Exterior"), 10);
  EXPECT_EQ(label_of_name("Parking slot", "Exterior"), 1);

  const int door = FindName(*catalogue, "Door", "Doors and windows");
  ASSERT_GE(door, 0);
  EXPECT_TRUE(entries[door].door_or_window);
  const int stairs = FindName(*catalogue, "Spiral staircase");
  ASSERT_GE(stairs, 0);
  EXPECT_TRUE(entries[stairs].staircase);
  const int lamp = FindName(*catalogue, "Lamp", "Lights");
  ASSERT_GE(lamp, 0);
  EXPECT_TRUE(entries[lamp].light);
  // "Bill 10\u20ac" is written with a Java escape, "Frame H\u00f4i An" in ISO 8859-1.
  EXPECT_GE(FindName(*catalogue, "Bill 10\xe2\x82\xac"), 0);
  EXPECT_GE(FindName(*catalogue, "Frame H\xc3\xb4i An"), 0);
  // Sizes in metres, modelRotation parsed.
  const int bed = FindId(*catalogue, "Blend Swap CC-0#bed1");
  ASSERT_GE(bed, 0);
  EXPECT_NEAR(entries[bed].size_m.x(), 1.407f, 1e-5f);
  EXPECT_NEAR(entries[bed].size_m.y(), 0.955f, 1e-5f);
  EXPECT_NEAR(entries[bed].size_m.z(), 2.08f, 1e-5f);
  EXPECT_NEAR(entries[bed].drop_on_top_m, 0.652f, 1e-5f);
  EXPECT_EQ(entries[bed].creator, "Blend Swap");
  EXPECT_EQ(entries[bed].license, "Public domain");
  int rotated = 0;
  for (const CatalogueEntry& e : entries) {
    if (!e.model_rotation.isIdentity()) ++rotated;
  }
  EXPECT_GE(rotated, 30);
}

TEST(FurnitureCatalogueTest, SampledMeshesFitTheirCatalogueSize) {
  const FurnitureCatalogue* catalogue = DefaultCatalogue();
  ASSERT_NE(catalogue, nullptr) << kMissingCatalogues;
  const std::vector<CatalogueEntry>& entries = catalogue->entries();
  std::set<int> sample;
  for (size_t i = 0; i < entries.size(); i += 25) sample.insert(static_cast<int>(i));
  // Rotated models, a flat marking, a staircase, a character, a car.
  for (const char* name : {"Black table", "Headphones", "Sushi tray", "Parking slot",
                           "Spiral staircase", "Male", "Ford Focus", "Pedestrian crossing"}) {
    const int i = FindName(*catalogue, name);
    EXPECT_GE(i, 0) << name;
    if (i >= 0) sample.insert(i);
  }
  for (const int i : sample) {
    const CatalogueEntry& e = entries[i];
    const ModelMesh* mesh = nullptr;
    try {
      mesh = &catalogue->Mesh(i);
    } catch (const Error& error) {
      ADD_FAILURE() << e.id << ": " << error.what();
      continue;
    }
    ExpectValidMesh(*mesh, e.size_m, 64, e.id + " (" + e.model_path + ")");
    EXPECT_EQ(&catalogue->Mesh(i), mesh) << e.id << ": the mesh is cached";
  }
}

TEST(FurnitureCatalogueTest, TexturedModelLoadsDownsampledLinearTextures) {
  const std::vector<std::filesystem::path> files = FurnitureCatalogue::DefaultFiles();
  ASSERT_FALSE(files.empty()) << kMissingCatalogues;
  const FurnitureCatalogue catalogue = FurnitureCatalogue::Load(files, 32);
  const int chair = FindId(catalogue, "Blend Swap CC-0#oakChair");  // oak.jpg, 256 x 256.
  ASSERT_GE(chair, 0);
  const ModelMesh& mesh = catalogue.Mesh(chair);
  ExpectValidMesh(mesh, catalogue.entries()[chair].size_m, 32, "oakChair");
  ASSERT_FALSE(mesh.textures.empty());
  bool referenced = false;
  for (const ModelMaterial& m : mesh.materials) referenced |= m.texture >= 0;
  EXPECT_TRUE(referenced);
  const ImageF& texture = mesh.textures.front();
  EXPECT_EQ(texture.width(), 32);
  EXPECT_EQ(texture.height(), 32);
  float lo = INFINITY, hi = -INFINITY;
  for (const float v : texture.values()) {
    ASSERT_TRUE(std::isfinite(v));
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GE(lo, 0.0f);
  EXPECT_LE(hi, 1.0f);
  EXPECT_GT(hi - lo, 0.01f) << "a wood texture is not uniform";
  bool has_uv = false;
  for (const Eigen::Vector2f& uv : mesh.uvs) has_uv |= !uv.isZero();
  EXPECT_TRUE(has_uv);
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(FurnitureCatalogueTest, MissingFileThrowsNamingIt) {
  TempDir dir;
  const std::filesystem::path missing = dir / "no-such-catalogue.sh3f";
  const std::string message = ErrorMessage([&] { FurnitureCatalogue::Load({missing}); });
  EXPECT_NE(message.find(missing.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;
}

TEST(FurnitureCatalogueTest, FileThatIsNotAZipThrowsNamingIt) {
  TempDir dir;
  const std::filesystem::path path = dir / "random.sh3f";
  std::mt19937 random(7);
  std::string bytes(10000, '\0');
  for (char& c : bytes) c = static_cast<char>(random() & 0xFF);
  WriteFile(path, bytes);
  const std::string message = ErrorMessage([&] { FurnitureCatalogue::Load({path}); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("zip"), std::string::npos) << message;
  // An empty file and a folder are no catalogues either.
  const std::filesystem::path empty = dir / "empty.sh3f";
  WriteFile(empty, "");
  EXPECT_NE(ErrorMessage([&] { FurnitureCatalogue::Load({empty}); }).find(empty.string()),
            std::string::npos);
  EXPECT_NE(ErrorMessage([&] { FurnitureCatalogue::Load({dir.path()}); }).find(dir.path().string()),
            std::string::npos);
}

TEST(FurnitureCatalogueTest, ZipWithoutPropertiesThrowsNamingIt) {
  TempDir dir;
  const std::filesystem::path path = dir / "no-properties.sh3f";
  WriteZip(path, {{"readme.txt", "hello"}, {"models/a.obj", "v 0 0 0\n"}});
  const std::string message = ErrorMessage([&] { FurnitureCatalogue::Load({path}); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("PluginFurnitureCatalog.properties"), std::string::npos) << message;
}

TEST(FurnitureCatalogueTest, BadMaxTextureSizeThrows) {
  EXPECT_NE(ErrorMessage([] { FurnitureCatalogue::Load({}, 0); }).find("max_texture_size"),
            std::string::npos);
  EXPECT_TRUE(FurnitureCatalogue::Load({}).empty());
}

TEST_F(SyntheticCatalogueTest, PropertiesAreParsedWithEscapesAndSkipsEntriesWithoutModelOrSize) {
  // Entries 5 (no depth / height) and 6 (not an OBJ) are skipped.
  std::vector<std::string> ids;
  for (const CatalogueEntry& e : catalogue_.entries()) ids.push_back(e.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"Test#box", "Test#tetra", "Test#missing", "Test#garbage",
                                           "Test#octa", "Test#flat", "Test#empty"}));
  const CatalogueEntry& box = Entry("Test#box");
  EXPECT_EQ(box.name, "Caf\xc3\xa9 : box");
  EXPECT_EQ(box.category, "Living room");
  EXPECT_EQ(box.creator, "Someone");
  EXPECT_EQ(box.license, "Test license");
  EXPECT_EQ(box.catalogue, path_);
  EXPECT_EQ(box.model_path, "models/box/box.obj");
  EXPECT_TRUE(box.size_m.isApprox(Eigen::Vector3f(0.1f, 0.3f, 0.2f)));
  EXPECT_FLOAT_EQ(box.elevation_m, 0.05f);
  EXPECT_FLOAT_EQ(box.drop_on_top_m, 0.25f);
  EXPECT_FALSE(box.door_or_window);
  EXPECT_FALSE(box.staircase);
  EXPECT_FALSE(box.light);
  Eigen::Matrix3f rotation;
  rotation << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  EXPECT_TRUE(box.model_rotation.isApprox(rotation)) << box.model_rotation;
  EXPECT_EQ(box.label, 6);  // Under 0.35 m: an object.

  const CatalogueEntry& tetra = Entry("Test#tetra");
  EXPECT_EQ(tetra.name, "Th\xc3\xa9 table");  // ISO 8859-1 byte and a continuation line.
  EXPECT_TRUE(tetra.door_or_window);
  EXPECT_FLOAT_EQ(tetra.drop_on_top_m, -1.0f);
  EXPECT_EQ(Entry("Test#missing").name, "Missing model");  // Spaces and ':' as separator.
  const CatalogueEntry& octa = Entry("Test#octa");
  EXPECT_TRUE(octa.staircase);
  EXPECT_TRUE(octa.light);
  EXPECT_EQ(octa.label, 10);
  EXPECT_EQ(Entry("Test#flat").label, 1);
  EXPECT_EQ(catalogue_.WithLabel(10), std::vector<int>{Index("Test#octa")});
  EXPECT_EQ(catalogue_.InCategory("Kitchen"), std::vector<int>{Index("Test#tetra")});
}

TEST_F(SyntheticCatalogueTest, RotatedBoxIsScaledToItsSizeWithTransformedNormals) {
  const ModelMesh& mesh = catalogue_.Mesh(Index("Test#box"));
  ExpectValidMesh(mesh, Eigen::Vector3f(0.1f, 0.3f, 0.2f), 16, "box");
  EXPECT_EQ(mesh.num_triangles(), 12u);
  EXPECT_EQ(mesh.positions.size(), 24u);  // 6 faces x 4 corners (normals differ).
  ASSERT_EQ(mesh.materials.size(), 1u);
  EXPECT_EQ(mesh.materials[0].name, "wood");
  EXPECT_NEAR(mesh.materials[0].diffuse.y(), SrgbToLinear(0.4f), 1e-6f);
  // Flat faces: each vertex normal is the geometric normal of its triangles, outward. The face
  // with OBJ normal +x (at x = 2, the far end of the 2-unit side) is turned to -z.
  const Eigen::Vector3f centre(0.0f, 0.15f, 0.0f);
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[3 * t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[3 * t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[3 * t + 2]];
    const Eigen::Vector3f n = mesh.normals[mesh.indices[3 * t]];
    EXPECT_GT(std::abs(n.dot((b - a).cross(c - a).normalized())), 0.9999f) << t;
    EXPECT_GT(n.dot((a + b + c) / 3.0f - centre), 0.0f) << "outward, triangle " << t;
  }
  int minus_z = 0;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    if (mesh.normals[v].isApprox(Eigen::Vector3f(0, 0, -1), 1e-5f)) {
      ++minus_z;
      EXPECT_NEAR(mesh.positions[v].z(), -0.1f, 1e-6f);
    }
  }
  EXPECT_EQ(minus_z, 4);
}

TEST_F(SyntheticCatalogueTest, FlatShadedTetrahedronHasMaterialsTexturesAndNormals) {
  const ModelMesh& mesh = catalogue_.Mesh(Index("Test#tetra"));
  ExpectValidMesh(mesh, Entry("Test#tetra").size_m, 16, "tetra");
  ASSERT_EQ(mesh.num_triangles(), 9u);
  EXPECT_EQ(mesh.positions.size(), 27u);  // No normals, no smoothing: one vertex per corner.
  // Normals follow the non-uniform scale and rotation: they match the scaled faces.
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[3 * t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[3 * t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[3 * t + 2]];
    const Eigen::Vector3f face = (b - a).cross(c - a).normalized();
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(mesh.normals[mesh.indices[3 * t + k]].dot(face), 0.9999f) << t;
    }
  }
  // The materials used, in the order of first use; the face before any usemtl gets the default.
  std::vector<std::string> names;
  for (const int m : mesh.triangle_material) names.push_back(mesh.materials[m].name);
  EXPECT_EQ(names, (std::vector<std::string>{"default", "plain", "glass", "textured",
                                             "textured_again", "windows_path", "missing_texture",
                                             "broken_texture", "emissive"}));
  EXPECT_EQ(mesh.materials.size(), 9u);
  auto material = [&](int triangle) -> const ModelMaterial& {
    return mesh.materials[mesh.triangle_material[triangle]];
  };
  const ModelMaterial& plain = material(1);
  EXPECT_NEAR(plain.diffuse.x(), SrgbToLinear(0.5f), 1e-6f);
  EXPECT_NEAR(plain.diffuse.y(), SrgbToLinear(0.25f), 1e-6f);
  EXPECT_NEAR(plain.diffuse.z(), 1.0f, 1e-6f);
  EXPECT_NEAR(plain.specular.x(), SrgbToLinear(0.5f), 1e-6f);
  EXPECT_FLOAT_EQ(plain.shininess, 40.0f);
  EXPECT_FLOAT_EQ(plain.opacity, 1.0f);
  EXPECT_EQ(plain.texture, -1);
  EXPECT_NEAR(material(2).opacity, 0.25f, 1e-6f);  // Tr 0.75.
  // One texture per path: "textured" and "textured_again" share it; the Windows path is found
  // by its file name in the OBJ's folder; missing and undecodable textures keep the colour.
  ASSERT_EQ(mesh.textures.size(), 2u);
  EXPECT_GE(material(3).texture, 0);
  EXPECT_EQ(material(4).texture, material(3).texture);
  EXPECT_GE(material(5).texture, 0);
  EXPECT_NE(material(5).texture, material(3).texture);
  EXPECT_EQ(material(6).texture, -1);
  EXPECT_EQ(material(7).texture, -1);
  EXPECT_TRUE(material(8).emission.isApprox(Eigen::Vector3f(1.0f, SrgbToLinear(0.5f), 0.0f)));
  // 100 x 40 downsampled to at most 16: 16 x 6, orange (RGB order, linear).
  const ImageF& orange = mesh.textures[material(3).texture];
  EXPECT_EQ(orange.width(), 16);
  EXPECT_EQ(orange.height(), 6);
  EXPECT_NEAR(orange.at(3, 2, 0), 1.0f, 1e-5f);
  EXPECT_NEAR(orange.at(3, 2, 1), SrgbToLinear(128.0f / 255.0f), 1e-5f);
  EXPECT_NEAR(orange.at(3, 2, 2), 0.0f, 1e-5f);
  const ImageF& green = mesh.textures[material(5).texture];
  EXPECT_EQ(green.width(), 8);  // Small enough: kept as is.
  EXPECT_NEAR(green.at(0, 0, 1), 1.0f, 1e-6f);
  EXPECT_NEAR(green.at(0, 0, 0), 0.0f, 1e-6f);
}

TEST_F(SyntheticCatalogueTest, SmoothingGroupGivesSharedSmoothNormals) {
  const ModelMesh& mesh = catalogue_.Mesh(Index("Test#octa"));
  ExpectValidMesh(mesh, Eigen::Vector3f(1.0f, 1.0f, 1.0f), 16, "octa");
  EXPECT_EQ(mesh.num_triangles(), 8u);
  EXPECT_EQ(mesh.positions.size(), 6u);
  const Eigen::Vector3f centre(0.0f, 0.5f, 0.0f);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    EXPECT_TRUE(mesh.normals[v].isApprox((mesh.positions[v] - centre).normalized(), 1e-5f))
        << mesh.positions[v].transpose() << " -> " << mesh.normals[v].transpose();
  }
  ASSERT_EQ(mesh.materials.size(), 1u);  // No MTL: the default material.
  EXPECT_EQ(mesh.materials[0].texture, -1);
}

TEST_F(SyntheticCatalogueTest, FlatModelStaysFlatWithoutNaNs) {
  const ModelMesh& mesh = catalogue_.Mesh(Index("Test#flat"));
  ExpectValidMesh(mesh, Entry("Test#flat").size_m, 16, "flat");
  EXPECT_EQ(mesh.num_triangles(), 2u);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    EXPECT_FLOAT_EQ(mesh.positions[v].y(), 0.0f);
    EXPECT_NEAR(std::abs(mesh.normals[v].y()), 1.0f, 1e-6f);
  }
}

TEST_F(SyntheticCatalogueTest, MissingEmptyOrCorruptModelsThrowNamingThem) {
  const std::string missing = ErrorMessage([&] { catalogue_.Mesh(Index("Test#missing")); });
  EXPECT_NE(missing.find("models/missing/missing.obj"), std::string::npos) << missing;
  EXPECT_NE(missing.find(path_.string()), std::string::npos) << missing;
  const std::string empty = ErrorMessage([&] { catalogue_.Mesh(Index("Test#empty")); });
  EXPECT_NE(empty.find("models/empty/empty.obj"), std::string::npos) << empty;
  EXPECT_NE(empty.find("no triangles"), std::string::npos) << empty;
  const std::string garbage = ErrorMessage([&] { catalogue_.Mesh(Index("Test#garbage")); });
  EXPECT_NE(garbage.find("models/garbage/garbage.obj"), std::string::npos) << garbage;
  // Failures are not cached as successes, and other models still load.
  EXPECT_FALSE(ErrorMessage([&] { catalogue_.Mesh(Index("Test#missing")); }).empty());
  EXPECT_EQ(catalogue_.Mesh(Index("Test#octa")).num_triangles(), 8u);
}

TEST(FurnitureCatalogueTest, MalformedObjFilesThrowOrLoadButNeverCrash) {
  TempDir dir;
  const std::filesystem::path path = dir / "bad.sh3f";
  const std::vector<std::string> objs = {
      "f 1 2 3\n",                                    // No vertices.
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -5 -6 -7\n",      // Relative indices out of range.
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999\n",  // Index out of range.
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",         // Index 0.
      "v nan nan nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",   // Not a number.
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvt 5\nf 1/1/1 2/9/9 3/-4/-8\n",
      "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n",  // A single point.
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 2\nf 1 2 3 4 5 6 7\n",
      "mtllib ../../../../etc/passwd\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n",
      std::string("v 0 0 0\0v 1 1 1\nf 1 1 1\n", 24),
  };
  std::map<std::string, std::string> files;
  std::string properties = "license=none\n";
  for (size_t i = 0; i < objs.size(); ++i) {
    const std::string n = std::to_string(i + 1);
    files["m" + n + "/m.obj"] = objs[i];
    properties += "id#" + n + "=bad#" + n + "\nname#" + n + "=Bad\ncategory#" + n +
                  "=Miscellaneous\nmodel#" + n + "=/m" + n + "/m.obj\nwidth#" + n + "=10\ndepth#" +
                  n + "=20\nheight#" + n + "=30\n";
  }
  files["PluginFurnitureCatalog.properties"] = properties;
  WriteZip(path, files);
  const FurnitureCatalogue catalogue = FurnitureCatalogue::Load({path}, 16);
  ASSERT_EQ(catalogue.entries().size(), objs.size());
  for (size_t i = 0; i < objs.size(); ++i) {
    try {
      const ModelMesh& mesh = catalogue.Mesh(static_cast<int>(i));
      ExpectValidMesh(mesh, catalogue.entries()[i].size_m, 16,
                      "malformed OBJ " + std::to_string(i + 1));
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("m" + std::to_string(i + 1) + "/m.obj"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST_F(SyntheticCatalogueTest, ConcurrentMeshCallsShareOneCachedMesh) {
  const std::vector<int> models = {Index("Test#box"), Index("Test#tetra"), Index("Test#octa"),
                                   Index("Test#flat")};
  constexpr int kThreads = 4;
  std::vector<std::vector<const ModelMesh*>> seen(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 3; ++round) {
        for (size_t k = 0; k < models.size(); ++k) {
          const int index = models[(k + static_cast<size_t>(t)) % models.size()];
          seen[t].push_back(&catalogue_.Mesh(index));
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  std::set<const ModelMesh*> distinct;
  for (const auto& s : seen) distinct.insert(s.begin(), s.end());
  EXPECT_EQ(distinct.size(), models.size());
}

TEST_F(SyntheticCatalogueTest, LoadSortsFilesAndMovesKeepMeshes) {
  const std::filesystem::path second = dir_ / "a-first.sh3f";
  WriteTestCatalogue(second);
  FurnitureCatalogue both = FurnitureCatalogue::Load({path_, second});
  ASSERT_EQ(both.entries().size(), 2 * catalogue_.entries().size());
  EXPECT_EQ(both.entries().front().catalogue, second);
  EXPECT_EQ(both.entries().back().catalogue, path_);
  const ModelMesh* mesh = &both.Mesh(FindId(both, "Test#box"));
  FurnitureCatalogue moved = std::move(both);
  EXPECT_EQ(&moved.Mesh(FindId(moved, "Test#box")), mesh);
}

}  // namespace
}  // namespace eyelevel
