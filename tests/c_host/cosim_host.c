/*
 * A second C host: libcosim's C library (libcosimc.so, shipped in the libcosimpy wheel), driven
 * from C with no Python in the process -- the engine of the libcosim command line and of
 * OSP-based tools.  It loads the .fmu itself (and calls the FMU from its worker threads).
 *
 *   cosim_host [--stop T] [--step H] [--inputs FILE] [--instances N] FMU_FILE EXTRACTED_FOLDER
 *     EXTRACTED_FOLDER gives modelDescription.xml (variable names -> value references).
 *
 * Output as fmi2_host: "# names", then "i,t,v1,..." for every communication point after the
 * first step (libcosim initializes within it); inputs are set with an override manipulator
 * before each step.  Exit status 0 ok, 2 usage, 4 failure.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host_common.h"

typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_slave_s cosim_slave;
typedef struct cosim_observer_s cosim_observer;
typedef struct cosim_manipulator_s cosim_manipulator;

extern cosim_execution *cosim_execution_create(int64_t start_time, int64_t step_size);
extern int cosim_execution_destroy(cosim_execution *);
extern cosim_slave *cosim_local_slave_create(const char *fmu_path, const char *instance_name);
extern int cosim_execution_add_slave(cosim_execution *, cosim_slave *);
extern cosim_observer *cosim_last_value_observer_create(void);
extern int cosim_execution_add_observer(cosim_execution *, cosim_observer *);
extern cosim_manipulator *cosim_override_manipulator_create(void);
extern int cosim_execution_add_manipulator(cosim_execution *, cosim_manipulator *);
extern int cosim_manipulator_slave_set_real(cosim_manipulator *, int slave, const uint32_t vr[], size_t n,
                                            const double values[]);
extern int cosim_execution_step(cosim_execution *, int64_t num_steps);
extern int cosim_observer_slave_get_real(cosim_observer *, int slave, const uint32_t vr[], size_t n,
                                         double values[]);
extern const char *cosim_last_error_message(void);
extern void cosim_log_set_output_level(int level);
extern int cosim_log_setup_simple_console_logging(void);

int main(int argc, char **argv)
{
    double stop = 10.0, step = 0.01;
    const char *inputs = NULL, *fmu = NULL, *dir = NULL;
    int ninst = 1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--stop") && i + 1 < argc) stop = atof(argv[++i]);
        else if (!strcmp(argv[i], "--step") && i + 1 < argc) step = atof(argv[++i]);
        else if (!strcmp(argv[i], "--inputs") && i + 1 < argc) inputs = argv[++i];
        else if (!strcmp(argv[i], "--instances") && i + 1 < argc) ninst = atoi(argv[++i]);
        else if (argv[i][0] != '-' && !fmu) fmu = argv[i];
        else if (argv[i][0] != '-' && !dir) dir = argv[i];
        else { fprintf(stderr, "bad argument %s\n", argv[i]); return 2; }
    }
    if (!fmu || !dir || ninst < 1 || ninst > 8) { fprintf(stderr, "usage: cosim_host [options] FMU DIR\n"); return 2; }
    char path[8192];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    if (parse_model_description(path) != 0) { fprintf(stderr, "cannot read %s\n", path); return 4; }
    if (inputs && read_inputs(inputs) != 0) { fprintf(stderr, "cannot read inputs %s\n", inputs); return 2; }

    cosim_log_setup_simple_console_logging();
    cosim_log_set_output_level(3); /* warnings and errors */
    const int64_t step_ns = (int64_t)(step * 1e9 + 0.5);
    cosim_execution *ex = cosim_execution_create(0, step_ns);
    cosim_observer *obs = cosim_last_value_observer_create();
    cosim_manipulator *man = cosim_override_manipulator_create();
    if (!ex || !obs || !man || cosim_execution_add_observer(ex, obs) != 0 || cosim_execution_add_manipulator(ex, man) != 0) {
        fprintf(stderr, "libcosim: %s\n", cosim_last_error_message());
        return 4;
    }
    int idx[8];
    for (int k = 0; k < ninst; k++) {
        char name[32];
        snprintf(name, sizeof name, "inst%d", k + 1);
        cosim_slave *s = cosim_local_slave_create(fmu, name);
        idx[k] = s ? cosim_execution_add_slave(ex, s) : -1;
        if (idx[k] < 0) { fprintf(stderr, "libcosim: %s\n", cosim_last_error_message()); return 4; }
    }
    unsigned out_vr[4096];
    int nout = 0;
    printf("# ");
    for (int i = 0; i < nvars; i++)
        if (!strcmp(vars[i].causality, "output") && !strcmp(vars[i].type, "Real")) {
            printf("%s%s", nout ? "," : "", vars[i].name);
            out_vr[nout++] = vars[i].vr;
        }
    printf("\n");
    long nsteps = (long)(stop / step + 0.5);
    double y[4096];
    /* libcosim initializes the slaves within the first step and observes after each step:
     * rows start at t = step */
    for (long n = 0; n < nsteps; n++) {
        long r = n < nrows ? n : nrows - 1;
        for (int k = 0; k < ninst && ninputs; k++)
            cosim_manipulator_slave_set_real(man, idx[k], input_vr, (size_t)ninputs, rows + r * ninputs);
        if (cosim_execution_step(ex, 1) != 0) {
            printf("STEP_FAILED %.17g %s\n", n * step, cosim_last_error_message());
            return 4;
        }
        for (int k = 0; k < ninst; k++) {
            if (cosim_observer_slave_get_real(obs, idx[k], out_vr, (size_t)nout, y) != 0) {
                fprintf(stderr, "libcosim: %s\n", cosim_last_error_message());
                return 4;
            }
            printf("%d,%.17g", k + 1, (n + 1) * step);
            for (int j = 0; j < nout; j++) printf(",%.17g", y[j]);
            printf("\n");
        }
    }
    printf("DONE\n");
    fflush(stdout);
    cosim_execution_destroy(ex);
    return 0;
}
