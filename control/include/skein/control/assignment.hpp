// Optimal assignment (Kuhn-Munkres, the O(n^2 m) shortest-augmenting-path form with row and
// column potentials): rows (vehicles) to distinct columns (slots) minimizing the summed
// cost. rows <= columns; every row gets a column. Used when a new leader re-assigns the
// followers to the slots that remain (docs/faults.md).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace skein {

/// col[r] for every row r of cost (rows <= cols); throws std::invalid_argument otherwise or
/// for a non-finite cost.
std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost);

}  // namespace skein
