// DataSource `rosbag`: LiDAR scans, IMU samples and camera frames from a ROS1 bag.
#include <algorithm>
#include <memory>

#include <boost/filesystem.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "semesh/io/rosbag/bag_messages.hpp"
#include "semesh/plugin.hpp"
#include "semesh/util/text_match.hpp"

namespace {

using namespace semesh;
using namespace semesh::rosio;

const char* kPointCloud2 = "sensor_msgs/PointCloud2";
const char* kImu = "sensor_msgs/Imu";
const char* kImage = "sensor_msgs/Image";
const char* kCompressed = "sensor_msgs/CompressedImage";

enum class Kind { Lidar, Imu, Camera };

struct TopicRole {
  Kind kind;
  int index;  ///< lidar index or camera index
};

class RosbagSource : public DataSource {
 public:
  explicit RosbagSource(const StageInit& init)
      : path_(init.params.getPath("path")), calib_(init.calibration), decode_(decodeOptionsFrom(init.params)) {
    open(init.params);
  }

  bool next(SensorEvent& e) override {
    while (it_ != view_->end()) {
      const rosbag::MessageInstance& m = *it_;
      const auto role = roles_.find(m.getTopic());
      bool produced = false;
      try {
        if (role != roles_.end()) produced = decode(m, role->second, e);
        ++it_;
      } catch (const rosbag::BagException& ex) {
        throw DataError(path_, "the bag could not be read after " + std::to_string(messages_) + " messages (" + ex.what() +
                                   "); if the recording was cut short, `rosbag reindex` may recover it");
      }
      ++messages_;
      if (produced) return true;
    }
    return false;
  }

  std::optional<std::size_t> expectedScans() const override { return expected_scans_; }
  Streams streams() const override { return streams_; }

  void finish() override {
    if (report_) {
      reportDecodeStats(*report_, stats_);
      report_->set("source", {{"bag", path_}, {"messages", messages_}, {"point_time", stats_.time_source}});
    }
  }

 private:
  void open(const ParamSet& p) {
    if (!boost::filesystem::is_regular_file(path_)) throw p.error("path", "no such file '" + path_ + "'");
    try {
      bag_.open(path_, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& ex) {
      throw DataError(path_, std::string("cannot open the bag: ") + ex.what() +
                                 ". If it is truncated or unindexed (a recording cut short has no index at its end), "
                                 "`rosbag reindex` may recover it.");
    }
    std::map<std::string, std::string> in_bag;
    for (const auto& t : bagTopics(bag_)) in_bag[t.first] = t.second;
    std::vector<std::string> names;
    for (const auto& t : in_bag) names.push_back(t.first + " (" + t.second + ")");

    const YAML::Node topics = p.getYaml("topics");
    if (!topics.IsMap()) throw p.error("topics", "expected a mapping {lidar: ..., imu: ..., cameras: [...]}");
    for (const auto& kv : topics) {
      const std::string k = kv.first.as<std::string>("");
      if (k != "lidar" && k != "imu" && k != "cameras")
        throw p.error("topics", "unknown key '" + k + "'" + didYouMean(k, {"lidar", "imu", "cameras"}) + " (keys: lidar, imu, cameras)");
    }
    auto listOf = [&](const char* key) {
      std::vector<std::string> out;
      const YAML::Node n = topics[key];
      if (!n || n.IsNull()) return out;
      if (n.IsScalar()) out.push_back(n.Scalar());
      else if (n.IsSequence())
        for (const auto& x : n) out.push_back(x.as<std::string>());
      else throw p.error("topics", std::string("'") + key + "' must be a topic or a list of topics");
      return out;
    };
    auto require = [&](const std::string& topic, std::initializer_list<const char*> types) {
      auto it = in_bag.find(topic);
      if (it == in_bag.end()) {
        std::vector<std::string> plain;
        for (const auto& t : in_bag) plain.push_back(t.first);
        throw p.error("topics", "topic '" + topic + "' is not in " + path_ + didYouMean(topic, plain) + "; the bag has: " + joinNames(names));
      }
      bool ok = false;
      for (const char* t : types) ok = ok || it->second == t;
      if (!ok) throw p.error("topics", "topic '" + topic + "' has type " + it->second + ", expected " + joinNames(std::vector<std::string>(types.begin(), types.end()), " or "));
    };
    const auto lidars = listOf("lidar");
    if (lidars.empty()) throw p.error("topics", "no LiDAR topic given (topics.lidar)");
    for (std::size_t i = 0; i < lidars.size(); ++i) {
      require(lidars[i], {kPointCloud2});
      roles_[lidars[i]] = TopicRole{Kind::Lidar, static_cast<int>(i)};
    }
    const auto imus = listOf("imu");
    if (imus.size() > 1) throw p.error("topics", "one IMU topic, please (got " + std::to_string(imus.size()) + ")");
    if (imus.empty() && !p.getBool("lidar_only"))
      throw p.error("topics", "no IMU topic given (topics.imu); set lidar_only: true to run without one");
    streams_.imu = !imus.empty();
    for (const auto& t : imus) {
      require(t, {kImu});
      roles_[t] = TopicRole{Kind::Imu, 0};
    }
    const auto cams = listOf("cameras");
    streams_.cameras = cams.size();
    for (std::size_t i = 0; i < cams.size(); ++i) {
      require(cams[i], {kImage, kCompressed});
      const int index = static_cast<int>(calib_.cameraForTopic(cams[i], i));
      if (!calib_.cameras.empty() && index >= static_cast<int>(calib_.cameras.size()))
        throw p.error("topics", "camera topic '" + cams[i] + "' has no calibration (the camchain has " + std::to_string(calib_.cameras.size()) + " cameras)");
      roles_[cams[i]] = TopicRole{Kind::Camera, index};
    }
    std::vector<std::string> wanted;
    for (const auto& r : roles_) wanted.push_back(r.first);
    view_ = std::make_unique<rosbag::View>(bag_, rosbag::TopicQuery(wanted));
    expected_scans_ = rosbag::View(bag_, rosbag::TopicQuery(lidars)).size();  // from the index: no reading
    it_ = view_->begin();
  }

  bool decode(const rosbag::MessageInstance& m, const TopicRole& role, SensorEvent& e) {
    switch (role.kind) {
      case Kind::Lidar: {
        const auto msg = m.instantiate<sensor_msgs::PointCloud2>();
        if (!msg) return false;
        LidarScan scan = decodePointCloud2(viewOf(*msg, m.getTopic()), decode_, stats_);
        scan.lidar_index = role.index;
        e = std::move(scan);
        return true;
      }
      case Kind::Imu: {
        const auto msg = m.instantiate<sensor_msgs::Imu>();
        if (!msg) return false;
        e = toImu(*msg);
        return true;
      }
      case Kind::Camera: {
        CameraFrame f;
        f.camera_index = role.index;
        // Without a stage that reads pixels, only the header is of use (imagePixelsNeeded()).
        if (m.getDataType() == kCompressed) {
          const auto msg = m.instantiate<sensor_msgs::CompressedImage>();
          if (!msg) return false;
          f.stamp = toStamp(msg->header.stamp);
          if (imagePixelsNeeded()) f.image = decodeCompressedImage(m.getTopic(), msg->data.data(), msg->data.size());
        } else {
          const auto msg = m.instantiate<sensor_msgs::Image>();
          if (!msg) return false;
          f.stamp = toStamp(msg->header.stamp);
          if (imagePixelsNeeded())
            f.image = decodeRawImage(m.getTopic(), msg->encoding, msg->width, msg->height, msg->step, msg->data.data(), msg->data.size());
        }
        // Kalibr: t_imu = t_cam + timeshift_cam_imu.
        if (role.index < static_cast<int>(calib_.cameras.size()))
          f.stamp += fromSeconds(calib_.cameras[static_cast<std::size_t>(role.index)].time_shift_s);
        e = std::move(f);
        return true;
      }
    }
    return false;
  }

  std::string path_;
  const Calibration& calib_;
  DecodeOptions decode_;
  DecodeStats stats_;
  rosbag::Bag bag_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  std::map<std::string, TopicRole> roles_;
  std::size_t messages_ = 0;
  std::optional<std::size_t> expected_scans_;
  Streams streams_;
};

std::vector<ParamSpec> schema() {
  std::vector<ParamSpec> s{
      ParamSpec::path("path", "", "the ROS1 bag").mandatory(),
      ParamSpec::yaml("topics", "{lidar: /os_cloud_node/points, imu: /imu/data}",
                      "{lidar: topic or list, imu: topic, cameras: [topics]} (Image or CompressedImage)"),
      ParamSpec::boolean("lidar_only", false, "allow a recording without an IMU topic")};
  for (auto& p : pointDecodingParams()) s.push_back(p);
  return s;
}

}  // namespace

SEMESH_PLUGIN(RosbagSource, "rosbag", semesh::StageKind::DataSource, "LiDAR, IMU and camera messages from a ROS1 bag", schema)
