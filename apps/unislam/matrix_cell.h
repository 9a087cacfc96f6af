// One cell of a planned matrix: its run and evaluations, with the cell's markers (docs/matrix.md).
#pragma once

#include "apps/unislam/commands.h"
#include "matrix/local.h"
#include "matrix/plan.h"

namespace unislam::app {

// Runs cell `index` of `plan` (skipped when done; refused while another process holds it);
// exit code 0, or an InputError after writing the `failed` marker. With `json` stdout gets the
// cell's done marker as one JSON object, with "state": "done" or "done before".
int run_matrix_cell(const matrix::MatrixPlan& plan, int index, bool json = false);

}  // namespace unislam::app
