#pragma once
// What the tests may use of semantic_tsdf's internals (semesh_plugin_testing in its
// CMakeLists): the per-class fusion rules, the label histogram, the instance tracker and
// the fragment folding, segment vetting and label islands.
#include "fragment_folding.hpp"
#include "fusion_rules.hpp"
#include "instance_tracker.hpp"
#include "label_histogram.hpp"
#include "label_islands.hpp"
#include "segment_vetting.hpp"
