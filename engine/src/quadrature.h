#pragma once

// Quadrature rules shared by the engine's sources (not part of its interface).

#include <vector>

namespace pelt::engine {

// Gauss-Legendre nodes and weights on [-1, 1] (n >= 1): the roots of P_n by Newton's method from
// Tricomi's initial guesses cos(pi (i + 3/4) / (n + 1/2)), weights 2 / ((1 - x^2) P_n'(x)^2). The n-point
// rule integrates polynomials of degree < 2n exactly.
void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights);

} // namespace pelt::engine
