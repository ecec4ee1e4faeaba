#include "modeshaper/io/reader.h"

#include <cmath>
#include <sstream>

namespace modeshaper {
namespace {

std::string TypeName(const Json& j) { return j.type_name(); }

double FiniteOrFail(const Reader& r, double v) {
  if (!std::isfinite(v)) r.Fail("must be finite, got " + std::to_string(v), ErrorCode::kNonFinite);
  return v;
}

}  // namespace

std::string EscapePointerToken(std::string_view key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

void Reader::Fail(std::string message, ErrorCode code) const {
  throw JobError(code, path_, (path_.empty() ? std::string("job") : path_) + ": " + message);
}

bool Reader::Has(std::string_view key) const {
  return value_->is_object() && value_->contains(key);
}

Reader Reader::At(std::string_view key) const {
  if (!value_->is_object()) Fail("expected an object, got " + TypeName(*value_));
  auto it = value_->find(key);
  if (it == value_->end()) {
    Reader(*value_, path_ + "/" + EscapePointerToken(key)).Fail("is required");
  }
  return Reader(*it, path_ + "/" + EscapePointerToken(key));
}

std::optional<Reader> Reader::Find(std::string_view key) const {
  if (!value_->is_object()) Fail("expected an object, got " + TypeName(*value_));
  auto it = value_->find(key);
  if (it == value_->end() || it->is_null()) return std::nullopt;
  return Reader(*it, path_ + "/" + EscapePointerToken(key));
}

Reader Reader::At(std::size_t index) const {
  if (!value_->is_array()) Fail("expected an array, got " + TypeName(*value_));
  if (index >= value_->size()) Fail("index " + std::to_string(index) + " out of range");
  return Reader((*value_)[index], path_ + "/" + std::to_string(index));
}

std::size_t Reader::Size() const {
  if (!value_->is_array()) Fail("expected an array, got " + TypeName(*value_));
  return value_->size();
}

double Reader::Number() const {
  if (!value_->is_number()) Fail("expected a number, got " + TypeName(*value_));
  return FiniteOrFail(*this, value_->get<double>());
}

double Reader::Number(std::string_view key, double fallback) const {
  auto r = Find(key);
  return r ? r->Number() : fallback;
}

long long Reader::Integer() const {
  if (value_->is_number_integer()) return value_->get<long long>();
  if (value_->is_number_float()) {
    double v = value_->get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9.0e15) return static_cast<long long>(v);
  }
  Fail("expected an integer, got " + (value_->is_number() ? value_->dump() : TypeName(*value_)));
}

long long Reader::Integer(std::string_view key, long long fallback) const {
  auto r = Find(key);
  return r ? r->Integer() : fallback;
}

bool Reader::Bool(std::string_view key, bool fallback) const {
  auto r = Find(key);
  if (!r) return fallback;
  if (!r->json().is_boolean()) r->Fail("expected a boolean, got " + TypeName(r->json()));
  return r->json().get<bool>();
}

std::string Reader::String() const {
  if (!value_->is_string()) Fail("expected a string, got " + TypeName(*value_));
  return value_->get<std::string>();
}

std::string Reader::String(std::string_view key, std::string fallback) const {
  auto r = Find(key);
  return r ? r->String() : fallback;
}

std::complex<double> Reader::Complex() const {
  if (value_->is_number()) return {Number(), 0.0};
  if (!value_->is_array() || value_->size() != 2) {
    Fail("expected a complex number as [re, im], got " + value_->dump());
  }
  return {At(std::size_t{0}).Number(), At(std::size_t{1}).Number()};
}

std::vector<double> Reader::Numbers() const {
  std::vector<double> out(Size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = At(i).Number();
  return out;
}

Eigen::VectorXd Reader::Vector() const {
  auto v = Numbers();
  return Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::VectorXcd Reader::ComplexVector() const {
  Eigen::VectorXcd out(static_cast<Eigen::Index>(Size()));
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = At(static_cast<std::size_t>(i)).Complex();
  return out;
}

namespace {
template <class Mat, class Get>
Mat ReadMatrix(const Reader& r, Get get) {
  r.OnlyKeys({"rows", "cols", "data"});
  long long rows = r.IntegerIn("rows", 0, 1 << 20);
  long long cols = r.IntegerIn("cols", 0, 1 << 20);
  Reader data = r.At("data");
  if (static_cast<long long>(data.Size()) != rows * cols) {
    data.Fail("has " + std::to_string(data.Size()) + " entries, rows*cols = " +
              std::to_string(rows * cols));
  }
  Mat m(rows, cols);
  for (long long i = 0; i < rows; ++i)
    for (long long j = 0; j < cols; ++j) m(i, j) = get(data.At(static_cast<std::size_t>(i * cols + j)));
  return m;
}
}  // namespace

Eigen::MatrixXd Reader::Matrix() const {
  return ReadMatrix<Eigen::MatrixXd>(*this, [](const Reader& e) { return e.Number(); });
}

Eigen::MatrixXcd Reader::ComplexMatrix() const {
  return ReadMatrix<Eigen::MatrixXcd>(*this, [](const Reader& e) { return e.Complex(); });
}

void Reader::OnlyKeys(std::initializer_list<std::string_view> allowed) const {
  if (!value_->is_object()) Fail("expected an object, got " + TypeName(*value_));
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    bool ok = false;
    for (auto a : allowed) ok = ok || a == it.key();
    if (!ok) {
      std::ostringstream known;
      for (auto a : allowed) known << (known.tellp() > 0 ? ", " : "") << a;
      Reader(*it, path_ + "/" + EscapePointerToken(it.key()))
          .Fail("unknown field (known: " + known.str() + ")");
    }
  }
}

double Reader::Positive(std::string_view key) const {
  Reader r = At(key);
  double v = r.Number();
  if (!(v > 0)) r.Fail("= " + std::to_string(v) + ": must be > 0");
  return v;
}

long long Reader::IntegerIn(std::string_view key, long long lo, long long hi) const {
  Reader r = At(key);
  long long v = r.Integer();
  if (v < lo || v > hi) {
    r.Fail("= " + std::to_string(v) + ": must be in [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]");
  }
  return v;
}

long long Reader::IntegerIn(std::string_view key, long long lo, long long hi,
                            long long fallback) const {
  return Has(key) && !value_->at(key).is_null() ? IntegerIn(key, lo, hi) : fallback;
}

Json ToJson(const std::complex<double>& z) { return Json::array({z.real(), z.imag()}); }

Json ToJson(const Eigen::VectorXd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

Json ToJson(const Eigen::VectorXcd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(ToJson(v(i)));
  return out;
}

Json ToJson(const Eigen::MatrixXd& m) {
  Json data = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) data.push_back(m(i, j));
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", std::move(data)}};
}

Json ToJson(const Eigen::MatrixXcd& m) {
  Json data = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) data.push_back(ToJson(m(i, j)));
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", std::move(data)}};
}

}  // namespace modeshaper
