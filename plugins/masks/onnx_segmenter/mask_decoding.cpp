#include "mask_decoding.hpp"

#include <map>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace semesh::onnx_seg {

namespace {

/// A 1xKxhxw blob's channel k as an h x w matrix sharing the blob's memory.
cv::Mat plane(const cv::Mat& blob, int k) {
  const int h = blob.size[2], w = blob.size[3];
  return cv::Mat(h, w, CV_32F, const_cast<float*>(blob.ptr<float>(0, k)));
}

/// A 1x1xhxw or 1xhxw blob as an h x w matrix sharing the blob's memory.
cv::Mat singlePlane(const cv::Mat& blob) {
  const cv::Size s = spatialSize(blob);
  return cv::Mat(s.height, s.width, blob.type(), const_cast<uchar*>(blob.ptr()));
}

bool isSinglePlane(const cv::Mat& blob) {
  return (blob.dims == 4 && blob.size[0] == 1 && blob.size[1] == 1) || (blob.dims == 3 && blob.size[0] == 1);
}

std::string shapeOf(const cv::Mat& blob) {
  std::string s;
  for (int d = 0; d < blob.dims; ++d) s += (d ? "x" : "") + std::to_string(blob.size[d]);
  return s;
}

}  // namespace

ScoreKind scoreKindFromName(const std::string& name) {
  if (name == "logits") return ScoreKind::Logits;
  if (name == "probabilities") return ScoreKind::Probabilities;
  if (name == "class_map") return ScoreKind::ClassMap;
  throw std::invalid_argument("unknown output decoding '" + name + "' (logits, probabilities, class_map)");
}

cv::Size spatialSize(const cv::Mat& blob) {
  if (blob.dims == 4) return {blob.size[3], blob.size[2]};
  if (blob.dims == 3) return {blob.size[2], blob.size[1]};
  return {0, 0};
}

std::string checkClassOutput(const cv::Mat& blob, ScoreKind kind, int expected_classes) {
  if (blob.depth() != CV_32F) return "the class output is not float32";
  if (kind == ScoreKind::ClassMap) {
    if (!isSinglePlane(blob))
      return "decoding 'class_map' needs a 1x1xHxW or 1xHxW output, the model gives " + shapeOf(blob) +
             (blob.dims == 4 && blob.size[1] > 1 ? " (per-class scores: use 'logits' or 'probabilities')" : "");
    return "";
  }
  if (blob.dims != 4 || blob.size[0] != 1)
    return "decoding '" + std::string(kind == ScoreKind::Logits ? "logits" : "probabilities") +
           "' needs a 1xKxHxW output, the model gives " + shapeOf(blob);
  if (blob.size[1] != expected_classes)
    return "the model scores " + std::to_string(blob.size[1]) + " classes per pixel (output " + shapeOf(blob) + ") but " +
           std::to_string(expected_classes) + " are declared";
  return "";
}

std::string checkInstanceOutput(const cv::Mat& blob, const cv::Size& class_output_size) {
  if (!isSinglePlane(blob)) return "the instance output must be 1x1xHxW or 1xHxW, the model gives " + shapeOf(blob);
  if (spatialSize(blob) != class_output_size)
    return "the instance output is " + shapeOf(blob) + ", not the class output's " + std::to_string(class_output_size.height) + "x" +
           std::to_string(class_output_size.width);
  return "";
}

ClassPrediction decodeClasses(const cv::Mat& blob, ScoreKind kind, int classes) {
  ClassPrediction p;
  const cv::Size size = spatialSize(blob);
  if (kind == ScoreKind::ClassMap) {
    cv::Mat ids = singlePlane(blob);
    ids.convertTo(p.channel, CV_32S);  // rounds
    p.confidence = cv::Mat(size, CV_32F, cv::Scalar(1.0f));
    return p;
  }
  // Running maximum over the channel planes: vectorised whole-plane operations rather
  // than a per-pixel loop over K channels.
  cv::Mat best = plane(blob, 0).clone();
  p.channel = cv::Mat(size, CV_32S, cv::Scalar(0));
  cv::Mat greater;
  for (int k = 1; k < classes; ++k) {
    const cv::Mat s = plane(blob, k);
    cv::compare(s, best, greater, cv::CMP_GT);
    p.channel.setTo(k, greater);
    cv::max(s, best, best);
  }
  if (kind == ScoreKind::Probabilities) {
    p.confidence = cv::min(cv::max(best, 0.0), 1.0);
    return p;
  }
  // Softmax maximum = 1 / sum_k exp(s_k - s_max); exponents <= 0, so no overflow.
  cv::Mat sum(size, CV_32F, cv::Scalar(0)), e;
  for (int k = 0; k < classes; ++k) {
    cv::subtract(plane(blob, k), best, e);
    cv::exp(e, e);
    sum += e;
  }
  cv::divide(1.0, sum, p.confidence);
  return p;
}

cv::Mat instanceIds(const cv::Mat& blob) {
  cv::Mat ids;
  singlePlane(blob).convertTo(ids, CV_32S);
  return ids;
}

PanopticMask assemblePanoptic(const ClassPrediction& prediction, const cv::Mat& instances, const ClassTable& classes,
                              const PanopticOptions& options, const cv::Size& image_size) {
  const cv::Size size = prediction.channel.size();
  const int channels = static_cast<int>(options.channel_class.size());
  cv::Mat segment_ids(size, CV_32S, cv::Scalar(0));
  // Per segment: class, thing flag, summed confidence and pixel count at output resolution.
  struct Acc {
    std::uint16_t cls;
    bool thing;
    double confidence = 0;
    int pixels = 0;
  };
  std::vector<Acc> acc;
  std::map<std::uint64_t, std::int32_t> by_key;  // (channel, instance) -> segment id
  auto segmentFor = [&](int channel, std::int64_t instance) {
    const std::uint64_t key = (static_cast<std::uint64_t>(channel) << 32) | static_cast<std::uint32_t>(instance);
    auto it = by_key.find(key);
    if (it != by_key.end()) return it->second;
    const std::uint16_t cls = options.channel_class[static_cast<std::size_t>(channel)];
    const ClassInfo* info = classes.find(cls);
    acc.push_back(Acc{cls, instance != 0 || (info && info->is_thing)});
    return by_key.emplace(key, static_cast<std::int32_t>(acc.size())).first->second;
  };

  // Thing classes without an instance head: 8-connected components of each class's pixels.
  cv::Mat components(size, CV_32S, cv::Scalar(0));
  if (instances.empty()) {
    int next = 1;
    cv::Mat binary, labels;
    for (int c = 0; c < channels; ++c) {
      const ClassInfo* info = classes.find(options.channel_class[static_cast<std::size_t>(c)]);
      if (!info || !info->is_thing) continue;
      cv::compare(prediction.channel, c, binary, cv::CMP_EQ);
      if (cv::countNonZero(binary) == 0) continue;
      const int n = cv::connectedComponents(binary, labels, 8, CV_32S);
      for (int v = 0; v < size.height; ++v) {
        const std::int32_t* l = labels.ptr<std::int32_t>(v);
        std::int32_t* out = components.ptr<std::int32_t>(v);
        for (int u = 0; u < size.width; ++u)
          if (l[u] > 0) out[u] = next + l[u] - 1;
      }
      next += n - 1;
    }
  }
  const cv::Mat& instance_of = instances.empty() ? components : instances;

  // Neighbouring pixels mostly belong to one segment: the map is searched only where the
  // (channel, instance) pair changes along a row.
  std::int32_t last_channel = -1, last_instance = -1, last_id = 0;
  for (int v = 0; v < size.height; ++v) {
    const std::int32_t* ch = prediction.channel.ptr<std::int32_t>(v);
    const float* conf = prediction.confidence.ptr<float>(v);
    const std::int32_t* inst = instance_of.ptr<std::int32_t>(v);
    std::int32_t* out = segment_ids.ptr<std::int32_t>(v);
    for (int u = 0; u < size.width; ++u) {
      if (ch[u] < 0 || ch[u] >= channels || conf[u] < options.min_confidence) continue;
      const std::int32_t instance = std::max(inst[u], 0);
      if (ch[u] != last_channel || instance != last_instance) {
        last_id = segmentFor(ch[u], instance);
        last_channel = ch[u];
        last_instance = instance;
      }
      const std::int32_t id = last_id;
      out[u] = id;
      Acc& a = acc[static_cast<std::size_t>(id - 1)];
      a.confidence += conf[u];
      ++a.pixels;
    }
  }

  // Up to the image: labels by nearest neighbour, confidence bilinearly.
  PanopticMask mask;
  cv::resize(segment_ids, mask.segment_ids, image_size, 0, 0, cv::INTER_NEAREST);
  cv::resize(prediction.confidence, mask.confidence, image_size, 0, 0, cv::INTER_LINEAR);
  const double pixel_area = static_cast<double>(image_size.area()) / std::max(size.area(), 1);
  std::vector<std::int32_t> renumber(acc.size() + 1, 0);
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const Acc& a = acc[i];
    if (a.pixels == 0 || a.pixels * pixel_area < options.min_segment_pixels) continue;
    const auto id = static_cast<std::uint32_t>(mask.segments.size() + 1);
    renumber[i + 1] = static_cast<std::int32_t>(id);
    mask.segments.push_back(PanopticSegment{id, a.cls, a.thing, static_cast<float>(a.confidence / a.pixels)});
  }
  for (int v = 0; v < mask.segment_ids.rows; ++v) {
    std::int32_t* row = mask.segment_ids.ptr<std::int32_t>(v);
    for (int u = 0; u < mask.segment_ids.cols; ++u) row[u] = renumber[static_cast<std::size_t>(row[u])];
  }
  return mask;
}

}  // namespace semesh::onnx_seg
