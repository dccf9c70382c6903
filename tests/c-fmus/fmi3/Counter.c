/* Counter (FMI 3.0): a discrete counter incremented by every doStep, and a continuous state
 * x' = -x (x(0) = 1, solved exactly inside the FMU: x(t+h) = x(t) e^-h). When x crosses
 * the parameter threshold (state event) the Boolean output `below` flips to true and
 * `event_time` records the located crossing time t + ln(x(t) / threshold). */
#define MODEL_TOKEN "{exocosim-Counter-fmi3-0001}"
#define N_VARS 6
enum { COUNTER, X, DER_X, THRESHOLD, BELOW, EVENT_TIME };
#include "tags.h"
static const int var_types[N_VARS] = {T_INT32, T_FLOAT64, T_FLOAT64, T_FLOAT64, T_BOOLEAN, T_FLOAT64};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[COUNTER].i = 0;
    m->d.v[X].f = 1.0;
    m->d.v[THRESHOLD].f = 0.5;
    m->d.v[BELOW].b = false;
    m->d.v[EVENT_TIME].f = -1.0;
    model_calculate(m);
}

static void model_calculate(ModelInstance *m) { m->d.v[DER_X].f = -m->d.v[X].f; }

static void model_exit_init(ModelInstance *m) { (void)m; }

static fmi3Status model_step(ModelInstance *m, double t, double h, bool *terminate) {
    double x = m->d.v[X].f, thr = m->d.v[THRESHOLD].f;
    double x_new = x * exp(-h);
    (void)terminate;
    if (!m->d.v[BELOW].b && x >= thr && x_new < thr) {
        m->d.v[BELOW].b = true;
        m->d.v[EVENT_TIME].f = t + log(x / thr);
        exo_log(m, fmi3OK, "logEvents", "x crossed %g at t=%g", thr, m->d.v[EVENT_TIME].f);
    }
    m->d.v[X].f = x_new;
    m->d.v[COUNTER].i += 1;
    m->d.time = t + h;
    model_calculate(m);
    return fmi3OK;
}
