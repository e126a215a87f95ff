#include "ikinqp/qp_io.h"

#include <charconv>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace ikinqp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void write_number(std::ostream& out, double value) {
  if (value == kInf) {
    out << "inf";
  } else if (value == -kInf) {
    out << "-inf";
  } else {
    out << value;
  }
}

template <typename Vector>
void write_vector(std::ostream& out, const Vector& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i > 0) {
      out << ' ';
    }
    write_number(out, v[i]);
  }
  out << '\n';
}

// Tokenizer over the whole text that tracks line numbers for error messages.
class Tokens {
 public:
  Tokens(std::string text, std::string source)
      : text_(std::move(text)), source_(std::move(source)) {}

  bool at_end() {
    skip_space_and_comments();
    return pos_ >= text_.size();
  }

  double number(const std::string& what) {
    const std::string_view token = next(what);
    if (token == "inf" || token == "+inf") {
      return kInf;
    }
    if (token == "-inf") {
      return -kInf;
    }
    double value = 0.0;
    const char* first = token.data();
    const char* last = first + token.size();
    if (*first == '+') {
      ++first;
    }
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last) {
      fail(what, "bad number '" + std::string(token) + "'");
    }
    return value;
  }

  int size(const std::string& what) {
    const std::string_view token = next(what);
    int value = 0;
    const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || ptr != token.data() + token.size() || value < 0) {
      fail(what, "bad size '" + std::string(token) + "' (a non-negative integer)");
    }
    return value;
  }

  void set_problem(int index) { problem_ = index; }

  [[noreturn]] void fail(const std::string& what, const std::string& found) const {
    std::ostringstream message;
    message << source_ << ":" << line_ << ": problem " << problem_ << ": expected " << what
            << ", found " << found;
    throw std::runtime_error(message.str());
  }

 private:
  void skip_space_and_comments() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') {
          ++pos_;
        }
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else {
        return;
      }
    }
  }

  std::string_view next(const std::string& what) {
    skip_space_and_comments();
    if (pos_ >= text_.size()) {
      fail(what, "end of file");
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v' || c == '#') {
        break;
      }
      ++pos_;
    }
    return std::string_view(text_).substr(start, pos_ - start);
  }

  std::string text_;
  std::string source_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int problem_ = 0;
};

std::string element(const char* name, Eigen::Index i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

std::string element(const char* name, Eigen::Index i, Eigen::Index j) {
  return std::string(name) + "(" + std::to_string(i) + "," + std::to_string(j) + ")";
}

}  // namespace

void write_qp(std::ostream& out, const QpProblem& problem, std::string_view comment) {
  if (!comment.empty()) {
    std::size_t start = 0;
    while (start <= comment.size()) {
      const std::size_t end = std::min(comment.find('\n', start), comment.size());
      out << "# " << comment.substr(start, end - start) << '\n';
      start = end + 1;
    }
  }
  const auto old_precision = out.precision(std::numeric_limits<double>::max_digits10);
  const int n = problem.n();
  const int m = problem.m();
  out << n << ' ' << m << '\n';
  for (int i = 0; i < n; ++i) {
    write_vector(out, problem.H().row(i));
  }
  write_vector(out, problem.g());
  write_vector(out, problem.lb());
  write_vector(out, problem.ub());
  for (int i = 0; i < m; ++i) {
    write_vector(out, problem.A().row(i));
  }
  if (m > 0) {
    write_vector(out, problem.lbA());
    write_vector(out, problem.ubA());
  }
  out.precision(old_precision);
}

std::vector<QpProblem> read_qps(std::istream& in, const std::string& source_name) {
  std::ostringstream buffer;
  buffer << in.rdbuf();
  Tokens tokens(buffer.str(), source_name);
  std::vector<QpProblem> problems;
  constexpr int kMaxSize = 1 << 16;  // guards against allocating for a corrupt size
  while (!tokens.at_end()) {
    tokens.set_problem(static_cast<int>(problems.size()));
    const int n = tokens.size("n (number of variables)");
    const int m = tokens.size("m (number of rows)");
    if (n > kMaxSize || m > kMaxSize) {
      tokens.fail("n, m <= 65536", "n " + std::to_string(n));
    }
    QpProblem p(n, m);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        p.H()(i, j) = tokens.number(element("H", i, j));
      }
    }
    for (int i = 0; i < n; ++i) {
      p.g()[i] = tokens.number(element("g", i));
    }
    for (int i = 0; i < n; ++i) {
      p.lb()[i] = tokens.number(element("lb", i));
    }
    for (int i = 0; i < n; ++i) {
      p.ub()[i] = tokens.number(element("ub", i));
    }
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) {
        p.A()(i, j) = tokens.number(element("A", i, j));
      }
    }
    for (int i = 0; i < m; ++i) {
      p.lbA()[i] = tokens.number(element("lbA", i));
    }
    for (int i = 0; i < m; ++i) {
      p.ubA()[i] = tokens.number(element("ubA", i));
    }
    problems.push_back(std::move(p));
  }
  return problems;
}

std::vector<QpProblem> read_qp_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot open QP file");
  }
  return read_qps(in, path);
}

}  // namespace ikinqp
