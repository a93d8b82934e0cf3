/* Messages of the core: what failed, naming the variable and what to change. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

int crane_fail(crane_message *msg, int status, int parameter, const char *fmt, ...)
{
    if (msg) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg->text, sizeof msg->text, fmt, ap);
        va_end(ap);
        msg->status = status;
        msg->warning = 0;
        msg->parameter = parameter;
    }
    return status;
}

/* x as Python's repr writes a float: the shortest digits that read back as x, fixed-point
 * for decimal exponents in [-4, 16), with ".0" on whole numbers (so a message shows the
 * value the user typed, e.g. "-1.0", "1050000000.0", "1e-300", "nan"). */
void crane_format_real(char *buf, size_t size, double x)
{
    if (isnan(x)) { snprintf(buf, size, "nan"); return; }
    if (isinf(x)) { snprintf(buf, size, x > 0 ? "inf" : "-inf"); return; }
    int p = 1;
    for (; p < 17; p++) {
        snprintf(buf, size, "%.*e", p - 1, x);
        if (strtod(buf, NULL) == x) break;
    }
    snprintf(buf, size, "%.*e", p - 1, x);
    const int exponent = atoi(strchr(buf, 'e') + 1);
    if (exponent < -4 || exponent >= 16) return;   /* %e writes what repr writes */
    const int decimals = p - 1 - exponent > 0 ? p - 1 - exponent : 0;
    snprintf(buf, size, "%.*f", decimals, x);
    if (!strchr(buf, '.')) strncat(buf, ".0", size - strlen(buf) - 1);
}

int crane_all_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

const char *crane_status_text(int status)
{
    switch (status) {
    case CRANE_OK: return "ok";
    case CRANE_NONFINITE: return "a non-finite value appeared in the state or the inputs";
    case CRANE_STEP_UNDERFLOW: return "the step size fell below round-off (the solution diverges or is too stiff)";
    case CRANE_TOO_MANY_STEPS: return "too many integration steps in one call";
    case CRANE_SINGULAR_MASS: return "the mass matrix lost positive definiteness";
    case CRANE_SINGULAR_CONSTRAINT: return "the lug-distance constraint became singular";
    case CRANE_SWING_OVER: return "a rope swung beyond the model's range of swing angles";
    case CRANE_PROJECTION: return "the state could not be projected back onto the lug-distance constraint";
    case CRANE_BAD_INPUT: return "an input is not finite";
    case CRANE_BAD_TIME: return "the end time is not a finite time after the current time";
    case CRANE_TROLLEY1_OFF: return "trolley 1 would leave the girder";
    case CRANE_TROLLEY2_OFF: return "trolley 2 would leave the girder";
    case CRANE_BAD_PARAMETER: return "a parameter is out of its range";
    case CRANE_NO_STATIC_SOLUTION: return "no initial state satisfies the lug-distance constraint and statics";
    case CRANE_BAD_STATE: return "not a state of this model";
    case CRANE_OUT_OF_RANGE: return "the motion left the model's range of validity";
    default: return "unknown failure";
    }
}
