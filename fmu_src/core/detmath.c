/* Elementary functions with the same bits under every C library (the results, and the step
 * sizes they decide, must not depend on the machine: README, "Reproducible"). */
#include <math.h>

#include "detmath.h"

/* x^y for x > 0 (finite) from IEEE basic operations only (frexp and ldexp are exact), so
 * that the step sizes, and with them the results, are the same bits under every C library:
 * pow is not correctly rounded everywhere (the Windows C runtime's differs from glibc's in
 * the last place, which changed a run by 5e-10). ln by the atanh series on [0.71, 1.41),
 * exp by Taylor on |r| <= ln(2)/2; both to round-off. */
double crane_det_pow(double x, double y)
{
    static const double LN2 = 0.6931471805599453;
    int e;
    double m = frexp(x, &e);
    if (m < 0.7071067811865476) { m *= 2; e--; }
    const double s = (m - 1) / (m + 1), s2 = s * s;
    double sum = 0, term = s;
    for (int k = 1; k <= 31; k += 2) { sum += term / k; term *= s2; }
    const double t = y * (2 * sum + e * LN2);
    const double k = floor(t / LN2 + 0.5), r = t - k * LN2;
    double ex = 1, p = 1;
    for (int i = 1; i <= 20; i++) { p *= r / i; ex += p; }
    return ldexp(ex, (int)k);
}
