// MaskSource `onnx_segmenter`: runs an ONNX segmentation network (OpenCV DNN) on every
// camera frame instead of reading masks from disk. The pipeline calls maskFor() on its
// reader thread, which runs ahead of integration through a bounded queue, so the network
// for frame k overlaps with the integration of the scans before it.
#include <chrono>
#include <cmath>

#include <nlohmann/json.hpp>

#include "mask_decoding.hpp"
#include "segmentation_model.hpp"
#include "semesh/log.hpp"
#include "semesh/plugin.hpp"

namespace {

using namespace semesh;
using namespace semesh::onnx_seg;

InputSpec inputFrom(const ParamSet& p) {
  InputSpec in;
  const auto size = p.getIntList("input_size");
  if (size.size() != 2) throw p.error("input_size", "input_size is [width, height]");
  in.size = cv::Size(static_cast<int>(size[0]), static_cast<int>(size[1]));
  in.rgb = p.getString("colour_order") == "rgb";
  in.scale = p.getDouble("scale");
  const auto mean = p.getDoubleList("mean"), std = p.getDoubleList("std");
  if (mean.size() != 3) throw p.error("mean", "mean has one value per colour channel (3)");
  if (std.size() != 3) throw p.error("std", "std has one value per colour channel (3)");
  for (double s : std)
    if (!(s > 0)) throw p.error("std", "every std value must be positive");
  in.mean = cv::Scalar(mean[0], mean[1], mean[2]);
  in.std = cv::Scalar(std[0], std[1], std[2]);
  return in;
}

/// Output channel -> class id: the given list, or the class table's ids in ascending order
/// (a model trained on the whole table, e.g. an ADE20K checkpoint on `classes: ade20k`).
std::vector<std::uint16_t> channelClasses(const ParamSet& p, const ClassTable& classes) {
  std::vector<std::uint16_t> out;
  for (long long id : p.getIntList("class_ids")) {
    if (id < 0 || id > 65534 || !classes.find(static_cast<std::uint16_t>(id)))
      throw p.error("class_ids", "class id " + std::to_string(id) + " is not in the class table (" + classes.source() + ")");
    out.push_back(static_cast<std::uint16_t>(id));
  }
  if (out.empty())
    for (const auto& c : classes.all()) out.push_back(c.id);
  return out;
}

/// The network named by `model`; a file that is missing or unreadable is reported at the
/// `model:` line of the pipeline file.
SegmentationModel loadModel(const ParamSet& p) {
  try {
    return SegmentationModel(p.getPath("model"), inputFrom(p));
  } catch (const ModelError& e) {
    throw p.error("model", e.what());
  }
}

class OnnxSegmenter : public MaskSource {
 public:
  explicit OnnxSegmenter(const StageInit& init)
      : classes_(init.classes),
        model_(loadModel(init.params)),
        kind_(scoreKindFromName(init.params.getString("output_decoding"))) {
    const ParamSet& p = init.params;
    options_.channel_class = channelClasses(p, classes_);
    options_.min_confidence = static_cast<float>(p.getDouble("min_confidence"));
    options_.min_segment_pixels = static_cast<int>(p.getInt("min_segment_pixels"));
    if (p.getInt("threads") > 0) cv::setNumThreads(static_cast<int>(p.getInt("threads")));
    const auto [class_output, instance_output] = selectOutputs(p);
    checkOutputsOnBlank(p, class_output, instance_output);
  }

  std::shared_ptr<const PanopticMask> maskFor(const CameraFrame& frame) override {
    if (frame.image.empty()) {
      if (report_) report_->count("masks.model_empty_images");
      return nullptr;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<cv::Mat> out = model_.run(frame.image);
    const auto t1 = std::chrono::steady_clock::now();
    // A model with dynamic shapes could change its output with the input; a frame whose
    // output no longer fits is skipped and counted rather than misread.
    if (!checkClassOutput(out[0], kind_, static_cast<int>(options_.channel_class.size())).empty() ||
        (out.size() > 1 && !checkInstanceOutput(out[1], spatialSize(out[0])).empty())) {
      if (report_) report_->count("masks.model_output_mismatch");
      return nullptr;
    }
    const ClassPrediction prediction = decodeClasses(out[0], kind_, static_cast<int>(options_.channel_class.size()));
    auto mask = std::make_shared<PanopticMask>(assemblePanoptic(
        prediction, out.size() > 1 ? instanceIds(out[1]) : cv::Mat(), classes_, options_, frame.image.size()));
    mask->stamp = frame.stamp;
    mask->camera_index = frame.camera_index;
    const auto t2 = std::chrono::steady_clock::now();
    if (report_) {
      report_->addStageTime("masks.model_inference", std::chrono::duration<double>(t1 - t0).count());
      report_->addStageTime("masks.model_decoding", std::chrono::duration<double>(t2 - t1).count());
      report_->count("masks.model_frames");
    }
    inference_s_ += std::chrono::duration<double>(t1 - t0).count();
    decoding_s_ += std::chrono::duration<double>(t2 - t1).count();
    ++frames_;
    return mask;
  }

  void finish() override {
    if (frames_ == 0) return;
    const double per_frame = 1000.0 * (inference_s_ + decoding_s_) / static_cast<double>(frames_);
    if (report_)
      report_->setSection("mask_model", {{"model", model_.file()},
                                         {"frames", frames_},
                                         {"ms_per_frame", per_frame},
                                         {"inference_ms_per_frame", 1000.0 * inference_s_ / static_cast<double>(frames_)},
                                         {"decoding_ms_per_frame", 1000.0 * decoding_s_ / static_cast<double>(frames_)}});
    logInfo("onnx_segmenter: " + std::to_string(frames_) + " frames, " + std::to_string(per_frame) + " ms per frame (network " +
            std::to_string(1000.0 * inference_s_ / static_cast<double>(frames_)) + " ms, decoding " +
            std::to_string(1000.0 * decoding_s_ / static_cast<double>(frames_)) + " ms)");
  }

 private:
  /// The outputs to read: the named ones, or the only one the graph has; each name is
  /// checked against the graph and reported at its own key.
  std::pair<std::string, std::string> selectOutputs(const ParamSet& p) {
    std::string class_output = p.getString("class_output");
    const std::string instance_output = p.getString("instance_output");
    if (class_output.empty()) {
      std::vector<std::string> rest;
      for (const auto& n : model_.outputNames())
        if (n != instance_output) rest.push_back(n);
      if (rest.size() != 1) {
        std::string list;
        for (const auto& n : model_.outputNames()) list += (list.empty() ? "" : ", ") + n;
        throw p.error("class_output", "the model has several outputs (" + list + "): name the class output");
      }
      class_output = rest.front();
    }
    for (const auto& [name, key] : {std::pair{class_output, "class_output"}, std::pair{instance_output, "instance_output"}}) {
      if (name.empty()) continue;
      try {
        model_.selectOutputs({name});
      } catch (const ModelError& e) {
        throw p.error(key, e.what());
      }
    }
    std::vector<std::string> outputs{class_output};
    if (!instance_output.empty()) outputs.push_back(instance_output);
    model_.selectOutputs(outputs);
    return {class_output, instance_output};
  }

  /// Runs the network once on a blank input: the output shapes must fit the declared
  /// decoding and the declared classes now, not on the first frame of a long recording.
  void checkOutputsOnBlank(const ParamSet& p, const std::string& class_output, const std::string& instance_output) {
    std::vector<cv::Mat> out;
    try {
      out = model_.runOnBlank();
    } catch (const DataError& e) {
      throw p.error("model", e.what());  // a graph OpenCV read but cannot run (a damaged file)
    }
    const int declared = static_cast<int>(options_.channel_class.size());
    if (const std::string why = checkClassOutput(out[0], kind_, declared); !why.empty()) {
      const bool count = kind_ != ScoreKind::ClassMap && out[0].dims == 4 && out[0].size[1] != declared;
      const std::string hint = !count ? ""
                               : p.getIntList("class_ids").empty()
                                   ? " (the class table " + classes_.source() + " has " + std::to_string(declared) +
                                         "; list the model's classes in class_ids)"
                                   : " (class_ids lists " + std::to_string(declared) + ")";
      throw p.error(count ? "class_ids" : "output_decoding", model_.file() + ": output '" + class_output + "': " + why + hint);
    }
    if (out.size() > 1)
      if (const std::string why = checkInstanceOutput(out[1], spatialSize(out[0])); !why.empty())
        throw p.error("instance_output", model_.file() + ": output '" + instance_output + "': " + why);
    logInfo("onnx_segmenter: " + model_.file() + " -> " + shapeText(out[0]) + " (" + std::to_string(declared) + " classes" +
            (out.size() > 1 ? ", instance head" : ", instances from connected components") + ")");
  }

  const ClassTable& classes_;
  SegmentationModel model_;
  ScoreKind kind_;
  PanopticOptions options_;
  double inference_s_ = 0, decoding_s_ = 0;
  std::size_t frames_ = 0;
};

std::vector<ParamSpec> schema() {
  return {
      ParamSpec::path("model", "", "the ONNX file").mandatory(),
      ParamSpec::intList("input_size", {320, 240}, "network input [width, height]; frames are resized to it").range(8, 8192),
      ParamSpec::text("colour_order", "rgb", "channel order the network expects").oneOf({"rgb", "bgr"}),
      ParamSpec::real("scale", 1.0 / 255.0, "pixel values are multiplied by this first").range(0, 1000),
      ParamSpec::realList("mean", {0.485, 0.456, 0.406}, "then this is subtracted, per channel in colour_order"),
      ParamSpec::realList("std", {0.229, 0.224, 0.225}, "and the result divided by this, per channel"),
      ParamSpec::text("class_output", "", "name of the per-pixel class output; empty: the model's only output"),
      ParamSpec::text("output_decoding", "logits", "what the class output holds").oneOf({"logits", "probabilities", "class_map"}),
      ParamSpec::intList("class_ids", {}, "class id of each output channel; empty: the class table's ids in order").range(0, 65534),
      ParamSpec::text("instance_output", "", "name of a per-pixel instance-id output (0 = none); empty: connected components"),
      ParamSpec::real("min_confidence", 0.0, "pixels less confident than this stay unlabelled").range(0, 1),
      ParamSpec::integer("min_segment_pixels", 0, "segments smaller than this (image pixels) stay unlabelled").range(0, 100000000),
      ParamSpec::integer("threads", 0, "OpenCV worker threads (process-wide); 0: OpenCV's default").range(0, 256)};
}

}  // namespace

SEMESH_PLUGIN(OnnxSegmenter, "onnx_segmenter", semesh::StageKind::MaskSource,
              "runs an ONNX segmentation network (OpenCV DNN) on every camera frame: class map, confidence, instances", schema)
