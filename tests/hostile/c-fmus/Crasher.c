/* Crasher (FMI 2.0): a well-behaved integrator (y' = u) until the simulation time reaches
 * the parameter crash_time, then it misbehaves inside fmi2DoStep as the parameter `mode`
 * says: 0 never, 1 segfault (write through a null pointer), 2 abort(), 3 exit(3),
 * 4 endless loop, 5 print garbage to stdout and keep going (must not disturb a host that
 * talks to the master over stdout). Used by the out-of-process hosting tests. */
#define MODEL_GUID "{exocosim-Crasher-fmi2-0001}"
#define N_VARS 5
enum { MODE, CRASH_TIME, U, Y, STEPS };
static const int var_types[N_VARS] = {1, 0, 0, 0, 1};
#include "framework.inc"

static void model_start(ModelInstance *m) {
    m->d.v[MODE].i = 0;
    m->d.v[CRASH_TIME].r = 0.5;
    m->d.v[U].r = 1.0;
    m->d.v[Y].r = 0.0;
    m->d.v[STEPS].i = 0;
}

static void model_calculate(ModelInstance *m) { (void)m; }

static void model_exit_init(ModelInstance *m) { (void)m; }

static volatile int *volatile null_target = 0;
static volatile unsigned long spin_counter = 0;

static fmi2Status model_step(ModelInstance *m, double t, double h) {
    if (t >= m->d.v[CRASH_TIME].r - 1e-12) {
        switch (m->d.v[MODE].i) {
        case 1: *null_target = 42; break;
        case 2: abort();
        case 3: exit(3);
        case 4: for (;;) spin_counter++;
        case 5: printf("garbage on stdout from the FMU\n"); fflush(stdout); break;
        default: break;
        }
    }
    m->d.v[Y].r += m->d.v[U].r * h;
    m->d.v[STEPS].i += 1;
    m->d.time = t + h;
    return fmi2OK;
}
