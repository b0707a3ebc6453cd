#pragma once
// The parsers of outside input, each as a function of raw bytes: libFuzzer drives them
// (scripts/fuzz.sh), and the regression test replays the seed corpus and every finding
// kept under tests/fuzz_regressions/<target>/ through them on every test run.
//
// A target returns normally when the input was parsed or rejected with a semesh::Error
// (a clear message is the correct answer to bad input); anything else — a crash, a
// sanitizer report, another exception — is a finding.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "semesh/util/point_fields.hpp"

namespace semesh::fuzz {

struct FuzzTarget {
  const char* name;
  void (*run)(const std::uint8_t* data, std::size_t size);
};

/// pipeline_yaml, calibration, pointcloud2, coco_panoptic, ply, pcd, map.
const std::vector<FuzzTarget>& fuzzTargets();
const FuzzTarget* findTarget(const std::string& name);

/// The pointcloud2 target's input: a small header (height, width, point_step, flags, the
/// fields) followed by the point bytes. Seeds are made from the simulator's clouds.
std::string encodePointCloud2(const PointCloud2View& cloud);
/// The coco_panoptic target's input: u32 length of the JSON, the JSON, the PNG bytes.
std::string encodeMaskPair(const std::string& json, const std::string& png);

}  // namespace semesh::fuzz
