/* Discarder (FMI 3.0): y integrates the input u (y' = u). A doStep whose size exceeds the
 * parameter max_step advances only max_step (lastSuccessfulTime tells how far) and returns
 * fmi3Discard; a master restores the saved FMU state and retries with smaller steps. When
 * the time reaches terminate_at, doStep returns fmi3OK with terminateSimulation = true. */
#define MODEL_TOKEN "{exocosim-Discarder-fmi3-0001}"
#define N_VARS 5
enum { MAX_STEP, U, Y, STEPS, TERMINATE_AT };
#include "tags.h"
static const int var_types[N_VARS] = {T_FLOAT64, T_FLOAT64, T_FLOAT64, T_INT32, T_FLOAT64};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[MAX_STEP].f = 0.1;
    m->d.v[U].f = 1.0;
    m->d.v[Y].f = 0.0;
    m->d.v[STEPS].i = 0;
    m->d.v[TERMINATE_AT].f = 1e9;
}

static void model_calculate(ModelInstance *m) { (void)m; }

static void model_exit_init(ModelInstance *m) { (void)m; }

static fmi3Status model_step(ModelInstance *m, double t, double h, bool *terminate) {
    double max_step = m->d.v[MAX_STEP].f;
    if (h > max_step * (1.0 + 1e-12)) {
        m->d.v[Y].f += m->d.v[U].f * max_step;
        m->d.v[STEPS].i += 1;
        m->d.time = t + max_step;
        exo_log(m, fmi3Warning, "logStatusDiscard",
                "step size %g exceeds max_step %g: advanced to t=%g only", h, max_step,
                m->d.time);
        return fmi3Discard;
    }
    m->d.v[Y].f += m->d.v[U].f * h;
    m->d.v[STEPS].i += 1;
    m->d.time = t + h;
    if (m->d.time >= m->d.v[TERMINATE_AT].f - 1e-12) {
        *terminate = true;
        exo_log(m, fmi3OK, "logAll", "terminate_at %g reached", m->d.v[TERMINATE_AT].f);
    }
    return fmi3OK;
}
