/* Elementary functions from IEEE basic operations only (+ - * /, sqrt, and the exact frexp,
 * ldexp, floor), so that they give the same bits under every C library and on every CPU.
 * The C library's are not correctly rounded everywhere: the Windows C runtime's pow differs
 * from glibc's in the last place, which changed a run by 5e-10, its sin and cos differ too,
 * and glibc itself picks its sin and cos by the CPU (an FMA variant where the CPU has FMA).
 * The results of the core, and the step sizes that decide them, must not depend on either
 * (docs/model.md, "The same bits everywhere"). Accuracy: within 1 ulp of the exact value for sin and cos on
 * the arguments the core meets (|x| < 1e5), a few ulp for the others (tests/model/test_detmath.py). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "detmath.h"

static const double LN2 = 0.6931471805599453;
static const double PI = 3.141592653589793, PI_2 = 1.5707963267948966;

double crane_det_log(double x)
{
    int e;
    double m = frexp(x, &e);
    if (m < 0.7071067811865476) { m *= 2; e--; }
    /* ln m = 2 atanh s, s = (m - 1) / (m + 1), |s| < 0.172 */
    const double s = (m - 1) / (m + 1), s2 = s * s;
    double sum = 0, term = s;
    for (int k = 1; k <= 31; k += 2) { sum += term / k; term *= s2; }
    return 2 * sum + e * LN2;
}

double crane_det_exp(double t)
{
    if (!(t < 709.7)) return t != t ? t : INFINITY;
    if (t < -745.2) return 0;
    /* |r| <= ln(2)/2; ln 2 in two parts (fdlibm's), k times the first exact for |k| < 2^21 */
    static const double LN2_HI = 6.93147180369123816490e-01, LN2_LO = 1.90821492927058770002e-10;
    const double k = floor(t / LN2 + 0.5), r = (t - k * LN2_HI) - k * LN2_LO;
    double ex = 1, p = 1;
    for (int i = 1; i <= 20; i++) { p *= r / i; ex += p; }
    return ldexp(ex, (int)k);
}

/* x^y for x > 0 (finite): exp(y ln x) by the two above, to round-off */
double crane_det_pow(double x, double y)
{
    return crane_det_exp(y * crane_det_log(x));
}

/* ------------------------------------------------------------------ sin, cos */

/* sin and cos of x + y on [-pi/4, pi/4], y a tail below an ulp of x: the kernels of fdlibm
 * (k_sin.c, k_cos.c: minimax polynomials, error below 2^-58) */
static double kernel_sin(double x, double y)
{
    static const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                        S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                        S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
    const double z = x * x, v = z * x, r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    return x - ((z * (0.5 * y - v * r) - y) - v * S1);
}

static double kernel_cos(double x, double y)
{
    static const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                        C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                        C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
    const double z = x * x;
    const double r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    const double hz = 0.5 * z, w = 1 - hz;
    return w + (((1 - w) - hz) + (z * r - x * y));
}

/* the biased exponent of x (0 for zero and subnormals), as fdlibm reads it from the high
 * word: exact and cheaper than frexp */
static int exponent_of(double x)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    return (int)((bits >> 52) & 0x7ff);
}

/* x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4 (about), n mod 4 returned: fdlibm's
 * e_rem_pio2.c for medium arguments, pi/2 in parts of 33 bits so that n times a part is
 * exact for |n| < 2^20, a second and third part only where the first cancelled that many
 * bits of x (the subtraction before is then exact) */
static int reduce(double x, double *y0, double *y1)
{
    static const double INV_PIO2 = 6.36619772367581382433e-01,
                        P1 = 1.57079632673412561417e+00, P1T = 6.07710050650619224932e-11,
                        P2 = 6.07710050630396597660e-11, P2T = 2.02226624879595063154e-21,
                        P3 = 2.02226624871116645580e-21, P3T = 8.47842766036889956997e-32;
    const double fn = floor(x * INV_PIO2 + 0.5);
    if (fn == 0) {   /* |x| < pi/4: nothing to reduce */
        *y0 = x;
        *y1 = 0;
        return 0;
    }
    const int ex = exponent_of(x);
    double r = x - fn * P1, w = fn * P1T, y = r - w;
    if (ex - exponent_of(y) > 16) {
        double t = r;
        w = fn * P2;
        r = t - w;
        w = fn * P2T - ((t - r) - w);
        y = r - w;
        if (ex - exponent_of(y) > 49) {
            t = r;
            w = fn * P3;
            r = t - w;
            w = fn * P3T - ((t - r) - w);
            y = r - w;
        }
    }
    *y0 = y;
    *y1 = (r - y) - w;
    const long n = (long)fn;
    return (int)(((n % 4) + 4) % 4);
}

void crane_det_sincos(double x, double *s, double *c)
{
    if (!(fabs(x) < 1e5)) {   /* not met by the core; the C library's, NaN for NaN and inf */
        *s = sin(x);
        *c = cos(x);
        return;
    }
    double y0, y1;
    const int n = reduce(x, &y0, &y1);
    const double sn = kernel_sin(y0, y1), cs = kernel_cos(y0, y1);
    switch (n) {
    case 0: *s = sn; *c = cs; break;
    case 1: *s = cs; *c = -sn; break;
    case 2: *s = -sn; *c = -cs; break;
    default: *s = -cs; *c = sn; break;
    }
}

double crane_det_sin(double x)
{
    double s, c;
    crane_det_sincos(x, &s, &c);
    return s;
}

double crane_det_cos(double x)
{
    double s, c;
    crane_det_sincos(x, &s, &c);
    return c;
}

/* --------------------------------------------------------------- atan2, asin */

/* atan on [0, 1]: fdlibm's s_atan.c, restricted to that range. Around atan(1/2) and atan(1)
 * the argument is reduced to |t| < 7/16 by one division, and an odd polynomial of degree 23
 * (in two halves, even and odd powers of x^4) follows; the error is below 1 ulp. It replaced
 * two half-angle steps and a 13-term Taylor series (two square roots and 15 divisions, the
 * slowest part of the outputs). */
static double atan_01(double x)
{
    static const double HI[2] = {4.63647609000806093515e-01, 7.85398163397448278999e-01},
                        LO[2] = {2.26987774529616870924e-17, 3.06161699786838301793e-17},
                        T[11] = {3.33333333333329318027e-01, -1.99999999998764832476e-01,
                                 1.42857142725034663711e-01, -1.11111104054623557880e-01,
                                 9.09088713343650656196e-02, -7.69187620504482999495e-02,
                                 6.66107313738753120669e-02, -5.83357013379057348645e-02,
                                 4.97687799461593236017e-02, -3.65315727442169155270e-02,
                                 1.62858201153657823623e-02};
    int id = -1;
    if (x >= 0.6875) {
        id = 1;
        x = (x - 1) / (x + 1);
    } else if (x >= 0.4375) {
        id = 0;
        x = (2 * x - 1) / (2 + x);
    }
    const double z = x * x, w = z * z;
    const double s1 = z * (T[0] + w * (T[2] + w * (T[4] + w * (T[6] + w * (T[8] + w * T[10])))));
    const double s2 = w * (T[1] + w * (T[3] + w * (T[5] + w * (T[7] + w * T[9]))));
    if (id < 0) return x - x * (s1 + s2);
    return HI[id] - ((x * (s1 + s2) - LO[id]) - x);
}

double crane_det_atan2(double y, double x)
{
    if (y != y || x != x) return y + x;
    if (y == 0 && x == 0) return signbit(x) ? (signbit(y) ? -PI : PI) : y;
    const double ay = fabs(y), ax = fabs(x);
    double a;
    if (isinf(ay) || isinf(ax))
        a = isinf(ay) ? (isinf(ax) ? PI_2 / 2 : PI_2) : 0;
    else
        a = ay <= ax ? atan_01(ay / ax) : PI_2 - atan_01(ax / ay);
    if (signbit(x)) a = PI - a;
    return signbit(y) ? -a : a;
}

double crane_det_asin(double x)
{
    if (!(fabs(x) <= 1)) return NAN;
    return crane_det_atan2(x, sqrt((1 - x) * (1 + x)));
}
