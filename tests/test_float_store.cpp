// stored_float() under GCC's SLP vectorizer: this file is compiled with
// -ftree-slp-vectorize, as the sources CMakeLists.txt lists in
// MESHRES_SLP_SOURCES, where a plain cast<float>() then cast<double>() is
// folded back to the unrounded double (core/geometry/float_store.h;
// test_geometry.cpp checks the plain casts where the flag is off).

#include "core/geometry/float_store.h"

#include <doctest/doctest.h>

namespace {

// Two lanes, out of line, fed through volatile loads so that the compiler
// cannot fold the test's constants instead.
[[gnu::noinline]] void round_pair(const double* in, float* stored, double* widened)
{
    const Eigen::Vector3f f = meshres::stored_float(Eigen::Vector3d(in[0], in[1], in[0] + in[1]));
    stored[0] = f[0];
    stored[1] = f[1];
    stored[2] = f[2];
    widened[0] = double(stored[0]);
    widened[1] = double(stored[1]);
    widened[2] = double(stored[2]);
}

} // namespace

TEST_SUITE("geometry")
{
    TEST_CASE("stored_float: the rounded value comes back, with the basic-block vectorizer on")
    {
        static volatile double source[2] = {0.9166666567325592, 0.1};
        const double in[2] = {source[0], source[1]};
        float stored[3];
        double widened[3];
        round_pair(in, stored, widened);
        for (int i = 0; i < 3; ++i)
        {
            CAPTURE(i);
            volatile float reference = float(i < 2 ? in[i] : in[0] + in[1]); // a memory round trip nothing folds
            CHECK(stored[i] == reference);
            CHECK(widened[i] == double(reference));
        }
        CHECK(widened[1] != in[1]); // 0.1 is not a float
        // A collapse's position as shape_change.cpp stores and re-reads it.
        const Eigen::Vector3d p(in[0], in[1], in[0] - 2.6333333551883697);
        const Eigen::Vector3f f = meshres::stored_float(p);
        const Eigen::Vector3d back = f.cast<double>();
        for (int i = 0; i < 3; ++i)
        {
            volatile float reference = float(p[i]);
            CHECK(back[i] == double(reference));
        }
    }
}
