// ziggurat.hpp - the layers of the 256-layer ziggurat for the standard normal (Marsaglia
// and Tsang 2000), the table Rng::normals samples from (sampler.cpp).
//
// Under f(x) = exp(-x^2 / 2), x >= 0, lie 256 layers of equal area v. Layer i >= 1 is the
// rectangle [0, x[i]] x [f(x[i]), f(x[i+1])] with r = x[1] > x[2] > ... > x[256] = 0;
// layer 0 is the strip [0, r] x [0, f(r)] together with the tail x > r, drawn as a
// rectangle of pseudo-width x[0] = v / f(r). A draw picks a layer and a point z uniform
// on [0, x[i]]: z < x[i+1] lies under f in every layer (98.5 % of draws); else
// layer 0 samples the tail and the others test a uniform height in the layer against f(z).
// That is exact rejection sampling whatever the rounding of the table, provided all
// layers have the same area: r is the root of that closure condition (the top layer's
// area x[255] (1 - f(x[255])) equals v), and test_ziggurat.cpp checks it.
#pragma once

namespace hgp {

struct Ziggurat {
  static constexpr int kLayers = 256;
  // r, the start of the tail (the closure root, found by bisection in long double).
  static constexpr double kTailStart = 3.6541528853610088;
  double area = 0;               // v = r f(r) + integral of f beyond r
  double edge[kLayers + 1];      // x[i], the layers' right edges
  double height[kLayers + 1];    // f(x[i])
};

// The table, built once (in long double, then rounded) when the library loads.
const Ziggurat& ziggurat();

}  // namespace hgp
