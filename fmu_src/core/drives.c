/* The prescribed drives (girder travel, trolleys) under accelerations held constant over a
 * communication step: the one place of the formulas x(t) = x0 + v0 t + a t^2 / 2. */
#include <float.h>
#include <math.h>

#include "model.h"

/* drives at time t0 + tau; drv0 = (Y, Y', X1, X1', X2, X2') at t0 */
void crane_drives_at(const double *drv0, const double *acc, double tau, double *pos,
                     double *vel)
{
    for (int i = 0; i < 3; i++) {
        pos[i] = drv0[2 * i] + drv0[2 * i + 1] * tau + 0.5 * acc[i] * tau * tau;
        vel[i] = drv0[2 * i + 1] + acc[i] * tau;
    }
}

/* Lowest and highest position over [0, dt] of a drive at x, speed v, acceleration a. */
void crane_drive_range(double x, double v, double a, double dt, double *lo, double *hi)
{
    const double drv0[6] = {x, v, 0, 0, 0, 0}, acc[3] = {a, 0, 0};
    double pos[3], vel[3];
    crane_drives_at(drv0, acc, dt, pos, vel);
    *lo = x < pos[0] ? x : pos[0];
    *hi = x > pos[0] ? x : pos[0];
    if (a != 0 && -v / a > 0 && -v / a < dt) {   /* turns within the step */
        crane_drives_at(drv0, acc, -v / a, pos, vel);
        if (pos[0] < *lo) *lo = pos[0];
        if (pos[0] > *hi) *hi = pos[0];
    }
}

int crane_same_acc(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Whether inputs a are those of b, held: equal to within 8 units in the last place. An
 * importer's input interpolation (fmpy's simulate_fmu) can change a held input by one unit
 * in the last place; counting that as a change would restart the integration there and
 * give that importer other results (1e-8, not 1e-16) than the exact inputs give. The one
 * place of this tolerance is crane_step, which then hands the integrators b itself, so
 * they compare exactly (crane_same_acc). */
int crane_held_acc(const double *a, const double *b)
{
    for (int i = 0; i < 3; i++)
        if (!(fabs(a[i] - b[i]) <= 8 * DBL_EPSILON * fmax(fabs(a[i]), fabs(b[i])))) return 0;
    return 1;
}
