// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Rounding a double position to the float32 that is stored, so that code
/// reading it back sees the rounded value.
///
/// GCC 12.2's basic-block (SLP) vectorizer miscompiles
///
///     out[0] = float(p[0]); out[1] = float(p[1]);
///     back[0] = double(out[0]); back[1] = double(out[1]);   // back == p
///
/// (cvtpd2ps for the stores, then a plain copy of p for `back`), and Eigen's
/// p.cast<float>().cast<double>() the same way. The project builds its code
/// with -fno-tree-slp-vectorize (CMakeLists.txt), except the sources listed
/// there as vectorized, which measured faster with it: those round through
/// stored_float(), whose result the optimiser must read back from memory.

#include <Eigen/Core>

namespace meshres {

/// `x` rounded to float32, as a bound or a key is stored.
inline float stored_float(double x)
{
    float f = float(x);
#if defined(__GNUC__)
    asm volatile("" : "+m"(f)); // f may have changed: a later widening reads the stored float
#endif
    return f;
}

/// `p` rounded to float32, as a position is stored.
inline Eigen::Vector3f stored_float(const Eigen::Vector3d& p)
{
    Eigen::Vector3f f = p.cast<float>();
#if defined(__GNUC__)
    asm volatile("" : "+m"(f)); // f may have changed: a later widening reads the stored floats
#endif
    return f;
}

} // namespace meshres
