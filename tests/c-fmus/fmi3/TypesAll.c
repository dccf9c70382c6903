/* TypesAll (FMI 3.0): one input and one output of every FMI 3.0 variable type; outputs are
 * the inputs transformed (direct feedthrough):
 *   float outputs = 2 in + 1; integer outputs = in + 1 (wrapping in the declared type);
 *   b_out = !b_in; s_out = s_in + "-out"; bin_out = bin_in reversed;
 *   e_out = next Color after e_in (1 red, 2 green, 3 blue, cyclic). */
#define MODEL_TOKEN "{exocosim-TypesAll-fmi3-0001}"
#define N_VARS 28
enum {
    F32_IN, F32_OUT, F64_IN, F64_OUT, I8_IN, I8_OUT, U8_IN, U8_OUT, I16_IN, I16_OUT,
    U16_IN, U16_OUT, I32_IN, I32_OUT, U32_IN, U32_OUT, I64_IN, I64_OUT, U64_IN, U64_OUT,
    B_IN, B_OUT, S_IN, S_OUT, BIN_IN, BIN_OUT, E_IN, E_OUT
};
static const int var_types[N_VARS] = {
    0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13
};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[F32_IN].f = 0.25;
    m->d.v[F64_IN].f = 0.5;
    m->d.v[I8_IN].i = 1;
    m->d.v[U8_IN].u = 2;
    m->d.v[I16_IN].i = 3;
    m->d.v[U16_IN].u = 4;
    m->d.v[I32_IN].i = 5;
    m->d.v[U32_IN].u = 6;
    m->d.v[I64_IN].i = 7;
    m->d.v[U64_IN].u = 8;
    m->d.v[B_IN].b = false;
    snprintf(m->d.v[S_IN].s, EXO_STRLEN, "abc");
    m->d.v[BIN_IN].bin[0] = 0x01;
    m->d.v[BIN_IN].bin[1] = 0x02;
    m->d.v[BIN_IN].bin[2] = 0xff;
    m->d.v[BIN_IN].binlen = 3;
    m->d.v[E_IN].i = 1;
    model_calculate(m);
}

static void model_calculate(ModelInstance *m) {
    size_t k, n;
    m->d.v[F32_OUT].f = (float)(2.0f * (float)m->d.v[F32_IN].f + 1.0f);
    m->d.v[F64_OUT].f = 2.0 * m->d.v[F64_IN].f + 1.0;
    m->d.v[I8_OUT].i = (int8_t)(uint8_t)((uint8_t)m->d.v[I8_IN].i + 1u);
    m->d.v[U8_OUT].u = (uint8_t)(m->d.v[U8_IN].u + 1u);
    m->d.v[I16_OUT].i = (int16_t)(uint16_t)((uint16_t)m->d.v[I16_IN].i + 1u);
    m->d.v[U16_OUT].u = (uint16_t)(m->d.v[U16_IN].u + 1u);
    m->d.v[I32_OUT].i = (int32_t)(uint32_t)((uint32_t)m->d.v[I32_IN].i + 1u);
    m->d.v[U32_OUT].u = (uint32_t)(m->d.v[U32_IN].u + 1u);
    m->d.v[I64_OUT].i = (int64_t)((uint64_t)m->d.v[I64_IN].i + 1u);
    m->d.v[U64_OUT].u = m->d.v[U64_IN].u + 1u;
    m->d.v[B_OUT].b = !m->d.v[B_IN].b;
    snprintf(m->d.v[S_OUT].s, EXO_STRLEN, "%.200s-out", m->d.v[S_IN].s);
    n = m->d.v[BIN_IN].binlen;
    for (k = 0; k < n; k++) m->d.v[BIN_OUT].bin[k] = m->d.v[BIN_IN].bin[n - 1 - k];
    m->d.v[BIN_OUT].binlen = n;
    m->d.v[E_OUT].i = m->d.v[E_IN].i % 3 + 1;
}

static void model_exit_init(ModelInstance *m) {
    exo_log(m, fmi3OK, "logAll", "exit init: s_in=%s i64_in=%lld", m->d.v[S_IN].s,
            (long long)m->d.v[I64_IN].i);
}

static fmi3Status model_step(ModelInstance *m, double t, double h, bool *terminate) {
    (void)terminate;
    m->d.time = t + h;
    model_calculate(m);
    return fmi3OK;
}
