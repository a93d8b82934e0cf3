/* The instance of the standalone FMU behind both FMI layers (see instance.h). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"

#define MESSAGE_SIZE (CRANE_MESSAGE_SIZE + 512)

const char *const instance_categories[] = {"logStatusWarning", "logStatusError", "logAll", NULL};
enum { CATEGORY_WARNING = 0, CATEGORY_ERROR = 1, CATEGORY_ALL = 2, ALL_CATEGORIES = 7 };

/* ------------------------------------------------------------------------- helpers */

/* x in the fewest significant digits that read back as x ("0.01", "nan", "-inf") */
static const char *real_text(char *buf, size_t size, double x)
{
    for (int digits = 1; digits <= 17; digits++) {
        snprintf(buf, size, "%.*g", digits, x);
        if (!isfinite(x) || strtod(buf, NULL) == x) break;
    }
    return buf;
}

static const crane_variable *variable(const instance *inst, unsigned vr)
{
    const int index = inst->vr_index[vr];
    switch (inst->vr_class[vr]) {
    case CLASS_PAR: return &MODEL_PARAMETERS[index];
    case CLASS_IN: return &MODEL_INPUTS[index];
    default: return &MODEL_OUTPUTS[index];
    }
}

static double *value_slot(instance *inst, unsigned vr)
{
    const int index = inst->vr_index[vr];
    switch (inst->vr_class[vr]) {
    case CLASS_PAR: return &inst->par[index];
    case CLASS_IN: return &inst->in[index];
    default: return &inst->out[index];
    }
}

static void start_values(instance *inst)
{
    for (int i = 0; i < MODEL_NPAR; i++) inst->par[i] = MODEL_PARAMETERS[i].start;
    for (int i = 0; i < MODEL_NIN; i++) inst->in[i] = MODEL_INPUTS[i].start;
    for (int i = 0; i < MODEL_NOUT; i++) inst->out[i] = NAN;
    inst->t0 = 0.0;
    inst->tolerance = 0.0;
    inst->ready = 0;
    inst->mode = MODE_INSTANTIATED;
}

static void map_class(instance *inst, const crane_variable *table, int n, int cls)
{
    for (int i = 0; i < n; i++) {
        inst->vr_class[table[i].vr] = (signed char)cls;
        inst->vr_index[table[i].vr] = (short)i;
    }
}

/* ------------------------------------------------------------------------- life */

instance *instance_new(const char *name, const inst_dialect *dialect, inst_logger *logger,
                       void *logger_env, int logging_on)
{
    instance *inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->name = malloc(strlen(name ? name : "") + 1);
    inst->model = malloc(model_size());
    inst->state = calloc(1, model_state_size());
    if (!inst->name || !inst->model || !inst->state) {
        instance_free(inst);
        return NULL;
    }
    strcpy(inst->name, name ? name : "");
    inst->dialect = dialect;
    inst->logger = logger;
    inst->logger_env = logger_env;
    inst->logging_on = logging_on;
    inst->log_categories = ALL_CATEGORIES;
    memset(inst->vr_class, CLASS_NONE, sizeof inst->vr_class);
    map_class(inst, MODEL_PARAMETERS, MODEL_NPAR, CLASS_PAR);
    map_class(inst, MODEL_INPUTS, MODEL_NIN, CLASS_IN);
    map_class(inst, MODEL_OUTPUTS, MODEL_NOUT, CLASS_OUT);
    start_values(inst);
    return inst;
}

void instance_free(instance *inst)
{
    if (!inst) return;
    free(inst->name);
    free(inst->model);
    free(inst->state);
    free(inst);
}

const char *instance_mode_name(inst_mode mode)
{
    static const char *const names[] = {"instantiated", "initialization", "step", "terminated"};
    return names[mode];
}

/* ------------------------------------------------------------------------- logging */

static void vlog(instance *inst, inst_status status, const char *fmt, va_list ap)
{
    const int category = status >= INST_ERROR ? CATEGORY_ERROR
                         : status == INST_WARNING ? CATEGORY_WARNING : CATEGORY_ALL;
    /* warnings and errors always reach the importer, the rest when it asked for them */
    if (!inst->logger) return;
    if (status == INST_OK && !(inst->logging_on && (inst->log_categories >> category & 1))) return;
    char text[MESSAGE_SIZE];
    vsnprintf(text, sizeof text, fmt, ap);
    inst->logger(inst->logger_env, inst->name, status, instance_categories[category], text);
}

void instance_log(instance *inst, inst_status status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(inst, status, fmt, ap);
    va_end(ap);
}

inst_status instance_error(instance *inst, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(inst, INST_ERROR, fmt, ap);
    va_end(ap);
    return INST_ERROR;
}

inst_status instance_set_debug_logging(instance *inst, const char *fn, int logging_on, size_t n,
                                       const char *const categories[])
{
    unsigned mask = n ? 0 : ALL_CATEGORIES;
    for (size_t i = 0; i < n; i++) {
        int found = -1;
        for (int c = 0; instance_categories[c]; c++)
            if (categories[i] && strcmp(categories[i], instance_categories[c]) == 0) found = c;
        if (found < 0)
            return instance_error(inst, "%s: unknown log category \"%s\" (this FMU's are "
                                  "logStatusWarning, logStatusError, logAll)", fn,
                                  categories[i] ? categories[i] : "(null)");
        mask |= 1u << found;
    }
    inst->logging_on = logging_on;
    inst->log_categories = mask;
    return INST_OK;
}

/* ------------------------------------------------------------------------- the model */

/* A message for one call of the core: cleared, so that a function that reports nothing
 * leaves no warning behind. */
static crane_message *fresh(crane_message *msg)
{
    memset(msg, 0, sizeof *msg);
    msg->parameter = -1;
    return msg;
}

/* Log the core's warning, if it gave one; the status it makes. */
static inst_status core_warning(instance *inst, const char *fn, const crane_message *msg)
{
    if (!msg->warning) return INST_OK;
    instance_log(inst, INST_WARNING, "%s: %s", fn, msg->text);
    return INST_WARNING;
}

/* The model prepared from the current parameters and its initial state at t0, with the
 * initial outputs: done once, again only if a parameter or t0 changed since. */
static inst_status ensure_model(instance *inst, const char *fn)
{
    if (inst->ready && inst->model_t0 == inst->t0 && inst->model_tolerance == inst->tolerance
        && memcmp(inst->model_par, inst->par, sizeof inst->par) == 0)
        return INST_OK;
    crane_message msg;
    inst_status status = INST_OK;
    inst->ready = 0;   /* the model and state change below; ready only when both are done */
    if (model_prepare(inst->model, inst->par, fresh(&msg)) != CRANE_OK)
        return instance_error(inst, "%s: initialization failed: %s", fn, msg.text);
    status = core_warning(inst, fn, &msg);
    if (inst->tolerance > 0) {   /* checked (and any clamping logged) by instance_set_tolerance */
        model_set_tolerance(inst->model, inst->tolerance, fresh(&msg));
        instance_log(inst, INST_OK, "%s: %s (the importer's tolerance)", fn, msg.text);
    }
    if (model_initialize(inst->model, inst->t0, inst->state, fresh(&msg)) != CRANE_OK)
        return instance_error(inst, "%s: initialization failed: %s", fn, msg.text);
    if (core_warning(inst, fn, &msg) > status) status = INST_WARNING;
    double out[MODEL_NOUT];
    if (model_outputs(inst->model, inst->state, out, fresh(&msg)) != CRANE_OK)
        return instance_error(inst, "%s: initialization failed: %s", fn, msg.text);
    memcpy(inst->out, out, sizeof out);
    memcpy(inst->model_par, inst->par, sizeof inst->par);
    inst->model_t0 = inst->t0;
    inst->model_tolerance = inst->tolerance;
    inst->ready = 1;
    char summary[256];
    model_summary(inst->model, inst->par, summary, sizeof summary);
    instance_log(inst, INST_OK, "%s: model prepared (%s), initial state at t = %g s", fn, summary,
                 inst->t0);
    return status;
}

/* ------------------------------------------------------------------------- variables */

static int is_time(const instance *inst, unsigned vr)
{
    return inst->dialect->time_vr >= 0 && vr == (unsigned long)inst->dialect->time_vr;
}

/* the time of the instance (s): its state's, or the start time before there is one */
static double current_time(const instance *inst)
{
    return inst->ready ? model_time(inst->state) : inst->t0;
}

double instance_time(const instance *inst) { return current_time(inst); }

/* Every value reference exists and is of this kind; INST_OK or the logged error. */
static inst_status check_refs(instance *inst, const char *fn, int kind, const unsigned *vr,
                              size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (is_time(inst, vr[i])) {
            if (kind == CRANE_REAL) continue;
            return instance_error(inst, "%s: variable time (value reference %u) is %s, not %s", fn,
                                  vr[i], inst->dialect->kind[CRANE_REAL], inst->dialect->kind[kind]);
        }
        if (vr[i] >= MODEL_NVARS || inst->vr_class[vr[i]] == CLASS_NONE)
            return instance_error(inst, "%s: no variable has value reference %u", fn, vr[i]);
        const crane_variable *v = variable(inst, vr[i]);
        if ((int)v->kind != kind)
            return instance_error(inst, "%s: variable %s (value reference %u) is %s, not %s", fn,
                                  v->name, vr[i], inst->dialect->kind[v->kind],
                                  inst->dialect->kind[kind]);
    }
    return INST_OK;
}

/* whether vr is an output (time, the independent variable, is not) */
static int is_output(const instance *inst, unsigned vr)
{
    return !is_time(inst, vr) && inst->vr_class[vr] == CLASS_OUT;
}

inst_status instance_get(instance *inst, const char *fn, int kind, const unsigned *vr, size_t n,
                         double *values)
{
    inst_status status = check_refs(inst, fn, kind, vr, n);
    if (status != INST_OK) return status;
    for (size_t i = 0; i < n; i++) {
        if (!is_output(inst, vr[i]) || inst->mode != MODE_INSTANTIATED) continue;
        return instance_error(inst, "%s: output %s is computed in initialization mode: read it "
                              "after %sEnterInitializationMode", fn, variable(inst, vr[i])->name,
                              inst->dialect->prefix);
    }
    if (inst->mode == MODE_INITIALIZATION)   /* the initial unknowns, for the values set so far */
        for (size_t i = 0; i < n; i++)
            if (is_output(inst, vr[i])) {
                status = ensure_model(inst, fn);
                if (status > INST_WARNING) return status;
                break;
            }
    for (size_t i = 0; i < n; i++)
        values[i] = is_time(inst, vr[i]) ? current_time(inst) : *value_slot(inst, vr[i]);
    return status;
}

inst_status instance_set(instance *inst, const char *fn, int kind, const unsigned *vr, size_t n,
                         const double *values)
{
    char text[32];
    inst_status status = check_refs(inst, fn, kind, vr, n);
    if (status != INST_OK) return status;
    for (size_t i = 0; i < n; i++) {
        if (is_time(inst, vr[i]))
            return instance_error(inst, "%s: time is the independent variable and cannot be set",
                                  fn);
        const crane_variable *v = variable(inst, vr[i]);
        switch (inst->vr_class[vr[i]]) {
        case CLASS_OUT:
            return instance_error(inst, "%s: %s is an output and cannot be set", fn, v->name);
        case CLASS_PAR:
            if (inst->mode > MODE_INITIALIZATION)
                return instance_error(inst, "%s: parameter %s is fixed: it can be set only before "
                                      "%s (tried %s)", fn, v->name, inst->dialect->exit_init,
                                      real_text(text, sizeof text, values[i]));
            break;
        default:
            if (inst->mode == MODE_TERMINATED)
                return instance_error(inst, "%s: input %s cannot be set in terminated mode", fn,
                                      v->name);
        }
    }
    for (size_t i = 0; i < n; i++)
        *value_slot(inst, vr[i]) = kind == CRANE_BOOLEAN ? (values[i] != 0.0) : values[i];
    return INST_OK;
}

inst_status instance_wrong_type(instance *inst, const char *fn, const char *type,
                                const unsigned *vr, size_t n)
{
    if (n == 0) return INST_OK;   /* no variables: nothing to do */
    const unsigned r = vr[0];
    if (is_time(inst, r))
        return instance_error(inst, "%s: variable time (value reference %u) is %s, not %s", fn, r,
                              inst->dialect->kind[CRANE_REAL], type);
    if (r >= MODEL_NVARS || inst->vr_class[r] == CLASS_NONE)
        return instance_error(inst, "%s: no variable has value reference %u", fn, r);
    const crane_variable *v = variable(inst, r);
    return instance_error(inst, "%s: variable %s (value reference %u) is %s, not %s", fn, v->name,
                          r, inst->dialect->kind[v->kind], type);
}

/* ------------------------------------------------------------------------- life cycle */

static inst_status wrong_mode(instance *inst, const char *fn, const char *hint)
{
    return instance_error(inst, "%s called in %s mode; %s", fn, instance_mode_name(inst->mode),
                          hint);
}

inst_status instance_setup(instance *inst, const char *fn, double start_time)
{
    char text[32];
    if (inst->mode != MODE_INSTANTIATED)
        return wrong_mode(inst, fn, "the start time is set once, before initialization");
    if (!isfinite(start_time))
        return instance_error(inst, "%s: start time %s s is not finite", fn,
                              real_text(text, sizeof text, start_time));
    inst->t0 = start_time;
    return INST_OK;
}

inst_status instance_set_tolerance(instance *inst, const char *fn, int defined, double tolerance)
{
    if (!defined) {
        inst->tolerance = 0.0;
        return INST_OK;
    }
    crane_message msg;
    if (model_set_tolerance(NULL, tolerance, fresh(&msg)) != CRANE_OK)
        return instance_error(inst, "%s: %s", fn, msg.text);
    inst->tolerance = tolerance;
    return core_warning(inst, fn, &msg);
}

inst_status instance_enter_initialization(instance *inst, const char *fn)
{
    if (inst->mode != MODE_INSTANTIATED)
        return wrong_mode(inst, fn, "it follows instantiation (or a reset)");
    inst->mode = MODE_INITIALIZATION;
    return INST_OK;
}

inst_status instance_exit_initialization(instance *inst, const char *fn)
{
    if (inst->mode != MODE_INITIALIZATION)
        return wrong_mode(inst, fn, "it ends initialization mode");
    const inst_status status = ensure_model(inst, fn);
    if (status > INST_WARNING) return status;
    inst->mode = MODE_STEP;
    return status;
}

inst_status instance_do_step(instance *inst, const char *fn, double t, double h, double *t_reached)
{
    char a[32], b[32];
    *t_reached = current_time(inst);
    if (inst->mode != MODE_STEP) {
        char hint[96];
        snprintf(hint, sizeof hint, "call it after %s", inst->dialect->exit_init);
        return wrong_mode(inst, fn, hint);
    }
    if (!(h >= 0.0 && isfinite(h)))
        return instance_error(inst, "%s: invalid communication step size %s s", fn,
                              real_text(a, sizeof a, h));
    const double now = model_time(inst->state);
    /* the importer's time may differ from the FMU's by rounding of its own sums */
    if (!(fabs(t - now) <= 1e-9 * fmax(1.0, fabs(now))))
        return instance_error(inst, "%s at t = %s s, but the FMU is at t = %s s", fn,
                              real_text(a, sizeof a, t), real_text(b, sizeof b, now));
    if (h == 0.0) return INST_OK;
    crane_message msg;
    if (model_step(inst->model, inst->state, t, h, inst->in, inst->out, fresh(&msg)) != CRANE_OK)
        return instance_error(inst, "%s from t = %s s failed: %s", fn, real_text(a, sizeof a, t),
                              msg.text);
    *t_reached = model_time(inst->state);
    return core_warning(inst, fn, &msg);
}

inst_status instance_terminate(instance *inst, const char *fn)
{
    if (inst->mode != MODE_STEP) return wrong_mode(inst, fn, "it ends step mode");
    inst->mode = MODE_TERMINATED;
    return INST_OK;
}

inst_status instance_reset(instance *inst, const char *fn)
{
    start_values(inst);
    instance_log(inst, INST_OK, "%s: back to the start values, instantiated mode", fn);
    return INST_OK;
}

/* ------------------------------------------------------------------------- saved states */

struct inst_saved {
    int mode, ready;
    double t0, model_t0, tolerance, model_tolerance;
    double par[MODEL_NPAR], in[MODEL_NIN], out[MODEL_NOUT], model_par[MODEL_NPAR];
    double state[];   /* the core's state, model_state_size() bytes (doubles: aligned) */
};

static size_t saved_size(void) { return sizeof(inst_saved) + model_state_size(); }

inst_status instance_get_state(instance *inst, const char *fn, inst_saved **saved)
{
    inst_saved *s = *saved ? *saved : malloc(saved_size());
    if (!s) return instance_error(inst, "%s: out of memory", fn);
    s->mode = (int)inst->mode;
    s->ready = inst->ready;
    s->t0 = inst->t0;
    s->model_t0 = inst->model_t0;
    s->tolerance = inst->tolerance;
    s->model_tolerance = inst->model_tolerance;
    memcpy(s->par, inst->par, sizeof s->par);
    memcpy(s->in, inst->in, sizeof s->in);
    memcpy(s->out, inst->out, sizeof s->out);
    memcpy(s->model_par, inst->model_par, sizeof s->model_par);
    memcpy(s->state, inst->state, model_state_size());
    *saved = s;
    return INST_OK;
}

inst_status instance_set_state(instance *inst, const char *fn, const inst_saved *s)
{
    crane_message msg;
    model_t *prepared = NULL;
    if (!s) return instance_error(inst, "%s: no state given (NULL)", fn);
    if (s->ready) {
        /* a state of other parameters brings its own model: prepared anew (the same
         * parameters give the same model), kept only if the state is one of it */
        if (!inst->ready || inst->model_tolerance != s->model_tolerance
            || memcmp(inst->model_par, s->model_par, sizeof s->model_par) != 0) {
            prepared = malloc(model_size());
            if (!prepared) return instance_error(inst, "%s: out of memory", fn);
            if (model_prepare(prepared, s->model_par, fresh(&msg)) != CRANE_OK
                || (s->model_tolerance > 0
                    && model_set_tolerance(prepared, s->model_tolerance, fresh(&msg))
                       != CRANE_OK)) {
                free(prepared);
                return instance_error(inst, "%s: the state's parameters are rejected: %s", fn,
                                      msg.text);
            }
        }
        if (model_check_state(prepared ? prepared : inst->model, (const model_state_t *)s->state, fresh(&msg))
            != CRANE_OK) {
            free(prepared);
            return instance_error(inst, "%s: the model rejected the state: %s", fn, msg.text);
        }
        if (prepared) {
            free(inst->model);
            inst->model = prepared;
        }
        memcpy(inst->state, s->state, model_state_size());
        memcpy(inst->model_par, s->model_par, sizeof s->model_par);
        inst->model_t0 = s->model_t0;
        inst->model_tolerance = s->model_tolerance;
    }
    inst->ready = s->ready;
    inst->mode = (inst_mode)s->mode;
    inst->t0 = s->t0;
    inst->tolerance = s->tolerance;
    memcpy(inst->par, s->par, sizeof s->par);
    memcpy(inst->in, s->in, sizeof s->in);
    memcpy(inst->out, s->out, sizeof s->out);
    return INST_OK;
}

void instance_free_state(inst_saved *saved) { free(saved); }

/* Serialized: a header that says whose state it is, the saved state, and a checksum.
 *   magic (32 bytes), format version, variable layout (a hash of every variable's name,
 *   type and value reference), MODEL_NPAR, MODEL_NIN, MODEL_NOUT (uint32 each), model size,
 *   state size (uint64 each), then the inst_saved bytes (x86-64 byte order and layout, the
 *   same on Linux and Windows), then the CRC-32 of every byte before it (uint32).
 * Format 2 added the checksum: without it a few flipped bytes in the parameters or the
 * integrator's data were accepted and the next steps returned garbage with status OK. The
 * checksum is over bytes only, so it holds whatever the core's state contains. */
static const char MAGIC[32] = MODEL_MAGIC;
enum { FORMAT_VERSION = 2, HEADER_SIZE = 32 + 6 * 4 + 2 * 8, CHECKSUM_SIZE = 4 };

/* CRC-32 of ISO 3309 / ITU-T V.42 (zlib's crc32, reflected polynomial 0xEDB88320, initial
 * and final XOR 0xFFFFFFFF), bit by bit: a state is serialized rarely, and a table would
 * be 1 KB of code for 36 KB of data. It detects every error of 1 to 3 bits and every burst
 * up to 32 bits, and any other corruption with probability 1 - 2^-32. */
static uint32_t crc32_of(const unsigned char *bytes, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        crc ^= bytes[i];
        for (int bit = 0; bit < 8; bit++) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xFFFFFFFFu;
}

static uint32_t layout_hash(void)
{
    uint32_t h = 2166136261u;   /* FNV-1a */
    const crane_variable *tables[3] = {MODEL_PARAMETERS, MODEL_INPUTS, MODEL_OUTPUTS};
    const int counts[3] = {MODEL_NPAR, MODEL_NIN, MODEL_NOUT};
    for (int t = 0; t < 3; t++)
        for (int i = 0; i < counts[t]; i++) {
            char line[512];
            snprintf(line, sizeof line, "%s:%d:%u\n", tables[t][i].name, (int)tables[t][i].kind,
                     tables[t][i].vr);
            for (const char *c = line; *c; c++) h = (h ^ (unsigned char)*c) * 16777619u;
        }
    return h;
}

typedef struct {
    uint32_t version, layout, npar, nin, nout, reserved;
    uint64_t model_size, state_size;
} header_fields;

static header_fields this_header(void)
{
    header_fields f = {FORMAT_VERSION, layout_hash(), MODEL_NPAR, MODEL_NIN, MODEL_NOUT, 0,
                       model_size(), model_state_size()};
    return f;
}

size_t instance_serialized_size(void) { return HEADER_SIZE + saved_size() + CHECKSUM_SIZE; }

inst_status instance_serialize(instance *inst, const char *fn, const inst_saved *saved,
                               unsigned char *bytes, size_t size)
{
    if (!saved) return instance_error(inst, "%s: no state given (NULL)", fn);
    if (size != instance_serialized_size())
        return instance_error(inst, "%s: a serialized state takes %zu bytes, not %zu", fn,
                              instance_serialized_size(), size);
    const header_fields f = this_header();
    memcpy(bytes, MAGIC, 32);
    memcpy(bytes + 32, &f.version, 6 * 4);
    memcpy(bytes + 32 + 6 * 4, &f.model_size, 2 * 8);
    memcpy(bytes + HEADER_SIZE, saved, saved_size());
    const uint32_t crc = crc32_of(bytes, size - CHECKSUM_SIZE);
    memcpy(bytes + size - CHECKSUM_SIZE, &crc, CHECKSUM_SIZE);
    return INST_OK;
}

static inst_status other_version(instance *inst, const char *fn, const header_fields *f)
{
    const header_fields mine = this_header();
    return instance_error(
        inst, "%s: the state was serialized by another version of this FMU (state format %u, "
        "variable layout %08x, %u parameters, %u inputs, %u outputs, model %llu bytes, state "
        "%llu bytes; this FMU: %u, %08x, %u, %u, %u, %llu, %llu): restore it with the FMU "
        "that saved it", fn, (unsigned)f->version, (unsigned)f->layout, (unsigned)f->npar,
        (unsigned)f->nin, (unsigned)f->nout, (unsigned long long)f->model_size,
        (unsigned long long)f->state_size, (unsigned)mine.version, (unsigned)mine.layout,
        (unsigned)mine.npar, (unsigned)mine.nin, (unsigned)mine.nout,
        (unsigned long long)mine.model_size, (unsigned long long)mine.state_size);
}

/* The checks in this order: whose bytes (magic), which format (the version says how long a
 * state is and whether it has a checksum), all of it there (size), intact (checksum), then
 * of this build (layout, sizes) and sane (mode). A failure touches neither inst nor *saved. */
inst_status instance_deserialize(instance *inst, const char *fn, const unsigned char *bytes,
                                 size_t size, inst_saved **saved)
{
    if (!bytes || size < HEADER_SIZE || memcmp(bytes, MAGIC, 32) != 0)
        return instance_error(inst, "%s: the bytes are not a serialized state of this FMU", fn);
    header_fields f;
    const header_fields mine = this_header();
    memcpy(&f.version, bytes + 32, 6 * 4);
    memcpy(&f.model_size, bytes + 32 + 6 * 4, 2 * 8);
    if (f.version != mine.version) return other_version(inst, fn, &f);
    if (size != instance_serialized_size())
        return instance_error(inst, "%s: a serialized state of this FMU has %zu bytes, not %zu "
                              "(truncated or corrupt)", fn, instance_serialized_size(), size);
    uint32_t crc;
    memcpy(&crc, bytes + size - CHECKSUM_SIZE, CHECKSUM_SIZE);
    const uint32_t actual = crc32_of(bytes, size - CHECKSUM_SIZE);
    if (crc != actual)
        return instance_error(inst, "%s: corrupt serialized state: its checksum (CRC-32 %08x) "
                              "does not match its bytes (%08x); nothing was restored", fn,
                              (unsigned)crc, (unsigned)actual);
    if (f.layout != mine.layout || f.npar != mine.npar || f.nin != mine.nin
        || f.nout != mine.nout || f.model_size != mine.model_size
        || f.state_size != mine.state_size)
        return other_version(inst, fn, &f);
    int mode, ready;
    memcpy(&mode, bytes + HEADER_SIZE + offsetof(inst_saved, mode), sizeof mode);
    memcpy(&ready, bytes + HEADER_SIZE + offsetof(inst_saved, ready), sizeof ready);
    if (mode < MODE_INSTANTIATED || mode > MODE_TERMINATED || (ready != 0 && ready != 1))
        return instance_error(inst, "%s: corrupt serialized state (mode %d, ready %d)", fn, mode,
                              ready);
    inst_saved *s = *saved ? *saved : malloc(saved_size());
    if (!s) return instance_error(inst, "%s: out of memory", fn);
    memcpy(s, bytes + HEADER_SIZE, saved_size());
    *saved = s;
    return INST_OK;
}
