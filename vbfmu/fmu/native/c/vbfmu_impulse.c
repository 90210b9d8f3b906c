/* vbfmu native FMUs: the impulse source unit (vbfmu.fmu.core.impulse.ImpulseModel).
 *
 * Output impulse_j = I0_j from t_imp on (within TIME_TOLERANCE max(1 s, |t_imp|): a master
 * that accumulates its time and lands a few roundings short of t_imp fires there), 0
 * before. No inputs, no state; the outputs are computed at the end of each step and of
 * initialization, from the FMU's time.
 *
 *   par: t_imp, I0[nc]        out: impulse[nc]
 */
#include <math.h>

#include "vbfmu_runtime.h"

#define TIME_TOLERANCE 1e-9
#define ID(S) ((const vb_impulse_data_t *)(S)->model->unit)

static int i_nstate(const vb_model_t *m)
{
    (void)m;
    return 0;
}

static int i_none(vb_instance_t *S)
{
    (void)S;
    return 0;
}

static void i_void(vb_instance_t *S)
{
    (void)S;
}

static int i_step(vb_instance_t *S, double h)
{
    (void)S;
    (void)h;
    return 0;
}

static void i_outputs(vb_instance_t *S)
{
    const int nc = ID(S)->nc;
    const double t_imp = S->par[0], t = S->core.t;
    const int fired = t >= t_imp - TIME_TOLERANCE * (fabs(t_imp) > 1.0 ? fabs(t_imp) : 1.0);
    int j;
    for (j = 0; j < nc; j++) S->out[j] = fired ? S->par[1 + j] : 0.0;
}

static int i_output_derivative(vb_instance_t *S, int slot, int order, double *value)
{
    (void)S;
    (void)slot;
    (void)order;
    *value = 0.0;   /* a step in time: piecewise constant */
    return 0;
}

const vb_unit_ops_t vb_impulse_ops = {
    0, i_nstate, i_none, i_void, i_none, i_void, i_step, i_outputs, NULL,
    i_output_derivative};
