/* Counter (FMI 2.0): a discrete counter incremented by every doStep, and a continuous state
 * x' = -x (x(0) = 1, solved exactly inside the FMU: x(t+h) = x(t) e^-h). When x crosses
 * the parameter threshold (state event) the Boolean output `below` flips to true and
 * `event_time` records the located crossing time t + ln(x(t) / threshold). */
#define MODEL_GUID "{exocosim-Counter-fmi2-0001}"
#define N_VARS 6
enum { COUNTER, X, DER_X, THRESHOLD, BELOW, EVENT_TIME };
static const int var_types[N_VARS] = {1, 0, 0, 0, 2, 0};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[COUNTER].i = 0;
    m->d.v[X].r = 1.0;
    m->d.v[THRESHOLD].r = 0.5;
    m->d.v[BELOW].i = 0;
    m->d.v[EVENT_TIME].r = -1.0;
    model_calculate(m);
}

static void model_calculate(ModelInstance *m) { m->d.v[DER_X].r = -m->d.v[X].r; }

static void model_exit_init(ModelInstance *m) { (void)m; }

static fmi2Status model_step(ModelInstance *m, double t, double h) {
    double x = m->d.v[X].r, thr = m->d.v[THRESHOLD].r;
    double x_new = x * exp(-h);
    if (!m->d.v[BELOW].i && x >= thr && x_new < thr) {
        m->d.v[BELOW].i = 1;
        m->d.v[EVENT_TIME].r = t + log(x / thr);
        EXO_LOG(m, fmi2OK, "logEvents", "x crossed %g at t=%g", thr, m->d.v[EVENT_TIME].r);
    }
    m->d.v[X].r = x_new;
    m->d.v[COUNTER].i += 1;
    m->d.time = t + h;
    model_calculate(m);
    return fmi2OK;
}
