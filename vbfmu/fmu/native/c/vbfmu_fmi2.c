/* vbfmu native FMUs: the generic FMI 2.0 Co-Simulation layer.
 *
 * One file for every native FMU: the model (vbfmu_model, generated model.c) supplies the
 * variable table and its unit data, the unit kernel (vehicle, bridge or road) the
 * physics. This layer owns everything FMI: the call sequence, values by value
 * reference, parameter checks, the lazy output evaluation, input and output derivatives,
 * FMU state and its serialization, and messages. All instance data is in one
 * vb_instance_t, allocated through the host's callbacks: instances are independent.
 *
 * Behaviour (the pythonfmu FMUs' behaviour, models/vbfmu_slave.py):
 * - outputs are computed when read after a change (a parameter, an input when the unit
 *   has direct feedthrough or before initialization, a step); before initialization
 *   they are computed from the start parameters, NaN if those are invalid;
 * - units without direct feedthrough (the bridge) compute their outputs at the end of
 *   fmi2ExitInitializationMode and of each step; setting an input then leaves them;
 * - fmi2ExitInitializationMode returns fmi2Error and logs the reason when a Real
 *   parameter is not finite, violates its bound, or the physics cannot be built;
 * - fmi2DoStep returns fmi2Discard and logs the reason, the state unchanged, for a
 *   non-finite input, a step size that is not > 0, or a failing step; the instance stays
 *   usable (the host may fix the input and step again).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vbfmu_runtime.h"

#define CAT_ERROR "logStatusError"
#define CAT_DISCARD "logStatusDiscard"
#define CAT_WARNING "logStatusWarning"
#define CAT_ALL "logAll"

static const char *const CATEGORIES[] = {"logStatusWarning", "logStatusDiscard",
                                         "logStatusError", "logStatusFatal", "logAll"};

/* ---------------------------------------------------------------------------------- */
/* helpers                                                                             */
/* ---------------------------------------------------------------------------------- */

void *vb_calloc(vb_instance_t *S, size_t n, size_t size)
{
    return S->allocate(n ? n : 1, size ? size : 1);
}

void vb_free(vb_instance_t *S, void *p)
{
    if (p) S->release(p);
}

void vb_fail(vb_instance_t *S, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(S->msg, sizeof S->msg, fmt, ap);
    va_end(ap);
}

void vb_repr(double x, char *buf, size_t size)
{
    int d;
    if (isnan(x)) {
        snprintf(buf, size, "nan");
        return;
    }
    if (isinf(x)) {
        snprintf(buf, size, x > 0 ? "inf" : "-inf");
        return;
    }
    if (x == 0.0) {
        snprintf(buf, size, signbit(x) ? "-0.0" : "0.0");
        return;
    }
    if (fabs(x) >= 1e-4 && fabs(x) < 1e16) {
        for (d = 0; d <= 24; d++) {
            snprintf(buf, size, "%.*f", d, x);
            if (strtod(buf, NULL) == x) break;
        }
        if (!strchr(buf, '.') && strlen(buf) + 2 < size) strcat(buf, ".0");
    } else {
        for (d = 0; d <= 16; d++) {
            snprintf(buf, size, "%.*e", d, x);
            if (strtod(buf, NULL) == x) break;
        }
    }
}

void vb_g(double x, char *buf, size_t size)
{
    if (isnan(x))
        snprintf(buf, size, "nan");
    else if (isinf(x))
        snprintf(buf, size, x > 0 ? "inf" : "-inf");
    else
        snprintf(buf, size, "%g", x);
}

static void vlog(vb_instance_t *S, fmi2Status status, const char *category, const char *fmt,
                 va_list ap)
{
    char text[2048], escaped[4096];
    size_t i, j = 0;
    if (!S->logger) return;
    if (status == fmi2OK && !S->logging_on) return;  /* problems are always reported */
    vsnprintf(text, sizeof text, fmt, ap);
    /* the logger's message is a printf format: keep '%' literal */
    for (i = 0; text[i] && j + 2 < sizeof escaped; i++) {
        escaped[j++] = text[i];
        if (text[i] == '%') escaped[j++] = '%';
    }
    escaped[j] = '\0';
    S->logger(S->env, S->name ? S->name : "", status, category, escaped);
}

static void logmsg(vb_instance_t *S, fmi2Status status, const char *category, const char *fmt,
                   ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void logmsg(vb_instance_t *S, fmi2Status status, const char *category, const char *fmt,
                   ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(S, status, category, fmt, ap);
    va_end(ap);
}

static fmi2Status error(vb_instance_t *S, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static fmi2Status error(vb_instance_t *S, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(S, fmi2Error, CAT_ERROR, fmt, ap);
    va_end(ap);
    return fmi2Error;
}

static const char *state_name(int state)
{
    switch (state) {
    case VB_INSTANTIATED: return "instantiated";
    case VB_INIT_MODE: return "initialization mode";
    case VB_STEP_COMPLETE: return "step complete";
    case VB_TERMINATED: return "terminated";
    case VB_ERROR: return "error";
    default: return "unknown";
    }
}

/* where each function may be called */
#define ANY_STATE (VB_INSTANTIATED | VB_INIT_MODE | VB_STEP_COMPLETE | VB_TERMINATED | VB_ERROR)
#define MASK_SetupExperiment VB_INSTANTIATED
#define MASK_EnterInitializationMode VB_INSTANTIATED
#define MASK_ExitInitializationMode VB_INIT_MODE
#define MASK_Terminate (VB_STEP_COMPLETE | VB_ERROR)
#define MASK_Get (VB_INIT_MODE | VB_STEP_COMPLETE | VB_TERMINATED | VB_ERROR)
#define MASK_Set (VB_INSTANTIATED | VB_INIT_MODE | VB_STEP_COMPLETE)
#define MASK_FMUstate ANY_STATE
#define MASK_SetRealInputDerivatives (VB_INSTANTIATED | VB_INIT_MODE | VB_STEP_COMPLETE)
#define MASK_GetRealOutputDerivatives (VB_STEP_COMPLETE | VB_TERMINATED | VB_ERROR)
#define MASK_DoStep VB_STEP_COMPLETE
#define MASK_Status (VB_STEP_COMPLETE | VB_TERMINATED | VB_ERROR)

static int allowed(vb_instance_t *S, const char *fn, int mask)
{
    if (S->core.state & mask) return 1;
    error(S, "%s: illegal call sequence (the FMU is in state '%s')", fn,
          state_name(S->core.state));
    return 0;
}

#define BEGIN(fn, mask)                                                                    \
    vb_instance_t *S = (vb_instance_t *)c;                                                 \
    if (!S) return fmi2Error;                                                              \
    if (!allowed(S, fn, mask)) return fmi2Error

static double *value_ptr(vb_instance_t *S, const vb_variable_t *v)
{
    switch (v->causality) {
    case VB_PARAMETER: return S->par + v->slot;
    case VB_INPUT: return S->in + v->slot;
    default: return S->out + v->slot;
    }
}

static const vb_unit_ops_t *unit_ops(int kind)
{
    switch (kind) {
    case VB_UNIT_VEHICLE: return &vb_vehicle_ops;
    case VB_UNIT_BRIDGE: return &vb_bridge_ops;
    case VB_UNIT_ROAD: return &vb_road_ops;
    case VB_UNIT_IMPULSE: return &vb_impulse_ops;
    default: return NULL;
    }
}

/* ---------------------------------------------------------------------------------- */
/* parameters, setup, outputs                                                          */
/* ---------------------------------------------------------------------------------- */

static void reset_values(vb_instance_t *S)
{
    const vb_model_t *m = S->model;
    unsigned int i;
    memset(&S->core, 0, sizeof S->core);
    S->core.state = VB_INSTANTIATED;
    S->core.dirty = 1;
    memset(S->dyn, 0, sizeof(double) * S->ndyn);
    for (i = 0; i < m->nvars; i++) {
        const vb_variable_t *v = &m->vars[i];
        if (v->causality != VB_OUTPUT) *value_ptr(S, v) = v->start;
    }
    S->setup_valid = 0;
}

/* the table's bounds, in table order (pythonfmu checks them in registration order) */
static int check_bounds(vb_instance_t *S)
{
    const vb_model_t *m = S->model;
    unsigned int i;
    int b;
    for (i = 0; i < m->nvars; i++) {
        const vb_variable_t *v = &m->vars[i];
        const double x = S->par[v->slot];
        if (v->causality != VB_PARAMETER || v->type != VB_REAL || !v->bound_mask) continue;
        for (b = VB_GT; b <= VB_LE; b++) {
            int ok;
            char val[64];
            if (!(v->bound_mask & (1u << b))) continue;
            switch (b) {
            case VB_GT: ok = x > v->bound[b]; break;
            case VB_GE: ok = x >= v->bound[b]; break;
            case VB_LT: ok = x < v->bound[b]; break;
            default: ok = x <= v->bound[b]; break;
            }
            if (!ok) {
                vb_repr(x, val, sizeof val);
                vb_fail(S, "parameter %s = %s %s", v->name, val, v->bound_text[b]);
                return 1;
            }
        }
    }
    return 0;
}

/* derive the physics unless it was derived for the current parameters */
static int ensure_setup(vb_instance_t *S)
{
    const size_t np = sizeof(double) * (size_t)S->model->npar;
    if (S->setup_valid && memcmp(S->setup_par, S->par, np) == 0) return 0;
    S->setup_valid = 0;
    S->msg[0] = '\0';
    if (check_bounds(S) || S->ops->setup(S)) return 1;
    memcpy(S->setup_par, S->par, np);
    S->setup_valid = 1;
    return 0;
}

static void refresh(vb_instance_t *S)
{
    int i;
    if (!S->core.initialized) {   /* outputs read before initialization */
        if (ensure_setup(S)) {
            for (i = 0; i < S->model->nout; i++) S->out[i] = NAN;
            S->core.dirty = 0;
            return;
        }
        S->ops->init_state(S);
    }
    memcpy(S->snap, S->in, sizeof(double) * (size_t)S->model->nin);
    S->ops->outputs(S);
    S->core.dirty = 0;
}

/* ---------------------------------------------------------------------------------- */
/* inquire, logging, instantiate                                                       */
/* ---------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    size_t i, k;
    BEGIN("fmi2SetDebugLogging", ANY_STATE);
    for (i = 0; i < nCategories; i++) {
        int known = 0;
        if (!categories || !categories[i]) return error(S, "fmi2SetDebugLogging: NULL category");
        for (k = 0; k < sizeof CATEGORIES / sizeof CATEGORIES[0]; k++)
            if (strcmp(categories[i], CATEGORIES[k]) == 0) known = 1;
        if (!known)
            return error(S, "fmi2SetDebugLogging: unknown log category '%s'", categories[i]);
    }
    S->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

static void free_instance(vb_instance_t *S)
{
    fmi2CallbackFreeMemory release = S->release;
    if (S->ops && S->work) S->ops->destroy(S);
    vb_free(S, S->setup_par);
    vb_free(S, S->dyn);
    vb_free(S, S->name);
    release(S);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    const vb_model_t *m = &vbfmu_model;
    vb_instance_t tmp, *S;
    size_t n;
    (void)fmuResourceLocation;   /* a native FMU needs no resources */
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              CAT_ERROR, "fmi2Instantiate: allocateMemory and freeMemory "
                              "callbacks are required");
        return NULL;
    }
    memset(&tmp, 0, sizeof tmp);
    tmp.logger = functions->logger;
    tmp.env = functions->componentEnvironment;
    tmp.name = (char *)(instanceName ? instanceName : "");
    if (!instanceName || !instanceName[0]) {
        error(&tmp, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        error(&tmp, "fmi2Instantiate: %s is a Co-Simulation FMU (no Model Exchange)",
              m->model_identifier);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, m->guid) != 0) {
        error(&tmp, "fmi2Instantiate: GUID %s does not match this FMU's %s",
              fmuGUID ? fmuGUID : "(null)", m->guid);
        return NULL;
    }
    if (!unit_ops(m->kind)) {
        error(&tmp, "fmi2Instantiate: unknown unit kind %d", m->kind);
        return NULL;
    }
    S = (vb_instance_t *)functions->allocateMemory(1, sizeof(vb_instance_t));
    if (!S) {
        error(&tmp, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(S, 0, sizeof *S);
    S->model = m;
    S->ops = unit_ops(m->kind);
    S->logger = functions->logger;
    S->allocate = functions->allocateMemory;
    S->release = functions->freeMemory;
    S->env = functions->componentEnvironment;
    S->logging_on = loggingOn != fmi2False;
    n = strlen(instanceName);
    S->name = (char *)vb_calloc(S, n + 1, 1);
    S->nst = S->ops->nstate(m);
    S->ndyn = (size_t)m->npar + 2 * (size_t)m->nin + (size_t)m->nout + (size_t)S->nst;
    S->dyn = (double *)vb_calloc(S, S->ndyn, sizeof(double));
    S->setup_par = (double *)vb_calloc(S, (size_t)m->npar, sizeof(double));
    if (!S->name || !S->dyn || !S->setup_par || S->ops->create(S)) {
        error(&tmp, "fmi2Instantiate: out of memory");
        free_instance(S);
        return NULL;
    }
    memcpy(S->name, instanceName, n + 1);
    S->par = S->dyn;
    S->in = S->par + m->npar;
    S->out = S->in + m->nin;
    S->snap = S->out + m->nout;
    S->st = S->snap + m->nin;
    reset_values(S);
    return S;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (c) free_instance((vb_instance_t *)c);
}

/* ---------------------------------------------------------------------------------- */
/* life cycle                                                                          */
/* ---------------------------------------------------------------------------------- */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    BEGIN("fmi2SetupExperiment", MASK_SetupExperiment);
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    S->core.t = startTime;
    S->core.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    BEGIN("fmi2EnterInitializationMode", MASK_EnterInitializationMode);
    S->core.state = VB_INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    const vb_model_t *m;
    unsigned int i;
    BEGIN("fmi2ExitInitializationMode", MASK_ExitInitializationMode);
    m = S->model;
    for (i = 0; i < m->nvars; i++) {
        const vb_variable_t *v = &m->vars[i];
        if (v->causality == VB_PARAMETER && v->type == VB_REAL && !isfinite(S->par[v->slot])) {
            char val[64];
            vb_repr(S->par[v->slot], val, sizeof val);
            S->core.state = VB_ERROR;
            return error(S, "parameter %s = %s is not finite", v->name, val);
        }
    }
    if (ensure_setup(S)) {
        S->core.state = VB_ERROR;
        if (strstr(S->msg, "parameter")) return error(S, "%s", S->msg);
        return error(S, "invalid parameter (%s)", S->msg);
    }
    S->ops->init_state(S);
    S->core.initialized = 1;
    S->core.dirty = 1;
    if (!S->ops->feedthrough) refresh(S);
    S->core.state = VB_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    BEGIN("fmi2Terminate", MASK_Terminate);
    S->core.state = VB_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    BEGIN("fmi2Reset", ANY_STATE);
    reset_values(S);
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------- */
/* values                                                                              */
/* ---------------------------------------------------------------------------------- */

static fmi2Status check_vrs(vb_instance_t *S, const char *fn, const fmi2ValueReference vr[],
                            size_t nvr, const void *values, int type, int *any_output)
{
    const vb_model_t *m = S->model;
    size_t i;
    *any_output = 0;
    if (nvr == 0) return fmi2OK;
    if (!vr || !values) return error(S, "%s: NULL argument", fn);
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v;
        if (vr[i] >= m->nvars) return error(S, "%s: unknown value reference %u", fn, vr[i]);
        v = &m->vars[vr[i]];
        if (v->type != type)
            return error(S, "%s: variable %s (value reference %u) is a %s", fn, v->name, vr[i],
                         v->type == VB_REAL ? "Real" : "Boolean");
        if (v->causality == VB_OUTPUT) *any_output = 1;
    }
    return fmi2OK;
}

static fmi2Status check_settable(vb_instance_t *S, const char *fn,
                                 const fmi2ValueReference vr[], size_t nvr)
{
    size_t i;
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v = &S->model->vars[vr[i]];
        if (v->causality == VB_OUTPUT)
            return error(S, "%s: %s is an output and cannot be set", fn, v->name);
        if (v->causality == VB_PARAMETER && S->core.state == VB_STEP_COMPLETE)
            return error(S, "%s: parameter %s has variability fixed and cannot be set after "
                            "initialization", fn, v->name);
    }
    return fmi2OK;
}

static void mark_set(vb_instance_t *S, const vb_variable_t *v)
{
    if (v->causality == VB_PARAMETER || S->ops->feedthrough || !S->core.initialized)
        S->core.dirty = 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    size_t i;
    int any_output;
    BEGIN("fmi2GetReal", MASK_Get);
    if (check_vrs(S, "fmi2GetReal", vr, nvr, value, VB_REAL, &any_output)) return fmi2Error;
    if (any_output && S->core.dirty) refresh(S);
    for (i = 0; i < nvr; i++) value[i] = *value_ptr(S, &S->model->vars[vr[i]]);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    size_t i;
    int any_output, hi = -1;   /* the largest input slot set */
    BEGIN("fmi2SetReal", MASK_Set);
    if (check_vrs(S, "fmi2SetReal", vr, nvr, value, VB_REAL, &any_output)) return fmi2Error;
    if (check_settable(S, "fmi2SetReal", vr, nvr)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v = &S->model->vars[vr[i]];
        *value_ptr(S, v) = value[i];
        mark_set(S, v);
        if (v->causality == VB_INPUT && v->slot > hi) hi = v->slot;
    }
    /* inputs that act when set (the vehicle's impulses) */
    if (hi >= 0 && S->core.initialized && S->ops->inputs_set && S->ops->inputs_set(S, hi))
        S->core.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    size_t i;
    int any_output;
    BEGIN("fmi2GetBoolean", MASK_Get);
    if (check_vrs(S, "fmi2GetBoolean", vr, nvr, value, VB_BOOLEAN, &any_output))
        return fmi2Error;
    for (i = 0; i < nvr; i++)
        value[i] = *value_ptr(S, &S->model->vars[vr[i]]) != 0.0 ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    size_t i;
    int any_output;
    BEGIN("fmi2SetBoolean", MASK_Set);
    if (check_vrs(S, "fmi2SetBoolean", vr, nvr, value, VB_BOOLEAN, &any_output))
        return fmi2Error;
    if (check_settable(S, "fmi2SetBoolean", vr, nvr)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v = &S->model->vars[vr[i]];
        *value_ptr(S, v) = value[i] != fmi2False ? 1.0 : 0.0;
        mark_set(S, v);
    }
    return fmi2OK;
}

static fmi2Status no_such_type(vb_instance_t *S, const char *fn, const char *type,
                               const fmi2ValueReference vr[], size_t nvr)
{
    if (nvr == 0) return fmi2OK;
    return error(S, "%s: the FMU has no %s variables (value reference %u)", fn, type,
                 vr ? vr[0] : 0u);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    BEGIN("fmi2GetInteger", MASK_Get);
    (void)value;
    return no_such_type(S, "fmi2GetInteger", "Integer", vr, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    BEGIN("fmi2SetInteger", MASK_Set);
    (void)value;
    return no_such_type(S, "fmi2SetInteger", "Integer", vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    BEGIN("fmi2GetString", MASK_Get);
    (void)value;
    return no_such_type(S, "fmi2GetString", "String", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    BEGIN("fmi2SetString", MASK_Set);
    (void)value;
    return no_such_type(S, "fmi2SetString", "String", vr, nvr);
}

/* ---------------------------------------------------------------------------------- */
/* FMU state: the core and the block of doubles, bit for bit                           */
/* ---------------------------------------------------------------------------------- */

typedef struct {
    char magic[8];
    unsigned int model_hash;   /* GUID and sizes: a state fits only its own model */
    unsigned int ndyn;
    vb_core_t core;
} vb_state_head_t;

static unsigned int model_hash(const vb_instance_t *S)
{
    unsigned int h = 2166136261u;
    const char *p;
    for (p = S->model->guid; *p; p++) h = (h ^ (unsigned char)*p) * 16777619u;
    return (h ^ (unsigned int)S->ndyn) * 16777619u;
}

static size_t state_size(const vb_instance_t *S)
{
    return sizeof(vb_state_head_t) + sizeof(double) * S->ndyn;
}

static void state_store(const vb_instance_t *S, unsigned char *blob)
{
    vb_state_head_t head;
    memset(&head, 0, sizeof head);
    memcpy(head.magic, "VBFMUST", 8);
    head.model_hash = model_hash(S);
    head.ndyn = (unsigned int)S->ndyn;
    head.core = S->core;
    memcpy(blob, &head, sizeof head);
    memcpy(blob + sizeof head, S->dyn, sizeof(double) * S->ndyn);
}

static int state_check(vb_instance_t *S, const char *fn, const unsigned char *blob,
                       size_t size)
{
    vb_state_head_t head;
    if (!blob || size < sizeof head) {
        error(S, "%s: not a vbfmu FMU state (too short)", fn);
        return 1;
    }
    memcpy(&head, blob, sizeof head);
    if (memcmp(head.magic, "VBFMUST", 8) != 0 || head.model_hash != model_hash(S) ||
        head.ndyn != S->ndyn || size < state_size(S)) {
        error(S, "%s: the FMU state is not one of this model (%s)", fn,
              S->model->model_identifier);
        return 1;
    }
    return 0;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    unsigned char *blob;
    BEGIN("fmi2GetFMUstate", MASK_FMUstate);
    if (!FMUstate) return error(S, "fmi2GetFMUstate: NULL argument");
    blob = (unsigned char *)*FMUstate;
    if (!blob) {
        blob = (unsigned char *)vb_calloc(S, state_size(S), 1);
        if (!blob) return error(S, "fmi2GetFMUstate: out of memory");
    } else if (state_check(S, "fmi2GetFMUstate", blob, state_size(S))) {
        return fmi2Error;
    }
    state_store(S, blob);
    *FMUstate = blob;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    const unsigned char *blob = (const unsigned char *)FMUstate;
    vb_state_head_t head;
    BEGIN("fmi2SetFMUstate", MASK_FMUstate);
    if (state_check(S, "fmi2SetFMUstate", blob, state_size(S))) return fmi2Error;
    memcpy(&head, blob, sizeof head);
    S->core = head.core;
    memcpy(S->dyn, blob + sizeof head, sizeof(double) * S->ndyn);
    if (S->core.initialized && ensure_setup(S)) {
        S->core.state = VB_ERROR;
        return error(S, "fmi2SetFMUstate: invalid parameter (%s)", S->msg);
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2FreeFMUstate", MASK_FMUstate);
    if (!FMUstate) return fmi2OK;
    vb_free(S, *FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    BEGIN("fmi2SerializedFMUstateSize", MASK_FMUstate);
    if (!size) return error(S, "fmi2SerializedFMUstateSize: NULL argument");
    if (state_check(S, "fmi2SerializedFMUstateSize", (const unsigned char *)FMUstate,
                    state_size(S)))
        return fmi2Error;
    *size = state_size(S);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    BEGIN("fmi2SerializeFMUstate", MASK_FMUstate);
    if (state_check(S, "fmi2SerializeFMUstate", (const unsigned char *)FMUstate, state_size(S)))
        return fmi2Error;
    if (!serializedState || size < state_size(S))
        return error(S, "fmi2SerializeFMUstate: buffer of %lu bytes, %lu needed",
                     (unsigned long)size, (unsigned long)state_size(S));
    memcpy(serializedState, FMUstate, state_size(S));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    unsigned char *blob;
    BEGIN("fmi2DeSerializeFMUstate", MASK_FMUstate);
    if (!FMUstate) return error(S, "fmi2DeSerializeFMUstate: NULL argument");
    if (state_check(S, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size))
        return fmi2Error;
    blob = (unsigned char *)*FMUstate;
    if (!blob) {
        blob = (unsigned char *)vb_calloc(S, state_size(S), 1);
        if (!blob) return error(S, "fmi2DeSerializeFMUstate: out of memory");
    }
    memcpy(blob, serializedState, state_size(S));
    *FMUstate = blob;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    BEGIN("fmi2GetDirectionalDerivative", ANY_STATE);
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return error(S, "fmi2GetDirectionalDerivative: not provided by this FMU "
                    "(providesDirectionalDerivative = false)");
}

/* ---------------------------------------------------------------------------------- */
/* co-simulation                                                                       */
/* ---------------------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    const vb_model_t *m;
    size_t i;
    BEGIN("fmi2SetRealInputDerivatives", MASK_SetRealInputDerivatives);
    m = S->model;
    if (nvr == 0) return fmi2OK;
    if (!vr || !order || !value) return error(S, "fmi2SetRealInputDerivatives: NULL argument");
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v;
        if (vr[i] >= m->nvars)
            return error(S, "fmi2SetRealInputDerivatives: unknown value reference %u", vr[i]);
        v = &m->vars[vr[i]];
        if (v->causality != VB_INPUT || v->type != VB_REAL)
            return error(S, "fmi2SetRealInputDerivatives: %s is not a Real input", v->name);
        if (order[i] < 1)
            return error(S, "fmi2SetRealInputDerivatives: order %d of %s (orders start at 1)",
                         (int)order[i], v->name);
    }
    /* canInterpolateInputs holds for every Real input: a derivative the step's input
     * polynomial (value + rate tau + rate2 tau^2 / 2) has a slot for is stored (for a rate
     * input der_X, order 1 is the second rate of X); the others - orders above 2, the
     * rates of positions, speeds, impulses, the third rate of X - do not enter the step
     * and are accepted unused, so a host may pass every order it has for every input */
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v = &m->vars[vr[i]];
        if (order[i] > 2 || v->der_slot[order[i] - 1] < 0) continue;
        S->in[v->der_slot[order[i] - 1]] = value[i];
        mark_set(S, v);
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    const vb_model_t *m;
    size_t i;
    BEGIN("fmi2GetRealOutputDerivatives", MASK_GetRealOutputDerivatives);
    m = S->model;
    if (nvr == 0) return fmi2OK;
    if (!vr || !order || !value) return error(S, "fmi2GetRealOutputDerivatives: NULL argument");
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v;
        if (vr[i] >= m->nvars)
            return error(S, "fmi2GetRealOutputDerivatives: unknown value reference %u", vr[i]);
        v = &m->vars[vr[i]];
        if (v->causality != VB_OUTPUT || v->type != VB_REAL)
            return error(S, "fmi2GetRealOutputDerivatives: %s is not a Real output", v->name);
        if (order[i] < 1 || order[i] > 2)
            return error(S, "fmi2GetRealOutputDerivatives: order %d of %s requested; "
                            "maxOutputDerivativeOrder is 2", (int)order[i], v->name);
    }
    if (S->core.dirty) refresh(S);
    for (i = 0; i < nvr; i++) {
        const vb_variable_t *v = &m->vars[vr[i]];
        S->msg[0] = '\0';
        if (S->ops->output_derivative(S, v->slot, (int)order[i], &value[i]))
            return error(S, "fmi2GetRealOutputDerivatives: order %d of %s: %s", (int)order[i],
                         v->name, S->msg);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    const vb_model_t *m;
    unsigned int i;
    BEGIN("fmi2DoStep", MASK_DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    m = S->model;
    for (i = 0; i < m->nvars; i++) {
        const vb_variable_t *v = &m->vars[i];
        if (v->causality == VB_INPUT && !isfinite(S->in[v->slot])) break;
    }
    if (i < m->nvars) {   /* list every non-finite input, then refuse */
        char list[1024], val[64];
        size_t len = 0;
        list[0] = '\0';
        for (i = 0; i < m->nvars; i++) {
            const vb_variable_t *v = &m->vars[i];
            if (v->causality != VB_INPUT || isfinite(S->in[v->slot])) continue;
            vb_repr(S->in[v->slot], val, sizeof val);
            if (len < sizeof list)
                len += (size_t)snprintf(list + len, sizeof list - len, "%s%s = %s",
                                        len ? ", " : "", v->name, val);
        }
        logmsg(S, fmi2Discard, CAT_DISCARD,
               "doStep at t = %.17g s refused: non-finite input %s; state unchanged",
               currentCommunicationPoint, list);
        return fmi2Discard;
    }
    if (!(communicationStepSize > 0 && isfinite(communicationStepSize))) {
        char val[64];
        vb_repr(communicationStepSize, val, sizeof val);
        logmsg(S, fmi2Discard, CAT_DISCARD, "doStep refused: step size %s must be > 0", val);
        return fmi2Discard;
    }
    S->msg[0] = '\0';
    if (S->ops->step(S, communicationStepSize)) {
        logmsg(S, fmi2Discard, CAT_DISCARD, "doStep at t = %.17g s failed: %s",
               currentCommunicationPoint, S->msg);
        return fmi2Discard;
    }
    S->core.t = currentCommunicationPoint + communicationStepSize;
    S->core.dirty = 1;
    if (!S->ops->feedthrough) refresh(S);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    BEGIN("fmi2CancelStep", ANY_STATE);
    return error(S, "fmi2CancelStep: this FMU never returns fmi2Pending (no asynchronous "
                    "steps)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    BEGIN("fmi2GetStatus", MASK_Status);
    (void)s;
    (void)value;
    return fmi2Discard;   /* fmi2DoStepStatus: no asynchronous steps */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    BEGIN("fmi2GetRealStatus", MASK_Status);
    if (s == fmi2LastSuccessfulTime && value) {
        *value = S->core.t;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    BEGIN("fmi2GetIntegerStatus", MASK_Status);
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    BEGIN("fmi2GetBooleanStatus", MASK_Status);
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    BEGIN("fmi2GetStringStatus", MASK_Status);
    (void)s;
    (void)value;
    return fmi2Discard;
}

/* ---------------------------------------------------------------------------------- */
/* Model Exchange: not provided                                                        */
/* ---------------------------------------------------------------------------------- */

static fmi2Status no_me(fmi2Component c, const char *fn)
{
    vb_instance_t *S = (vb_instance_t *)c;
    if (!S) return fmi2Error;
    return error(S, "%s: this is a Co-Simulation FMU (no Model Exchange)", fn);
}

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    return no_me(c, "fmi2EnterEventMode");
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *fmi2eventInfo)
{
    (void)fmi2eventInfo;
    return no_me(c, "fmi2NewDiscreteStates");
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    return no_me(c, "fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return no_me(c, "fmi2CompletedIntegratorStep");
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    return no_me(c, "fmi2SetTime");
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    return no_me(c, "fmi2SetContinuousStates");
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives;
    (void)nx;
    return no_me(c, "fmi2GetDerivatives");
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators;
    (void)ni;
    return no_me(c, "fmi2GetEventIndicators");
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    return no_me(c, "fmi2GetContinuousStates");
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal;
    (void)nx;
    return no_me(c, "fmi2GetNominalsOfContinuousStates");
}
