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
  // Fields next to each other in the point are one run of bytes: a labelled point's eleven
  // fields are two runs (x..z, intensity..views).
  struct Run {
    std::size_t offset, size;
  };
  std::vector<Run> runs;
  std::size_t record = 0;
  for (const auto& f : pcl::getFields<PointT>()) {
    if (f.name == "_") continue;  // padding, as PCL skips it
    const std::size_t size = static_cast<std::size_t>(f.count) * pcl::getFieldSize(f.datatype);
    if (!runs.empty() && runs.back().offset + runs.back().size == f.offset)
      runs.back().size += size;
    else
      runs.push_back(Run{f.offset, size});
    record += size;
  }
  // A run is copied in whole 8-byte words where those stay inside the point: the last word
  // may carry bytes past the run (padding, the next field), which the next run, the next
  // point or the final trim overwrites or drops.
  constexpr std::size_t kWord = 8;
  bool by_words = true;
  for (const Run& r : runs) by_words = by_words && r.offset + (r.size + kWord - 1) / kWord * kWord <= sizeof(PointT);

  out.assign(pcl::PCDWriter::generateHeader<PointT>(cloud));  // keeps the capacity of a reused string
  out += "DATA binary\n";
  const std::size_t header = out.size();
  out.resize(header + cloud.size() * record + kWord);
  char* dst = out.data() + header;
  for (const PointT& p : cloud.points) {
    const char* src = reinterpret_cast<const char*>(&p);
    for (const Run& r : runs) {
      if (by_words) {
        for (std::size_t w = 0; w < r.size; w += kWord) std::memcpy(dst + w, src + r.offset + w, kWord);
      } else {
        std::memcpy(dst, src + r.offset, r.size);
      }
      dst += r.size;
    }
  }
  out.resize(header + cloud.size() * record);
}

}  // namespace semesh
