#include "semesh/util/point_fields.hpp"

#include "semesh/util/numeric.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "semesh/errors.hpp"
#include "semesh/util/text_match.hpp"

namespace semesh {

std::size_t fieldTypeSize(std::uint8_t t) {
  switch (t) {
    case INT8: case UINT8: return 1;
    case INT16: case UINT16: return 2;
    case INT32: case UINT32: case FLOAT32: return 4;
    case FLOAT64: return 8;
    default: return 0;
  }
}

namespace {

const FieldDesc* findField(const PointCloud2View& c, const std::string& name) {
  for (const auto& f : c.fields)
    if (f.name == name) return &f;
  return nullptr;
}

std::string fieldList(const PointCloud2View& c) {
  std::vector<std::string> names;
  for (const auto& f : c.fields) names.push_back(f.name);
  return joinNames(names);
}

/// One value of type T at `p`, its bytes reversed when the cloud's byte order is not ours.
/// The size is a constant, so the copy is a plain load: a scan decodes a few hundred
/// thousand fields, and a memcpy call per field was a tenth of the decoding.
template <class T>
inline T load(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

/// Reads one field of one point as double, honouring the cloud's byte order.
inline double readAs(const std::uint8_t* p, const FieldDesc& f, bool swap) {
  const std::uint8_t* q = p + f.offset;
  switch (f.datatype) {
    case INT8: return static_cast<std::int8_t>(*q);
    case UINT8: return *q;
    case INT16: return load<std::int16_t>(q, swap);
    case UINT16: return load<std::uint16_t>(q, swap);
    case INT32: return load<std::int32_t>(q, swap);
    case UINT32: return load<std::uint32_t>(q, swap);
    case FLOAT32: return load<float>(q, swap);
    default: return load<double>(q, swap);
  }
}

enum class TimeKind { None, RelNs, RelSec, AbsSec, AbsSecNsec, Azimuth };

}  // namespace

LidarScan decodePointCloud2(const PointCloud2View& c, const DecodeOptions& opt, DecodeStats& stats) {
  const std::string where = c.topic.empty() ? std::string("point cloud") : c.topic;
  auto fail = [&](const std::string& m) -> DataError { return DataError(where, m); };
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  if (n == 0) {  // an empty cloud (drivers publish them at start-up): an empty scan
    LidarScan empty;
    empty.stamp = c.stamp;
    stats.time_source = "none";
    return empty;
  }
  if (c.point_step == 0 && n > 0) throw fail("PointCloud2 has point_step 0");
  if (c.height > 1 && c.row_step < static_cast<std::size_t>(c.width) * c.point_step)
    throw fail("PointCloud2 row_step " + std::to_string(c.row_step) + " is shorter than width * point_step");
  const std::size_t row_step = c.height <= 1 ? static_cast<std::size_t>(c.width) * c.point_step : c.row_step;
  if (n > 0 && (c.height - 1) * row_step + static_cast<std::size_t>(c.width) * c.point_step > c.size)
    throw fail("PointCloud2 data holds " + std::to_string(c.size) + " bytes, fewer than its " + std::to_string(c.width) + "x" +
               std::to_string(c.height) + " points of " + std::to_string(c.point_step) + " bytes need");
  for (const auto& f : c.fields) {
    if (fieldTypeSize(f.datatype) == 0) throw fail("field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype));
    if (f.offset + fieldTypeSize(f.datatype) > c.point_step)
      throw fail("field '" + f.name + "' lies outside the point (offset " + std::to_string(f.offset) + ", point_step " + std::to_string(c.point_step) + ")");
  }
  const FieldDesc* fx = findField(c, "x");
  const FieldDesc* fy = findField(c, "y");
  const FieldDesc* fz = findField(c, "z");
  if (!fx || !fy || !fz) throw fail("PointCloud2 has no x, y, z fields; fields: " + fieldList(c));

  // Time convention.
  TimeKind tk = TimeKind::None;
  const FieldDesc *ft = nullptr, *ft2 = nullptr;
  auto pick = [&](const std::string& name) -> bool {
    if (name == "time_sec+time_nsec") {
      ft = findField(c, "time_sec");
      ft2 = findField(c, "time_nsec");
      if (ft && ft2) tk = TimeKind::AbsSecNsec;
      return ft && ft2;
    }
    ft = findField(c, name);
    if (!ft) return false;
    const bool is_float = ft->datatype == FLOAT32 || ft->datatype == FLOAT64;
    if (name == "timestamp") tk = is_float ? TimeKind::AbsSec : TimeKind::RelNs;
    else if (name == "t" || name == "offset_time") tk = is_float ? TimeKind::RelSec : TimeKind::RelNs;
    else tk = is_float ? TimeKind::RelSec : TimeKind::RelNs;  // "time" and user-named fields
    return true;
  };
  if (opt.time_field == "auto") {
    for (const char* name : {"t", "offset_time", "time", "timestamp", "time_sec+time_nsec"})
      if (pick(name)) break;
    if (tk == TimeKind::None && opt.fallback == PointTime::Azimuth) tk = TimeKind::Azimuth;
  } else if (opt.time_field == "none") {
    tk = TimeKind::None;
  } else if (opt.time_field == "azimuth") {
    tk = TimeKind::Azimuth;
  } else if (!pick(opt.time_field)) {
    throw fail("time field '" + opt.time_field + "' is not in the cloud; fields: " + fieldList(c));
  }
  // A time field whose values are absolute seconds although named like a relative one
  // (some drivers) is recognised by its magnitude below.
  const FieldDesc* fring = nullptr;
  if (opt.ring_field == "auto") {
    for (const char* name : {"ring", "laser_id", "line"})
      if ((fring = findField(c, name))) break;
  } else if (opt.ring_field != "none") {
    fring = findField(c, opt.ring_field);
    if (!fring) throw fail("ring field '" + opt.ring_field + "' is not in the cloud; fields: " + fieldList(c));
  }
  const FieldDesc* fi = findField(c, "intensity");
  if (!fi) fi = findField(c, "reflectivity");

  const bool swap = c.is_bigendian;  // this machine is little-endian
  stats.points_in += n;
  LidarScan scan;
  scan.stamp = c.stamp;
  scan.cloud->reserve(n);
  std::vector<double> abs_times;
  if (tk == TimeKind::AbsSec || tk == TimeKind::AbsSecNsec) abs_times.reserve(n);
  const double max_r2 = opt.max_range * opt.max_range, min_r2 = opt.min_range * opt.min_range;
  // The common layouts (this machine's byte order; x, y, z and intensity float32, ring
  // uint8 or uint16, time uint32 ns) are read with plain loads of those types; any other
  // with readAs, which converts every field through a switch on its type. The values are
  // the same either way.
  const auto is = [](const FieldDesc* f, std::uint8_t type) { return !f || f->datatype == type; };
  const bool common = !swap && is(fx, FLOAT32) && is(fy, FLOAT32) && is(fz, FLOAT32) && is(fi, FLOAT32) &&
                      (tk == TimeKind::None || tk == TimeKind::Azimuth || (tk == TimeKind::RelNs && ft->datatype == UINT32));
  const auto decodePoints = [&](auto common_layout, auto ring_type) {
    constexpr bool kCommon = decltype(common_layout)::value;
    const auto value = [&](const std::uint8_t* p, const FieldDesc& f, auto type) -> double {
      using T = decltype(type);
      if constexpr (kCommon) return load<T>(p + f.offset, false);
      else return readAs(p, f, swap);
    };
  for (std::uint32_t row = 0; row < c.height; ++row) {
    const std::uint8_t* base = c.data + static_cast<std::size_t>(row) * row_step;
    for (std::uint32_t col = 0; col < c.width; ++col) {
      const std::uint8_t* p = base + static_cast<std::size_t>(col) * c.point_step;
      LidarPoint lp;
      lp.x = toFloat(value(p, *fx, float{}));
      lp.y = toFloat(value(p, *fy, float{}));
      lp.z = toFloat(value(p, *fz, float{}));
      if (!std::isfinite(lp.x) || !std::isfinite(lp.y) || !std::isfinite(lp.z)) {
        ++stats.dropped_nonfinite;
        continue;
      }
      const double r2 = double(lp.x) * lp.x + double(lp.y) * lp.y + double(lp.z) * lp.z;
      if (r2 == 0.0) {
        ++stats.dropped_zero_range;
        continue;
      }
      if (r2 < min_r2 || r2 > max_r2) {
        ++stats.dropped_out_of_range;
        continue;
      }
      lp.intensity = fi ? clampTo<float>(value(p, *fi, float{})) : 0.0f;
      lp.ring = fring ? clampTo<std::uint16_t>(value(p, *fring, ring_type)) : 0;
      lp.t_ns = 0;
      // A per-point time more than 2 s from the stamp is no time of this scan; casting it
      // would also be undefined behaviour (found by fuzzing).
      auto relative = [&](double ns) {
        if (!(std::abs(ns) < 2e9)) throw fail("per-point time " + std::to_string(ns * 1e-9) + " s from the stamp (field '" + ft->name + "') is not a time within this scan");
        return static_cast<std::int32_t>(roundHalfAway(ns));
      };
      switch (tk) {
        case TimeKind::RelNs: lp.t_ns = relative(value(p, *ft, std::uint32_t{})); break;
        case TimeKind::RelSec: lp.t_ns = relative(readAs(p, *ft, swap) * 1e9); break;
        case TimeKind::AbsSec: abs_times.push_back(readAs(p, *ft, swap)); break;
        case TimeKind::AbsSecNsec: abs_times.push_back(readAs(p, *ft, swap) + readAs(p, *ft2, swap) * 1e-9); break;
        case TimeKind::Azimuth: {
          // Counter-clockwise spin starting behind the sensor (-x): the common convention.
          double az = std::atan2(-static_cast<double>(lp.y), -static_cast<double>(lp.x));  // [-pi, pi]
          if (az < 0) az += 2 * M_PI;
          lp.t_ns = static_cast<std::int32_t>(az / (2 * M_PI) * opt.scan_period_s * 1e9);
          break;
        }
        case TimeKind::None: break;
      }
      scan.cloud->push_back(lp);
    }
  }
  };
  if (common && is(fring, UINT8))
    decodePoints(std::true_type{}, std::uint8_t{});
  else if (common && is(fring, UINT16))
    decodePoints(std::true_type{}, std::uint16_t{});
  else
    decodePoints(std::false_type{}, std::uint16_t{});
  if (!abs_times.empty()) {
    // Absolute per-point times: the scan stamp becomes the earliest point's time.
    double t0 = std::numeric_limits<double>::max();
    for (double t : abs_times) {
      // Seconds since 1970 up to the year 2100: anything else is no clock (and would not fit a Timestamp).
      if (!(t >= 0 && t < 4.1e9)) throw fail("absolute per-point time " + std::to_string(t) + " s is not a time (expected seconds since 1970)");
      t0 = std::min(t0, t);
    }
    const double sec = std::floor(t0);
    const Timestamp stamp = static_cast<Timestamp>(sec) * kNsPerSecond + static_cast<Timestamp>(std::llround((t0 - sec) * 1e9));
    scan.stamp = stamp;
    for (std::size_t i = 0; i < abs_times.size(); ++i) {
      const double dt = (abs_times[i] - sec) * 1e9 - static_cast<double>(stamp - static_cast<Timestamp>(sec) * kNsPerSecond);
      if (!(std::abs(dt) < 2e9)) throw fail("per-point time " + std::to_string(abs_times[i]) + " s is more than 2 s from the scan's first point");
      (*scan.cloud)[i].t_ns = static_cast<std::int32_t>(roundHalfAway(dt));
    }
  }
  switch (tk) {
    case TimeKind::RelNs: stats.time_source = ft->name + " (ns since stamp)"; break;
    case TimeKind::RelSec: stats.time_source = ft->name + " (s since stamp)"; break;
    case TimeKind::AbsSec: stats.time_source = ft->name + " (absolute s)"; break;
    case TimeKind::AbsSecNsec: stats.time_source = "time_sec+time_nsec (absolute)"; break;
    case TimeKind::Azimuth: stats.time_source = "azimuth"; break;
    case TimeKind::None: stats.time_source = "none"; break;
  }
  scan.cloud->width = static_cast<std::uint32_t>(scan.cloud->size());
  scan.cloud->height = 1;
  return scan;
}

std::vector<ParamSpec> pointDecodingParams() {
  return {
      ParamSpec::text("time_field", "auto", "per-point time field: auto (t, offset_time, time, timestamp, time_sec+time_nsec), a field name, azimuth or none"),
      ParamSpec::text("point_time", "azimuth", "for clouds without a time field: times from the azimuth, or none").oneOf({"azimuth", "none"}),
      ParamSpec::text("ring_field", "auto", "ring field: auto (ring, laser_id, line), a field name, or none"),
      ParamSpec::real("scan_period", 0.1, "sweep duration for azimuth-derived times [s]").range(0.001, 10),
      ParamSpec::real("min_range", 0.3, "returns closer than this are dropped (and counted) [m]").range(0, 1000),
      ParamSpec::real("max_range", 200.0, "returns farther than this are dropped (and counted) [m]").range(0.1, 100000)};
}

DecodeOptions decodeOptionsFrom(const ParamSet& p) {
  DecodeOptions o;
  o.time_field = p.getString("time_field");
  o.ring_field = p.getString("ring_field");
  o.fallback = p.getString("point_time") == "none" ? PointTime::None : PointTime::Azimuth;
  o.scan_period_s = p.getDouble("scan_period");
  o.min_range = p.getDouble("min_range");
  o.max_range = p.getDouble("max_range");
  if (o.min_range >= o.max_range) throw p.error("min_range", "must be smaller than max_range");
  return o;
}

void reportDecodeStats(RunReport& r, const DecodeStats& s) {
  r.count("source.points_in", static_cast<std::int64_t>(s.points_in));
  r.count("source.points_dropped_nonfinite", static_cast<std::int64_t>(s.dropped_nonfinite));
  r.count("source.points_dropped_zero_range", static_cast<std::int64_t>(s.dropped_zero_range));
  r.count("source.points_dropped_out_of_range", static_cast<std::int64_t>(s.dropped_out_of_range));
}

}  // namespace semesh
