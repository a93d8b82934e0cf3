/* Elementary functions with the same bits under every C library (detmath.c). */
#ifndef CRANE_DETMATH_H
#define CRANE_DETMATH_H

/* x^y for x > 0, finite: from IEEE basic operations only */
double crane_det_pow(double x, double y);

#endif
