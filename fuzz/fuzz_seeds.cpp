#include "fuzz_seeds.hpp"

#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <rosbag/view.h>

#include "semesh/io/rosbag/bag_messages.hpp"
#include "fuzz_targets.hpp"
#include "semesh/host/map_io.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/sim/simulator.hpp"

namespace semesh::fuzz {

namespace {

namespace fs = boost::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::size_t writeSeedCorpus(const std::string& dir, const std::string& source_dir) {
  std::size_t written = 0;
  auto seed = [&](const std::string& target, const std::string& name, const std::string& bytes) {
    fs::create_directories(fs::path(dir) / target);
    std::ofstream((fs::path(dir) / target / name).string(), std::ios::binary) << bytes;
    ++written;
  };
  // A third of a second of the hall: 16 x 64 LiDAR, one 64 x 48 camera (the size the
  // coco_panoptic target expects), raw images.
  const fs::path rec = fs::path(dir) / "_recording";
  sim::SimOptions o;
  o.out_dir = rec.string();
  o.seed = 11;
  o.duration_s = 0.35;
  o.lidar.beams = 16;
  o.lidar.columns = 64;
  o.camera.width = 64;
  o.camera.height = 48;
  o.camera.fx = o.camera.fy = 40;
  o.camera.cx = 32;
  o.camera.cy = 24;
  o.image_format = "raw";
  o.gt_points_per_m2 = 5;
  sim::runSimulation(o);

  for (const char* sub : {"configs", "configs/ablations"})
    for (fs::directory_iterator it(fs::path(source_dir) / sub), end; it != end; ++it)
      if (it->path().extension() == ".yaml") seed("pipeline_yaml", it->path().filename().string(), slurp(it->path()));
  seed("calibration", "camchain.yaml", std::string(1, '\0') + slurp(rec / "camchain.yaml"));
  seed("calibration", "lidar_imu.yaml", std::string(1, '\1') + slurp(rec / "lidar_imu.yaml"));

  rosbag::Bag bag((rec / "recording.bag").string(), rosbag::bagmode::Read);
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{sim::kLidarTopic}));
  int clouds = 0;
  std::vector<Eigen::Vector3f> first_points;
  for (const rosbag::MessageInstance& m : view) {
    const auto msg = m.instantiate<sensor_msgs::PointCloud2>();
    if (!msg) continue;
    const PointCloud2View v = rosio::viewOf(*msg, sim::kLidarTopic);
    seed("pointcloud2", "ouster_" + std::to_string(clouds) + ".bin", encodePointCloud2(v));
    if (clouds == 0) {
      DecodeStats stats;
      const LidarScan scan = decodePointCloud2(v, DecodeOptions{}, stats);
      for (const auto& p : scan.cloud->points) first_points.emplace_back(p.x, p.y, p.z);
    }
    if (++clouds == 2) break;
  }
  bag.close();

  int masks = 0;
  for (fs::directory_iterator it(rec / "masks" / "cam0"), end; it != end && masks < 2; ++it)
    if (it->path().extension() == ".png") {
      fs::path json = it->path();
      json.replace_extension(".json");
      seed("coco_panoptic", it->path().stem().string() + ".bin", encodeMaskPair(slurp(json), slurp(it->path())));
      ++masks;
    }

  seed("ply", "gt_points.ply", slurp(rec / "gt_points.ply"));
  SemanticMesh mesh;
  for (std::size_t i = 0; i + 2 < first_points.size() && mesh.faces.size() < 50; i += 3) {
    for (std::size_t k = 0; k < 3; ++k) {
      MeshVertex v{};
      v.x = first_points[i + k].x();
      v.y = first_points[i + k].y();
      v.z = first_points[i + k].z();
      v.label = static_cast<std::uint16_t>(k);
      mesh.vertices.push_back(v);
    }
    const auto b = static_cast<std::uint32_t>(mesh.vertices.size() - 3);
    mesh.faces.push_back({{b, b + 1, b + 2}});
    mesh.face_label.push_back(0);
    mesh.face_instance.push_back(0);
  }
  const fs::path tmp = fs::path(dir) / "_tmp";
  fs::create_directories(tmp);
  writeSemanticMeshPly((tmp / "mesh.ply").string(), mesh);
  seed("ply", "semesh_mesh.ply", slurp(tmp / "mesh.ply"));
  seed("ply", "ascii_quad.ply",
       "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
       "property uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
       "0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 9 9 9\n4 0 1 2 3\n");

  pcl::PointCloud<pcl::PointXYZL> cloud;
  for (std::size_t i = 0; i < first_points.size() && i < 300; ++i) {
    pcl::PointXYZL p;
    p.x = first_points[i].x();
    p.y = first_points[i].y();
    p.z = first_points[i].z();
    p.label = static_cast<std::uint32_t>(i % 7);
    cloud.push_back(p);
  }
  pcl::io::savePCDFileASCII((tmp / "a.pcd").string(), cloud);
  pcl::io::savePCDFileBinary((tmp / "b.pcd").string(), cloud);
  pcl::io::savePCDFileBinaryCompressed((tmp / "c.pcd").string(), cloud);
  for (const char* f : {"a.pcd", "b.pcd", "c.pcd"}) seed("pcd", f, slurp(tmp / f));

  SemanticMap map(0.1);
  for (const Eigen::Vector3f& p : first_points) {
    SemanticVoxel& v = map.voxelAllocating(map.voxelIndexOf(p.cast<double>()));
    v.sdf = 0.01f;
    v.weight += 1.0f;
    v.label = 1;
    if (map.blockCount() >= 6) break;
  }
  saveMap(map, MapFileInfo{}, (tmp / "m.smap").string());
  seed("map", "scan.smap", slurp(tmp / "m.smap"));
  fs::remove_all(tmp);
  fs::remove_all(rec);
  return written;
}

}  // namespace semesh::fuzz
