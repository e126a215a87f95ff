// The dense QP solver area: problem storage, solver, and dump/replay I/O.
#pragma once

#include "ikinqp/qp_io.h"       // IWYU pragma: export
#include "ikinqp/qp_problem.h"  // IWYU pragma: export
#include "ikinqp/qp_solver.h"   // IWYU pragma: export
