// The Huber form of a squared residual (beyond the paper; LossConfig::huber_depth / huber_rgb):
// rho(e) = e^2 for |e| <= delta, 2 delta |e| - delta^2 beyond, continuous with its slope at
// |e| = delta; delta = 0 is the plain square. The renderer's loss terms are means of rho, and
// their backward takes rho'(e) / 2 (the half slope) where the square took e.
#pragma once

#include <cmath>

namespace unislam::render {

template <class T>
T huber_value(T e, T delta) {
  if (!(delta > 0) || std::abs(e) <= delta) return e * e;
  return T(2) * delta * std::abs(e) - delta * delta;
}

template <class T>
T huber_half_slope(T e, T delta) {
  if (!(delta > 0) || std::abs(e) <= delta) return e;
  return e > 0 ? delta : -delta;
}

}  // namespace unislam::render
