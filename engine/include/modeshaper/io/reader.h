#pragma once
// Reads a job's JSON with the JSON pointer of every field at hand, so that each bad input is
// reported as a typed error naming that field. Reading never does numerical work.
#include <complex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "modeshaper/error.h"

namespace modeshaper {

using Json = nlohmann::json;

class Reader {
 public:
  Reader(const Json& value, std::string path) : value_(&value), path_(std::move(path)) {}

  const Json& json() const { return *value_; }
  const std::string& path() const { return path_; }
  bool Has(std::string_view key) const;

  // Child access; throws kInvalidSpec naming the missing or mistyped field.
  Reader At(std::string_view key) const;
  Reader At(std::size_t index) const;
  std::optional<Reader> Find(std::string_view key) const;
  std::size_t Size() const;  // array length (throws if not an array)

  double Number() const;
  double Number(std::string_view key) const { return At(key).Number(); }
  double Number(std::string_view key, double fallback) const;
  long long Integer() const;
  long long Integer(std::string_view key) const { return At(key).Integer(); }
  long long Integer(std::string_view key, long long fallback) const;
  bool Bool(std::string_view key, bool fallback) const;
  std::string String() const;
  std::string String(std::string_view key) const { return At(key).String(); }
  std::string String(std::string_view key, std::string fallback) const;

  std::complex<double> Complex() const;  // [re, im] pair, or a bare number
  std::vector<double> Numbers() const;
  Eigen::VectorXd Vector() const;
  Eigen::VectorXcd ComplexVector() const;
  Eigen::MatrixXd Matrix() const;    // {"rows","cols","data":[row-major]}
  Eigen::MatrixXcd ComplexMatrix() const;  // data holds [re, im] pairs

  // Rejects object keys outside `allowed`, so that a misspelt option is an error, not ignored.
  void OnlyKeys(std::initializer_list<std::string_view> allowed) const;

  [[noreturn]] void Fail(std::string message, ErrorCode code = ErrorCode::kInvalidSpec) const;
  // Range checks, each reporting field, value and rule.
  double Positive(std::string_view key) const;
  long long IntegerIn(std::string_view key, long long lo, long long hi) const;
  long long IntegerIn(std::string_view key, long long lo, long long hi, long long fallback) const;

 private:
  const Json* value_;
  std::string path_;
};

// Writers for the same formats.
// A key as one JSON Pointer token (RFC 6901: "~" -> "~0", "/" -> "~1").
std::string EscapePointerToken(std::string_view key);

Json ToJson(const std::complex<double>& z);
Json ToJson(const Eigen::VectorXd& v);
Json ToJson(const Eigen::VectorXcd& v);
Json ToJson(const Eigen::MatrixXd& m);
Json ToJson(const Eigen::MatrixXcd& m);

}  // namespace modeshaper
