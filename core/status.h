// Errors and status: expected failures (I/O, parse) return a Status naming file, line and what
// was expected; broken contracts throw ContractError carrying the source location (house rule 3).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace unislam {

class Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message), false); }
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const std::string& message() const { return message_; }

 private:
  Status(std::string message, bool ok) : ok_(ok), message_(std::move(message)) {}
  bool ok_ = true;
  std::string message_;
};

// "path:line: what" (line omitted when 0): the one format every parse error uses.
std::string format_error(const std::string& path, int line, const std::string& what);
inline Status error_at(const std::string& path, int line, const std::string& what) {
  return Status::Error(format_error(path, line, what));
}
inline Status error_at(const std::string& path, const std::string& what) {
  return Status::Error(format_error(path, 0, what));
}

// A value or the Status explaining why there is none.
template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT
    if (status_.ok()) status_ = Status::Error("Result constructed from an OK status without value");
  }
  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Status& status() const { return status_; }
  T& value() & { check(); return *value_; }
  const T& value() const& { check(); return *value_; }
  T&& value() && { check(); return std::move(*value_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  void check() const;
  std::optional<T> value_;
  Status status_;
};

// Thrown on a broken contract (a programming error), never for bad input.
class ContractError : public std::logic_error {
 public:
  ContractError(const char* file, int line, const std::string& what);
};

// Thrown by command-line layers to turn a Status into exit code 1 with its message.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const Status& s) : std::runtime_error(s.message()) {}
  explicit InputError(const std::string& m) : std::runtime_error(m) {}
};

[[noreturn]] void throw_contract(const char* file, int line, const std::string& what);

template <class T>
void Result<T>::check() const {
  if (!value_) throw_contract(__FILE__, __LINE__, "Result::value() on error: " + status_.message());
}

// Value of a Result, or throw InputError with its message.
template <class T>
T value_or_throw(Result<T> r) {
  if (!r.ok()) throw InputError(r.status());
  return std::move(r).value();
}
inline void ok_or_throw(const Status& s) {
  if (!s.ok()) throw InputError(s);
}

}  // namespace unislam

#define UNISLAM_CHECK(cond, what)                                           \
  do {                                                                      \
    if (!(cond)) ::unislam::throw_contract(__FILE__, __LINE__, (what));     \
  } while (0)
