#pragma once
// A point cloud as the bytes of a binary PCD file, the same bytes pcl::PCDWriter::writeBinary
// writes, made in memory so that the caller writes them with one system call. PCL's writer
// copies every field of every point with its own memcpy call into a memory-mapped file:
// for the labelled scans of a run (11 fields, 6 million points, 250 MB) that, and the page
// faults of the mapping, cost about a CPU-second, a tenth of the whole run's CPU time.
#include <cstring>
#include <string>
#include <vector>

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>

namespace semesh {

/// Replaces `out` with the PCD file of `cloud`: PCL's header, "DATA binary", then each
/// point's fields packed in declaration order (padding left out), as PCL writes them.
template <typename PointT>
void packPcdBinary(const pcl::PointCloud<PointT>& cloud, std::string& out) {
  struct Field {
    std::size_t offset, size;
  };
  std::vector<Field> fields;
  std::size_t record = 0;
  for (const auto& f : pcl::getFields<PointT>()) {
    if (f.name == "_") continue;  // padding, as PCL skips it
    const std::size_t size = static_cast<std::size_t>(f.count) * pcl::getFieldSize(f.datatype);
    fields.push_back(Field{f.offset, size});
    record += size;
  }
  out = pcl::PCDWriter::generateHeader<PointT>(cloud);
  out += "DATA binary\n";
  const std::size_t header = out.size();
  out.resize(header + cloud.size() * record);
  char* dst = out.data() + header;
  for (const PointT& p : cloud.points) {
    const char* src = reinterpret_cast<const char*>(&p);
    for (const Field& f : fields) {
      // Fixed-size copies, which the compiler turns into plain moves.
      switch (f.size) {
        case 1: std::memcpy(dst, src + f.offset, 1); break;
        case 2: std::memcpy(dst, src + f.offset, 2); break;
        case 4: std::memcpy(dst, src + f.offset, 4); break;
        case 8: std::memcpy(dst, src + f.offset, 8); break;
        default: std::memcpy(dst, src + f.offset, f.size); break;
      }
      dst += f.size;
    }
  }
}

}  // namespace semesh
