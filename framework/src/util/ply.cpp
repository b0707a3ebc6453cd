#include "semesh/util/ply.hpp"

#include <cstring>
#include <sstream>

#include "semesh/errors.hpp"
#include "semesh/util/numeric.hpp"

namespace semesh {

const PlyElement* PlyData::find(const std::string& name) const {
  for (const auto& e : elements)
    if (e.name == name) return &e;
  return nullptr;
}

namespace {

const char* typeName(PlyWriter::Type t) {
  switch (t) {
    case PlyWriter::Type::Char: return "char";
    case PlyWriter::Type::UChar: return "uchar";
    case PlyWriter::Type::Short: return "short";
    case PlyWriter::Type::UShort: return "ushort";
    case PlyWriter::Type::Int: return "int";
    case PlyWriter::Type::UInt: return "uint";
    case PlyWriter::Type::Float: return "float";
    case PlyWriter::Type::Double: return "double";
  }
  return "?";
}

/// Size in bytes of a PLY scalar type name (both spellings), 0 when unknown.
int typeSize(const std::string& t) {
  if (t == "char" || t == "int8" || t == "uchar" || t == "uint8") return 1;
  if (t == "short" || t == "int16" || t == "ushort" || t == "uint16") return 2;
  if (t == "int" || t == "int32" || t == "uint" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

struct PropDecl {
  std::string name, type;
  bool is_list = false;
  std::string count_type;
};

struct ElemDecl {
  std::string name;
  std::size_t count = 0;
  std::vector<PropDecl> props;
};

double decode(const char* p, const std::string& t, bool swap) {
  char buf[8];
  const int n = typeSize(t);
  std::memcpy(buf, p, static_cast<std::size_t>(n));
  if (swap)
    for (int i = 0; i < n / 2; ++i) std::swap(buf[i], buf[n - 1 - i]);
  if (t == "char" || t == "int8") return static_cast<std::int8_t>(buf[0]);
  if (t == "uchar" || t == "uint8") return static_cast<std::uint8_t>(buf[0]);
  if (t == "short" || t == "int16") { std::int16_t v; std::memcpy(&v, buf, 2); return v; }
  if (t == "ushort" || t == "uint16") { std::uint16_t v; std::memcpy(&v, buf, 2); return v; }
  if (t == "int" || t == "int32") { std::int32_t v; std::memcpy(&v, buf, 4); return v; }
  if (t == "uint" || t == "uint32") { std::uint32_t v; std::memcpy(&v, buf, 4); return v; }
  if (t == "float" || t == "float32") { float v; std::memcpy(&v, buf, 4); return v; }
  double v;
  std::memcpy(&v, buf, 8);
  return v;
}

}  // namespace

PlyData readPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, "cannot open the PLY file");
  std::string line;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) throw DataError(path, "not a PLY file (it does not start with 'ply')");
  std::string format;
  std::vector<ElemDecl> decls;
  int header_lines = 1;
  while (std::getline(in, line)) {
    ++header_lines;
    if (header_lines > 10000) throw DataError(path, "PLY header does not end (no end_header line)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      ElemDecl e;
      long long count = -1;
      ls >> e.name >> count;
      if (e.name.empty() || count < 0) throw DataError(path, "bad element line in the PLY header: '" + line + "'");
      e.count = static_cast<std::size_t>(count);
      decls.push_back(e);
    } else if (word == "property") {
      if (decls.empty()) throw DataError(path, "PLY property before any element: '" + line + "'");
      PropDecl p;
      ls >> p.type;
      if (p.type == "list") {
        p.is_list = true;
        ls >> p.count_type >> p.type;
        if (typeSize(p.count_type) == 0) throw DataError(path, "unknown PLY list count type in '" + line + "'");
      }
      ls >> p.name;
      if (typeSize(p.type) == 0 || p.name.empty()) throw DataError(path, "unknown PLY property type in '" + line + "'");
      decls.back().props.push_back(p);
    } else if (word == "end_header") {
      break;
    }
  }
  if (line.rfind("end_header", 0) != 0) throw DataError(path, "PLY header does not end (no end_header line)");
  const bool ascii = format == "ascii";
  const bool binary_le = format == "binary_little_endian";
  const bool binary_be = format == "binary_big_endian";
  if (!ascii && !binary_le && !binary_be) throw DataError(path, "unknown PLY format '" + format + "'");
  const bool swap = binary_be;  // this machine is little-endian

  PlyData data;
  for (const auto& d : decls) {
    PlyElement e;
    e.name = d.name;
    e.count = d.count;
    for (const auto& p : d.props) {
      e.property_order.push_back(p.name);
      if (p.is_list) {
        e.list_counts[p.name].reserve(d.count);
      } else {
        e.scalars[p.name].reserve(d.count);
      }
    }
    char buf[8];
    for (std::size_t row = 0; row < d.count; ++row) {
      std::istringstream* ls = nullptr;
      std::istringstream row_stream;
      if (ascii) {
        if (!std::getline(in, line)) throw DataError(path, "PLY file ends early in element '" + d.name + "' (row " + std::to_string(row) + ")");
        row_stream.str(line);
        ls = &row_stream;
      }
      auto readValue = [&](const std::string& type) -> double {
        if (ascii) {
          double v;
          if (!(*ls >> v)) throw DataError(path, "bad value in element '" + d.name + "' row " + std::to_string(row));
          return v;
        }
        const int n = typeSize(type);
        if (!in.read(buf, n)) throw DataError(path, "PLY file is truncated in element '" + d.name + "' (row " + std::to_string(row) + " of " + std::to_string(d.count) + ")");
        return decode(buf, type, swap);
      };
      for (const auto& p : d.props) {
        if (p.is_list) {
          const double c = readValue(p.count_type);
          if (!(c >= 0 && c <= 1e6)) throw DataError(path, "implausible list length in element '" + d.name + "'");
          e.list_counts[p.name].push_back(static_cast<std::uint32_t>(c));
          auto& vals = e.list_values[p.name];
          for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(c); ++k) vals.push_back(clampTo<std::int64_t>(readValue(p.type)));
        } else {
          e.scalars[p.name].push_back(readValue(p.type));
        }
      }
    }
    data.elements.push_back(std::move(e));
  }
  return data;
}

PlyWriter::PlyWriter(const std::string& path) : file_(path), out_(file_.stream()) { header_ = "ply\nformat binary_little_endian 1.0\n"; }
void PlyWriter::comment(const std::string& text) { header_ += "comment " + text + "\n"; }
void PlyWriter::element(const std::string& name, std::size_t count) {
  header_ += "element " + name + " " + std::to_string(count) + "\n";
}
void PlyWriter::property(Type type, const std::string& name) {
  header_ += std::string("property ") + typeName(type) + " " + name + "\n";
}
void PlyWriter::listProperty(Type count_type, Type value_type, const std::string& name) {
  header_ += std::string("property list ") + typeName(count_type) + " " + typeName(value_type) + " " + name + "\n";
}
void PlyWriter::beginData() {
  header_ += "end_header\n";
  out_ << header_;
}
void PlyWriter::flushBuffer() {
  out_.write(buffer_.data(), static_cast<std::streamsize>(used_));
  used_ = 0;
}
void PlyWriter::close() {
  flushBuffer();
  file_.commit();
}

void writeSemanticMeshPly(const std::string& path, const SemanticMesh& mesh) {
  using T = PlyWriter::Type;
  PlyWriter w(path);
  w.comment("semesh semantic mesh: per-vertex and per-face class label and instance");
  w.element("vertex", mesh.vertices.size());
  for (const char* n : {"x", "y", "z", "nx", "ny", "nz"}) w.property(T::Float, n);
  for (const char* n : {"red", "green", "blue"}) w.property(T::UChar, n);
  w.property(T::UShort, "label");
  w.property(T::UInt, "instance");
  w.property(T::Float, "s_sem");
  w.property(T::Float, "s_geom");
  w.element("face", mesh.faces.size());
  w.listProperty(T::UChar, T::Int, "vertex_indices");
  w.property(T::UShort, "label");
  w.property(T::UInt, "instance");
  w.beginData();
  for (const auto& v : mesh.vertices) {
    for (float f : {v.x, v.y, v.z, v.normal_x, v.normal_y, v.normal_z}) w.put(f);
    w.put(v.r);
    w.put(v.g);
    w.put(v.b);
    w.put(v.label);
    w.put(v.instance);
    w.put(v.s_sem);
    w.put(v.s_geom);
  }
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    w.put(static_cast<std::uint8_t>(3));
    for (std::uint32_t idx : mesh.faces[i]) w.put(static_cast<std::int32_t>(idx));
    w.put(i < mesh.face_label.size() ? mesh.face_label[i] : kNoLabel);
    w.put(i < mesh.face_instance.size() ? mesh.face_instance[i] : 0u);
  }
  w.close();
}

SemanticMesh readSemanticMeshPly(const std::string& path) {
  const PlyData data = readPly(path);
  const PlyElement* v = data.find("vertex");
  if (!v) throw DataError(path, "no 'vertex' element");
  for (const char* c : {"x", "y", "z"})
    if (!v->has(c)) throw DataError(path, std::string("vertex property '") + c + "' is missing");
  SemanticMesh m;
  m.vertices.resize(v->count);
  auto col = [&](const char* n) -> const std::vector<double>* { auto it = v->scalars.find(n); return it == v->scalars.end() ? nullptr : &it->second; };
  const auto *x = col("x"), *y = col("y"), *z = col("z"), *nx = col("nx"), *ny = col("ny"), *nz = col("nz");
  const auto *r = col("red"), *g = col("green"), *b = col("blue"), *lab = col("label"), *ins = col("instance");
  const auto *ss = col("s_sem"), *sg = col("s_geom");
  for (std::size_t i = 0; i < v->count; ++i) {
    MeshVertex& mv = m.vertices[i];
    mv.x = static_cast<float>((*x)[i]);
    mv.y = static_cast<float>((*y)[i]);
    mv.z = static_cast<float>((*z)[i]);
    mv.data[3] = 1.0f;
    mv.normal_x = nx ? static_cast<float>((*nx)[i]) : 0.0f;
    mv.normal_y = ny ? static_cast<float>((*ny)[i]) : 0.0f;
    mv.normal_z = nz ? static_cast<float>((*nz)[i]) : 0.0f;
    // Values outside a field's range (a colour of 292, a label of -1, NaN) are clamped:
    // casting them would be undefined behaviour (found by fuzzing).
    mv.r = r ? clampTo<std::uint8_t>((*r)[i]) : 200;
    mv.g = g ? clampTo<std::uint8_t>((*g)[i]) : 200;
    mv.b = b ? clampTo<std::uint8_t>((*b)[i]) : 200;
    mv.label = lab ? clampTo<std::uint16_t>((*lab)[i]) : kNoLabel;
    mv.instance = ins ? clampTo<std::uint32_t>((*ins)[i]) : 0u;
    mv.s_sem = ss ? static_cast<float>((*ss)[i]) : 0.0f;
    mv.s_geom = sg ? static_cast<float>((*sg)[i]) : 0.0f;
  }
  if (const PlyElement* f = data.find("face")) {
    std::string list_name = f->list_counts.count("vertex_indices") ? "vertex_indices" : (f->list_counts.count("vertex_index") ? "vertex_index" : "");
    if (list_name.empty()) throw DataError(path, "faces have no 'vertex_indices' list");
    const auto& counts = f->list_counts.at(list_name);
    static const std::vector<std::int64_t> kNone;
    const auto values_it = f->list_values.find(list_name);  // absent when there are no faces
    const auto& vals = values_it == f->list_values.end() ? kNone : values_it->second;
    auto fl = f->scalars.find("label");
    auto fi = f->scalars.find("instance");
    std::size_t at = 0;
    for (std::size_t i = 0; i < counts.size(); ++i) {
      const std::uint32_t n = counts[i];
      for (std::uint32_t k = 0; k < n; ++k)
        if (vals[at + k] < 0 || static_cast<std::size_t>(vals[at + k]) >= v->count)
          throw DataError(path, "face " + std::to_string(i) + " refers to vertex " + std::to_string(vals[at + k]) + " of " + std::to_string(v->count));
      for (std::uint32_t k = 1; k + 1 < n; ++k) {
        m.faces.push_back({static_cast<std::uint32_t>(vals[at]), static_cast<std::uint32_t>(vals[at + k]), static_cast<std::uint32_t>(vals[at + k + 1])});
        m.face_label.push_back(fl != f->scalars.end() ? clampTo<std::uint16_t>(fl->second[i]) : kNoLabel);
        m.face_instance.push_back(fi != f->scalars.end() ? clampTo<std::uint32_t>(fi->second[i]) : 0u);
      }
      at += n;
    }
  }
  return m;
}

}  // namespace semesh
