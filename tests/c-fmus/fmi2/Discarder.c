/* Discarder (FMI 2.0): y integrates the input u (y' = u). A doStep whose size exceeds the
 * parameter max_step advances only max_step and returns fmi2Discard (fmi2GetRealStatus
 * (fmi2LastSuccessfulTime) tells how far); a master restores the saved FMU state and
 * retries with smaller steps. When the time reaches terminate_at, doStep returns
 * fmi2Discard with fmi2GetBooleanStatus(fmi2Terminated) = true. */
#define MODEL_GUID "{exocosim-Discarder-fmi2-0001}"
#define N_VARS 5
enum { MAX_STEP, U, Y, STEPS, TERMINATE_AT };
static const int var_types[N_VARS] = {0, 0, 0, 1, 0};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[MAX_STEP].r = 0.1;
    m->d.v[U].r = 1.0;
    m->d.v[Y].r = 0.0;
    m->d.v[STEPS].i = 0;
    m->d.v[TERMINATE_AT].r = 1e9;
}

static void model_calculate(ModelInstance *m) { (void)m; }

static void model_exit_init(ModelInstance *m) { (void)m; }

static fmi2Status model_step(ModelInstance *m, double t, double h) {
    double max_step = m->d.v[MAX_STEP].r;
    if (h > max_step * (1.0 + 1e-12)) {
        m->d.v[Y].r += m->d.v[U].r * max_step;
        m->d.v[STEPS].i += 1;
        m->d.time = t + max_step;
        EXO_LOG(m, fmi2Warning, "logStatusDiscard",
                "step size %g exceeds max_step %g: advanced to t=%g only", h, max_step,
                m->d.time);
        return fmi2Discard;
    }
    m->d.v[Y].r += m->d.v[U].r * h;
    m->d.v[STEPS].i += 1;
    m->d.time = t + h;
    if (m->d.time >= m->d.v[TERMINATE_AT].r - 1e-12) {
        m->d.terminated = 1;
        EXO_LOG(m, fmi2OK, "logAll", "terminate_at %g reached", m->d.v[TERMINATE_AT].r);
        return fmi2Discard;
    }
    return fmi2OK;
}
