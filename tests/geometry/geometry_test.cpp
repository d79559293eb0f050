#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "binpick/module/spec/crs.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/mesh.h"
#include "binpick/geometry/point_cloud.h"

namespace binpick::geometry {
namespace {

// ctest runs every test as its own process, in parallel: files carry the test's name.
std::string Temp(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "/geom_" + info->name() + "_" + name;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const GeometryError& e) {
    return e.what();
  }
  return "(no error)";
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

const std::string kPart = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_04.stl";

// A unit cube (side 2, centred) exported through assimp's own exporter in several formats, so
// the loader is tested on files it did not write itself.
std::string ExportCube(const std::string& format, const std::string& extension) {
  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene.mNumMaterials = 1;
  scene.mMeshes = new aiMesh*[1]{new aiMesh()};
  scene.mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mRootNode->mNumMeshes = 1;
  aiMesh* mesh = scene.mMeshes[0];
  mesh->mMaterialIndex = 0;
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  mesh->mNumVertices = 8;
  mesh->mVertices = new aiVector3D[8];
  for (int i = 0; i < 8; ++i) {
    mesh->mVertices[i] = aiVector3D((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
  }
  const unsigned faces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  mesh->mNumFaces = 12;
  mesh->mFaces = new aiFace[12];
  for (int f = 0; f < 12; ++f) {
    mesh->mFaces[f].mNumIndices = 3;
    mesh->mFaces[f].mIndices = new unsigned[3]{faces[f][0], faces[f][1], faces[f][2]};
  }
  const std::string path = Temp("cube." + extension);
  Assimp::Exporter exporter;
  EXPECT_EQ(exporter.Export(&scene, format, path), AI_SUCCESS) << exporter.GetErrorString();
  return path;
}

TEST(Mesh, LoadsStlPlyObjDaeInTheDeclaredUnit) {
  for (const auto& [format, ext] : std::vector<std::pair<std::string, std::string>>{
           {"stl", "stl"}, {"ply", "ply"}, {"obj", "obj"}, {"collada", "dae"}}) {
    SCOPED_TRACE(format);
    const TriangleMesh mm = LoadMesh(ExportCube(format, ext), LengthUnit::kMillimetre);
    EXPECT_EQ(mm.triangles.size(), 12u);
    EXPECT_EQ(mm.vertices.size(), 8u) << "identical vertices are welded";
    EXPECT_NEAR(mm.BoundingBox().sizes().x(), 0.002, 1e-12);
    EXPECT_NEAR(mm.SurfaceArea(), 24e-6, 1e-15);
    EXPECT_NEAR(mm.Diameter(), 2e-3 * std::sqrt(3.0), 1e-12);
    const TriangleMesh m = LoadMesh(ExportCube(format, ext), LengthUnit::kMetre);
    EXPECT_NEAR(m.BoundingBox().sizes().x(), 2.0, 1e-12);
  }
}

TEST(Mesh, TlessPartDiameterMatchesBruteForce) {
  const TriangleMesh mesh = LoadMesh(kPart, LengthUnit::kMillimetre);
  double brute = 0;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (std::size_t j = i + 1; j < mesh.vertices.size(); ++j) {
      brute = std::max(brute, (mesh.vertices[i] - mesh.vertices[j]).norm());
    }
  }
  EXPECT_DOUBLE_EQ(mesh.Diameter(), brute);
  EXPECT_GT(brute, 0.05);  // obj_04 is about 80 mm long.
  EXPECT_LT(brute, 0.1);
}

TEST(Mesh, BadFilesNameTheFileAndTheProblem) {
  EXPECT_EQ(ErrorOf([] { LoadMesh("/nonexistent/part.stl", LengthUnit::kMetre); }),
            "/nonexistent/part.stl: cannot open file");
  const std::string garbage = Temp("garbage.stl");
  WriteText(garbage, "this is not a mesh");
  EXPECT_EQ(ErrorOf([&] { LoadMesh(garbage, LengthUnit::kMetre); }).rfind(garbage + ": not a readable mesh", 0), 0u);
  EXPECT_EQ(ErrorOf([] { ParseLengthUnit("inch"); }), "unknown length unit \"inch\" (expected mm or m)");
}

TEST(Mesh, SurfaceSamplesLieOnTheSurfaceAndAreUniform) {
  const TriangleMesh cube = LoadMesh(ExportCube("stl", "stl"), LengthUnit::kMetre);
  const PointCloud samples = SampleSurface(cube, 60000, 7);
  ASSERT_EQ(samples.size(), 60000u);
  int top = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3f& p = samples.points[i];
    EXPECT_NEAR(p.cwiseAbs().maxCoeff(), 1.0f, 1e-5f);  // On a face of the cube.
    EXPECT_NEAR(samples.normals[i].norm(), 1.0f, 1e-5f);
    top += p.z() > 0.99999f;
  }
  // One face of six; the binomial sigma is about 91 samples, so 5 sigma is 460.
  EXPECT_NEAR(top, 10000, 460);
  EXPECT_EQ(SampleSurface(cube, 10, 3).points, SampleSurface(cube, 10, 3).points);
}

PointCloud RandomCloud(std::size_t n, bool normals, bool labels) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p(u(rng), u(rng), u(rng));
    const Eigen::Vector3f nrm = Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized();
    const std::int32_t label = static_cast<std::int32_t>(i % 7) - 1;
    c.Add(p, normals ? &nrm : nullptr, labels ? &label : nullptr);
  }
  return c;
}

TEST(CloudIo, EveryFormatRoundTripsExactly) {
  const PointCloud cloud = RandomCloud(1000, true, true);
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> writers = {
      {"a.pcd", [&](const std::string& p) { WritePcd(p, cloud, PcdFormat::kAscii); }},
      {"b.pcd", [&](const std::string& p) { WritePcd(p, cloud, PcdFormat::kBinary); }},
      {"c.pcd", [&](const std::string& p) { WritePcd(p, cloud, PcdFormat::kBinaryCompressed); }},
      {"a.ply", [&](const std::string& p) { WritePly(p, cloud, PlyFormat::kAscii); }},
      {"b.ply", [&](const std::string& p) { WritePly(p, cloud, PlyFormat::kBinaryLittleEndian); }}};
  for (const auto& [name, write] : writers) {
    SCOPED_TRACE(name);
    const std::string path = Temp(name);
    write(path);
    const PointCloud back = ReadCloud(path);
    EXPECT_EQ(back.points, cloud.points);
    EXPECT_EQ(back.normals, cloud.normals);
    EXPECT_EQ(back.labels, cloud.labels);
  }
}

TEST(CloudIo, PclReadsOursAndWeReadPcls) {
  const PointCloud cloud = RandomCloud(500, false, false);
  for (PcdFormat f : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    const std::string ours = Temp("ours.pcd");
    WritePcd(ours, cloud, f);
    pcl::PointCloud<pcl::PointXYZ> pcl_cloud;
    ASSERT_EQ(pcl::io::loadPCDFile(ours, pcl_cloud), 0);
    ASSERT_EQ(pcl_cloud.size(), cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      EXPECT_EQ(pcl_cloud[i].getVector3fMap(), cloud.points[i]);
    }
  }
  pcl::PointCloud<pcl::PointNormal> theirs;
  for (int i = 0; i < 300; ++i) {
    pcl::PointNormal p;
    p.x = 0.01f * i;
    p.y = -0.02f * i;
    p.z = 1.0f;
    p.normal_x = 0;
    p.normal_y = 0;
    p.normal_z = 1;
    p.curvature = 0.5f;
    theirs.push_back(p);
  }
  const std::string path = Temp("theirs.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(path, theirs), 0);
  const PointCloud back = ReadPcd(path);
  ASSERT_EQ(back.size(), 300u);
  ASSERT_TRUE(back.has_normals());
  EXPECT_EQ(back.points[299], theirs[299].getVector3fMap());
  EXPECT_EQ(back.normals[5], Eigen::Vector3f(0, 0, 1));
}

TEST(CloudIo, PlyNormalsUnderPclsNamesAreRead) {
  pcl::PointCloud<pcl::PointNormal> theirs;
  for (int i = 0; i < 50; ++i) {
    pcl::PointNormal p;
    p.x = 0.01f * i;
    p.y = 0.02f;
    p.z = 0.9f;
    p.normal_x = 0;
    p.normal_y = -1;
    p.normal_z = 0;
    p.curvature = 0;
    theirs.push_back(p);
  }
  for (const bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    const std::string path = Temp(binary ? "pcl_b.ply" : "pcl_a.ply");
    ASSERT_EQ(binary ? pcl::io::savePLYFileBinary(path, theirs) : pcl::io::savePLYFileASCII(path, theirs), 0);
    const PointCloud back = ReadPly(path);
    ASSERT_EQ(back.size(), 50u);
    ASSERT_TRUE(back.has_normals());  // PCL writes normal_x/y/z, not nx/ny/nz.
    EXPECT_EQ(back.normals[7], Eigen::Vector3f(0, -1, 0));
    EXPECT_EQ(back.points[49], theirs[49].getVector3fMap());
  }
}

TEST(CloudIo, ThePcdViewpointIsTheSensorsPose) {
  pcl::PointCloud<pcl::PointXYZ> theirs;
  for (int i = 0; i < 20; ++i) theirs.push_back(pcl::PointXYZ(0.01f * i, 0.0f, 1.0f));
  theirs.sensor_origin_ = Eigen::Vector4f(0.1f, -0.2f, 0.3f, 0.0f);
  theirs.sensor_orientation_ = Eigen::Quaternionf(Eigen::AngleAxisf(0.5f, Eigen::Vector3f::UnitZ()));
  const std::string path = Temp("viewpoint.pcd");
  ASSERT_EQ(pcl::io::savePCDFileASCII(path, theirs), 0);
  const PointCloud back = ReadPcd(path);
  EXPECT_TRUE(back.X_CS.translation().isApprox(Eigen::Vector3d(0.1, -0.2, 0.3), 1e-6));
  EXPECT_TRUE(back.X_CS.linear().isApprox(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-6));
  // Ours writes it back; in the sensor's frame a point is X_CS^-1 of where the file has it.
  const std::string ours = Temp("viewpoint_ours.pcd");
  WritePcd(ours, back, PcdFormat::kBinary);
  const PointCloud again = ReadPcd(ours);
  EXPECT_TRUE(again.X_CS.isApprox(back.X_CS, 1e-12));
  const PointCloud in_sensor = InSensorFrame(again);
  EXPECT_TRUE(in_sensor.X_CS.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(in_sensor.points[5].cast<double>().isApprox(back.X_CS.inverse() * back.points[5].cast<double>(), 1e-6));
  EXPECT_EQ(InSensorFrame(RandomCloud(10, false, false)).points, RandomCloud(10, false, false).points);
  // Bad viewpoints are refused with the line's problem.
  const auto with_viewpoint = [&](const std::string& line) {
    const std::string bad = Temp("bad_viewpoint.pcd");
    std::ofstream(bad) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                       << line << "\nPOINTS 1\nDATA ascii\n0 0 1\n";
    return ErrorOf([&] { (void)ReadPcd(bad); });
  };
  EXPECT_NE(with_viewpoint("VIEWPOINT 0 0 0 1 0 0").find("VIEWPOINT needs 7 numbers"), std::string::npos);
  EXPECT_NE(with_viewpoint("VIEWPOINT 0 0 nan 1 0 0 0").find("VIEWPOINT value 3 is not a finite number"), std::string::npos);
  EXPECT_NE(with_viewpoint("VIEWPOINT 0 0 0 0 0 0 0").find("VIEWPOINT quaternion is zero"), std::string::npos);
  EXPECT_EQ(with_viewpoint("VIEWPOINT 0 0 0 2 0 0 0"), "(no error)");  // Not unit: normalised.
}

TEST(CloudIo, OrganisedCloudKeepsNanAndShape) {
  PointCloud c;
  c.width = 3;
  c.height = 2;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.points = {{0, 0, 1}, {nan, nan, nan}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}, {nan, nan, nan}};
  const std::string path = Temp("organised.pcd");
  WritePcd(path, c, PcdFormat::kBinary);
  const PointCloud back = ReadPcd(path);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  EXPECT_TRUE(back.points[1].hasNaN());
  const PointCloud dropped = ReadPcd(path, NanPolicy::kDrop);
  EXPECT_EQ(dropped.size(), 4u);
  EXPECT_FALSE(dropped.organised());
  EXPECT_NE(ErrorOf([&] { ReadPcd(path, NanPolicy::kError); }).find("point 1 has a NaN coordinate"),
            std::string::npos);
}

TEST(GeometryError, SaysWhetherAFileOrAnArgumentIsAtFault) {
  EXPECT_EQ(GeometryError("part.stl", "mesh has no triangles").kind(), GeometryError::Kind::kFile);
  EXPECT_STREQ(GeometryError("part.stl", "mesh has no triangles").what(), "part.stl: mesh has no triangles");
  EXPECT_EQ(GeometryError("", "walking speed must be positive").kind(), GeometryError::Kind::kArgument);
  EXPECT_EQ(GeometryError("intrinsics: fx must be positive").kind(), GeometryError::Kind::kArgument);
  // What the readers throw is about the file; what the algorithms refuse is about the argument.
  try {
    (void)LoadMesh("/nonexistent/part.stl", LengthUnit::kMillimetre);
    ADD_FAILURE() << "read a file that is not there";
  } catch (const GeometryError& e) {
    EXPECT_EQ(e.kind(), GeometryError::Kind::kFile) << e.what();
  }
  try {
    PinholeIntrinsics K;
    K.fx = -1;
    K.Validate();
    ADD_FAILURE() << "took a negative focal length";
  } catch (const GeometryError& e) {
    EXPECT_EQ(e.kind(), GeometryError::Kind::kArgument) << e.what();
  }
}

TEST(CloudIo, AMillimetreCloudComesInMetres) {
  PointCloud c;
  c.width = 2;
  c.height = 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.points = {{10, -20, 500}, {nan, nan, nan}};
  c.normals = {{0, 0, -1}, {0, 0, -1}};
  c.X_CS = Eigen::Translation3d(0, 0, 800) * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX());
  const PointCloud m = InMetres(c, LengthUnit::kMillimetre);
  EXPECT_FLOAT_EQ(m.points[0].x(), 0.010f);
  EXPECT_FLOAT_EQ(m.points[0].y(), -0.020f);
  EXPECT_FLOAT_EQ(m.points[0].z(), 0.500f);
  EXPECT_TRUE(m.points[1].hasNaN());
  EXPECT_EQ(m.normals[0], c.normals[0]);
  EXPECT_NEAR(m.X_CS.translation().z(), 0.8, 1e-12);
  EXPECT_TRUE(m.X_CS.linear().isApprox(c.X_CS.linear()));
  EXPECT_EQ(m.width, 2);
  // Metres stay as they are.
  EXPECT_EQ(InMetres(c, LengthUnit::kMetre).points[0], c.points[0]);
}

TEST(CloudIo, BadFilesGiveClearErrors) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";
  const std::string p = Temp("bad.pcd");
  WriteText(p, header + "DATA ascii\n1 2 3\n4 5\n");
  EXPECT_EQ(ErrorOf([&] { ReadPcd(p); }), p + ": truncated: header says 2 points, data holds 1");
  WriteText(p, header + "DATA binary\n" + std::string(12, '\0'));
  EXPECT_EQ(ErrorOf([&] { ReadPcd(p); }),
            p + ": truncated: expected 24 bytes of point data, found 12");
  WriteText(p, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_EQ(ErrorOf([&] { ReadPcd(p); }), p + ": header: FIELDS has 3 names but SIZE has 2 and TYPE 3");
  WriteText(p, header + "DATA ascii\n1 2 3\nnan 5 6\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("point 1 has a NaN coordinate"), std::string::npos);
  WriteText(p, header + "DATA ascii\n1 2 3\ninf 5 6\n");
  EXPECT_EQ(ErrorOf([&] { ReadPcd(p); }), p + ": point 1 has an infinite coordinate");
  WriteText(p, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nPOINTS 0\nDATA ascii\n");
  EXPECT_EQ(ErrorOf([&] { ReadPcd(p); }), p + ": cloud has no points");
  WriteText(p, header + "DATA lzma\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("unknown DATA format \"lzma\""), std::string::npos);
  WriteText(p, "hello\n");
  EXPECT_EQ(ErrorOf([&] { ReadPcd(p); }), p + ": header: unexpected line \"hello\"");
  const std::string ply = Temp("bad.ply");
  WriteText(ply, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n0 0 0\n1 1 1\n");
  EXPECT_EQ(ErrorOf([&] { ReadPly(ply); }), ply + ": truncated: element vertex 2 of 3 is missing");
  WriteText(ply, "solid x\n");
  EXPECT_EQ(ErrorOf([&] { ReadPly(ply); }), ply + ": header: first line is not \"ply\"");
  EXPECT_EQ(ErrorOf([] { ReadCloud("/tmp/cloud.xyz"); }),
            "/tmp/cloud.xyz: unknown cloud file type (expected .pcd or .ply)");
  EXPECT_EQ(ErrorOf([] { ReadCloud("/nonexistent/c.pcd"); }), "/nonexistent/c.pcd: cannot open file");
}

TEST(CloudIo, ReadsTheFacesOfABinaryPlyMeshAsPoints) {
  // A binary PLY with a face element after the vertices: the faces are skipped.
  const TriangleMesh cube = LoadMesh(ExportCube("plyb", "ply"), LengthUnit::kMetre);
  EXPECT_EQ(cube.triangles.size(), 12u);
  const PointCloud points = ReadPly(Temp("cube.ply"));
  EXPECT_GE(points.size(), 8u);
}

TEST(DepthImage, CloudRoundTripReprojectsWithinAHundredthOfAPixel) {
  const PinholeIntrinsics K{640, 480, 525.0, 530.0, 319.5, 239.5};
  DepthImage depth(640, 480);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> z(0.4f, 2.5f);
  for (auto& d : depth.depth) d = z(rng);
  depth.at(10, 10) = 0.0f;  // No measurement.
  const PointCloud cloud = DepthToCloud(depth, K);
  ASSERT_TRUE(cloud.organised());
  EXPECT_TRUE(cloud.points[10 * 640 + 10].hasNaN());
  double worst = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const auto& p = cloud.points[static_cast<std::size_t>(v) * 640 + u];
      if (p.hasNaN()) continue;
      const Eigen::Vector2d uv = K.Project(p.cast<double>());
      worst = std::max(worst, (uv - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst, 0.01);
  const DepthImage back = CloudToDepth(cloud, K);
  EXPECT_EQ(back.depth, depth.depth);
  EXPECT_NE(ErrorOf([&] { DepthToCloud(DepthImage(10, 10), K); }).find("depth image is 10x10"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { PinholeIntrinsics{640, 480, 0, 1, 0, 0}.Validate(); }).find("fx must be positive"),
            std::string::npos);
}

TEST(DepthImage, IntrinsicsAreRecoveredFromAnOrganisedCloud) {
  const PinholeIntrinsics K{640, 480, 525.0, 530.0, 319.5, 241.0};
  DepthImage depth(640, 480);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> z(0.4f, 2.5f);
  for (auto& d : depth.depth) d = z(rng);
  const DepthView view = DepthViewOfCloud(DepthToCloud(depth, K));
  EXPECT_NEAR(view.K.fx, K.fx, 1e-3);
  EXPECT_NEAR(view.K.fy, K.fy, 1e-3);
  EXPECT_NEAR(view.K.cx, K.cx, 1e-3);
  EXPECT_NEAR(view.K.cy, K.cy, 1e-3);
  EXPECT_LT(view.rms_px, 1e-3);
  EXPECT_EQ(view.depth.depth, depth.depth);
  // Not a camera's cloud: organised, but its points are not where a pinhole would see them.
  PointCloud shuffled = DepthToCloud(depth, K);
  std::shuffle(shuffled.points.begin(), shuffled.points.end(), rng);
  EXPECT_NE(ErrorOf([&] { DepthViewOfCloud(shuffled); }).find("does not fit a pinhole camera"), std::string::npos);
  // Nothing in front of the sensor.
  PointCloud behind;
  for (int i = 0; i < 20; ++i) behind.Add(Eigen::Vector3f(0.01f * i, 0, -1));
  EXPECT_NE(ErrorOf([&] { DepthViewOfCloud(behind); }).find("fewer than 10 points in front"), std::string::npos);
}

TEST(DepthImage, UnorganisedCloudGetsAVirtualCameraThatSeesEveryPoint) {
  PointCloud cloud;
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 100; ++j) cloud.Add(Eigen::Vector3f(-0.1f + 0.002f * i, -0.05f + 0.001f * j, 0.8f + 0.001f * i));
  }
  const DepthView view = DepthViewOfCloud(cloud, 1280);
  EXPECT_LE(view.K.width, 1282);
  // Most points land on their own pixel (about one point per pixel), every one inside the image.
  EXPECT_GT(view.depth.CountValid(), cloud.size() / 3);
  for (const auto& p : cloud.points) {
    const Eigen::Vector2d uv = view.K.Project(p.cast<double>());
    EXPECT_TRUE(uv.x() >= 0 && uv.y() >= 0 && uv.x() < view.K.width && uv.y() < view.K.height);
  }
}

TEST(Crop, KeepsPointsInsideTheAreaInItsFrame) {
  PointCloud c;
  for (int i = 0; i < 10; ++i) c.Add(Eigen::Vector3f(0.1f * i, 0, 1));
  spec::Area3D area;
  area.start = {};
  area.start.position = {0.25, -1, -1};
  area.end.position = {0.55, 1, 1};
  EXPECT_EQ(CropToArea(c, area).size(), 3u);  // 0.3, 0.4, 0.5
  // The same area in a frame F where the cloud's frame C sits 0.2 m further along x.
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();
  X_FC.translation().x() = 0.2;
  const PointCloud shifted = CropToArea(c, area, X_FC);
  ASSERT_EQ(shifted.size(), 3u);  // 0.1, 0.2, 0.3 in C are 0.3, 0.4, 0.5 in F.
  EXPECT_FLOAT_EQ(shifted.points[0].x(), 0.1f);
  spec::Area3D inverted = area;
  std::swap(inverted.start, inverted.end);
  EXPECT_THROW(CropToArea(c, inverted), spec::SpecError);
}

}  // namespace
}  // namespace binpick::geometry
