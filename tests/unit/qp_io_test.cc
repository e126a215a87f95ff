#include "ikinqp/qp_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

QpProblem random_problem(std::mt19937& rng, int n, int m) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 3);
  QpProblem p(n, m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      p.H()(i, j) = normal(rng) * 1e-7 + normal(rng);
    }
    p.g()[i] = normal(rng) * 1e12;
    p.lb()[i] = kind(rng) == 0 ? -kInf : normal(rng) / 3.0;
    p.ub()[i] = kind(rng) == 0 ? kInf : p.lb()[i] + 1.0 / 7.0;
  }
  for (int r = 0; r < m; ++r) {
    for (int j = 0; j < n; ++j) {
      p.A()(r, j) = normal(rng) * 1e-300;
    }
    p.lbA()[r] = kind(rng) == 0 ? -kInf : normal(rng);
    p.ubA()[r] = kind(rng) == 0 ? kInf : 5e-324;  // the smallest denormal
  }
  return p;
}

// Bitwise equality: max_digits10 must reproduce every double exactly.
bool identical(const QpProblem& a, const QpProblem& b) {
  return a.n() == b.n() && a.m() == b.m() && a.H() == b.H() && a.g() == b.g() && a.lb() == b.lb() &&
         a.ub() == b.ub() && a.A() == b.A() && a.lbA() == b.lbA() && a.ubA() == b.ubA();
}

TEST(QpIo, RoundTripIsExact) {
  std::mt19937 rng(17);
  std::vector<QpProblem> written;
  std::ostringstream out;
  const int sizes[][2] = {{3, 4}, {1, 0}, {7, 12}, {0, 0}, {14, 30}};
  for (const auto& size : sizes) {
    written.push_back(random_problem(rng, size[0], size[1]));
    write_qp(out, written.back(), "cycle 12\nsecond comment line");
  }
  std::istringstream in(out.str());
  const std::vector<QpProblem> read = read_qps(in, "dump.qp");
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t k = 0; k < read.size(); ++k) {
    EXPECT_TRUE(identical(read[k], written[k])) << k;
  }
  EXPECT_NE(out.str().find("# second comment line\n"), std::string::npos);
  EXPECT_NE(out.str().find("-inf"), std::string::npos);
}

TEST(QpIo, ReadsHandWrittenFormat) {
  std::istringstream in(
      "# two variables, one row\n"
      "2 1\n"
      "2 0   0 2   # H\n"
      "-2 -4\n"
      "-inf 0\n"
      "inf 1.5\n"
      "1 1\n"
      "-inf\n"
      "4\n"
      "1 0  3  -1  2  +inf\n");  // second problem: n = 1, m = 0
  const auto problems = read_qps(in);
  ASSERT_EQ(problems.size(), 2U);
  EXPECT_EQ(problems[0].H()(1, 1), 2.0);
  EXPECT_EQ(problems[0].lb()[0], -kInf);
  EXPECT_EQ(problems[0].ub()[1], 1.5);
  EXPECT_EQ(problems[0].ubA()[0], 4.0);
  EXPECT_EQ(problems[1].n(), 1);
  EXPECT_EQ(problems[1].m(), 0);
  EXPECT_EQ(problems[1].g()[0], -1.0);
  EXPECT_EQ(problems[1].ub()[0], kInf);
}

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    read_qps(in, "bad.qp");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(QpIo, ErrorsNameWhatAndWhere) {
  const std::string valid = "1 0\n1\n0\n-inf\ninf\n";
  EXPECT_EQ(error_of(valid + "2 0\n1 0\n0 1\n1 2\n"),
            "bad.qp:10: problem 1: expected lb[0], found end of file");
  EXPECT_EQ(error_of("2 1\n1 0\n0 x1\n"),
            "bad.qp:3: problem 0: expected H(1,1), found bad number 'x1'");
  EXPECT_EQ(error_of("-1 0\n"),
            "bad.qp:1: problem 0: expected n (number of variables), found bad size '-1' (a "
            "non-negative integer)");
  EXPECT_EQ(error_of("1 2.5\n"),
            "bad.qp:1: problem 0: expected m (number of rows), found bad size '2.5' (a "
            "non-negative integer)");
  EXPECT_EQ(error_of("1 1\n1\n0\n0\n1\n2\n-inf\n"),
            "bad.qp:8: problem 0: expected ubA[0], found end of file");
  EXPECT_EQ(error_of("1 0\n1\n0\n0\n1e999x\n"),
            "bad.qp:5: problem 0: expected ub[0], found bad number '1e999x'");
  EXPECT_THROW(read_qp_file("/nonexistent/file.qp"), std::runtime_error);
}

TEST(QpIo, FileRoundTrip) {
  std::mt19937 rng(3);
  const QpProblem p = random_problem(rng, 5, 6);
  const std::string path = std::string(IKINQP_BINARY_DIR) + "/qp_io_test.qp";
  {
    std::ofstream out(path);
    write_qp(out, p);
    write_qp(out, p, "again");
  }
  const auto problems = read_qp_file(path);
  ASSERT_EQ(problems.size(), 2U);
  EXPECT_TRUE(identical(problems[0], p));
  EXPECT_TRUE(identical(problems[1], p));
}

}  // namespace
}  // namespace ikinqp
