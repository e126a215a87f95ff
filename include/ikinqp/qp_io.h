// Plain-text QP dumps for replay, readable by other solvers' drivers:
//   whitespace-separated numbers, '#' starts a comment to the end of the line, inf/-inf for no
//   bound; per problem "n m", then H (n*n, row-major), g (n), lb (n), ub (n), A (m*n, row-major,
//   absent when m = 0), lbA (m), ubA (m); problems follow one another to the end of the file.
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "ikinqp/qp_problem.h"

namespace ikinqp {

// Writes one problem at full precision (max_digits10), so reading it back is exact. A non-empty
// comment is written first as "# comment" lines. Not for the real-time path (it allocates).
void write_qp(std::ostream& out, const QpProblem& problem, std::string_view comment = {});

// Reads every problem to the end of the stream; each has capacities equal to its sizes.
// Throws std::runtime_error naming the source, line, problem index and what was expected.
std::vector<QpProblem> read_qps(std::istream& in, const std::string& source_name = "<stream>");
std::vector<QpProblem> read_qp_file(const std::string& path);

}  // namespace ikinqp
