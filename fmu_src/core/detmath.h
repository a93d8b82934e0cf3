/* Elementary functions with the same bits under every C library and CPU (detmath.c): the
 * core uses these, never the C library's. */
#ifndef CRANE_DETMATH_H
#define CRANE_DETMATH_H

double crane_det_pow(double x, double y);   /* x > 0, finite */
double crane_det_log(double x);             /* x > 0, finite */
double crane_det_exp(double x);
void crane_det_sincos(double x, double *s, double *c);
double crane_det_sin(double x);
double crane_det_cos(double x);
double crane_det_atan2(double y, double x);
double crane_det_asin(double x);            /* |x| <= 1 */

#endif
