/* exocosim: the FMI 2.0 logger callback.
 *
 * fmi2CallbackLogger is C-variadic (printf-style), which stable Rust cannot define. This
 * shim formats the message with vsnprintf and hands the finished string to the Rust
 * function stored as the first field of the component environment (see
 * src/import/logging.rs, struct Fmi2LogEnv). It also provides the allocateMemory /
 * freeMemory callbacks (calloc / free).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*exocosim_forward_fn)(void *env, const char *instance_name, int status,
                                    const char *category, const char *message);

/* The first field of the Rust #[repr(C)] Fmi2LogEnv. */
typedef struct {
    exocosim_forward_fn forward;
} exocosim_env_header;

void exocosim_fmi2_logger(void *env, const char *instance_name, int status,
                          const char *category, const char *message, ...) {
    char small[1024];
    char *text = small;
    char *big = NULL;
    int n;
    va_list args;

    if (env == NULL) {
        return;
    }
    exocosim_forward_fn forward = ((exocosim_env_header *)env)->forward;
    if (message == NULL) {
        forward(env, instance_name, status, category, "");
        return;
    }

    va_start(args, message);
    n = vsnprintf(small, sizeof small, message, args);
    va_end(args);

    if (n < 0) {
        /* formatting failed: pass the unformatted text rather than nothing */
        text = (char *)message;
    } else if ((size_t)n >= sizeof small) {
        big = (char *)malloc((size_t)n + 1);
        if (big != NULL) {
            va_start(args, message);
            vsnprintf(big, (size_t)n + 1, message, args);
            va_end(args);
            text = big;
        } /* else: the truncated text in small */
    }
    forward(env, instance_name, status, category, text);
    free(big);
}

void *exocosim_fmi2_allocate(size_t nobj, size_t size) {
    return calloc(nobj, size);
}

void exocosim_fmi2_free(void *obj) {
    free(obj);
}
