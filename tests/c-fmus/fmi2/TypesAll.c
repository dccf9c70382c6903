/* TypesAll (FMI 2.0): one input and one output of every FMI 2.0 type; outputs are the
 * inputs transformed (direct feedthrough):
 *   r_out = 2 r_in + 1, i_out = 3 i_in - 1, b_out = !b_in, s_out = s_in + "-out",
 *   e_out = next Color after e_in (1 red, 2 green, 3 blue, cyclic). */
#define MODEL_GUID "{exocosim-TypesAll-fmi2-0001}"
#define N_VARS 10
enum { R_IN, R_OUT, I_IN, I_OUT, B_IN, B_OUT, S_IN, S_OUT, E_IN, E_OUT };
static const int var_types[N_VARS] = {0, 0, 1, 1, 2, 2, 3, 3, 1, 1};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[R_IN].r = 0.5;
    m->d.v[I_IN].i = 7;
    m->d.v[B_IN].i = 0;
    snprintf(m->d.v[S_IN].s, EXO_STRLEN, "abc");
    m->d.v[E_IN].i = 1;
    model_calculate(m);
}

static void model_calculate(ModelInstance *m) {
    m->d.v[R_OUT].r = 2.0 * m->d.v[R_IN].r + 1.0;
    m->d.v[I_OUT].i = 3 * m->d.v[I_IN].i - 1;
    m->d.v[B_OUT].i = !m->d.v[B_IN].i;
    snprintf(m->d.v[S_OUT].s, EXO_STRLEN, "%.200s-out", m->d.v[S_IN].s);
    m->d.v[E_OUT].i = m->d.v[E_IN].i % 3 + 1;
}

static void model_exit_init(ModelInstance *m) {
    /* A printf-style message through the variadic logger (checked by the importer tests). */
    EXO_LOG(m, fmi2OK, "logAll", "exit init: s_in=%s i_in=%d", m->d.v[S_IN].s, m->d.v[I_IN].i);
    /* A message longer than the importer's 1 KiB stack buffer, when asked for. */
    if (strncmp(m->d.v[S_IN].s, "long:", 5) == 0)
        EXO_LOG(m, fmi2OK, "logAll", "%s|%s|%s|%s|%s|%s|end", m->d.v[S_IN].s, m->d.v[S_IN].s,
                m->d.v[S_IN].s, m->d.v[S_IN].s, m->d.v[S_IN].s, m->d.v[S_IN].s);
}

static fmi2Status model_step(ModelInstance *m, double t, double h) {
    m->d.time = t + h;
    model_calculate(m);
    return fmi2OK;
}
