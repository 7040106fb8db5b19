/* The FMI 2.0 fmi2CallbackLogger the master hands to every FMU instance.
 *
 * fmi2CallbackLogger is variadic (printf-style); stable Rust cannot define
 * a variadic function, so this shim formats the message with vsnprintf and
 * passes the finished text to the Rust side (fmu_master_log_message in
 * logging.rs), together with the componentEnvironment pointer that
 * identifies the instance's log sink. */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;

/* Defined in Rust (master/src/fmu/logging.rs). */
extern void fmu_master_log_message(fmi2ComponentEnvironment env, fmi2String instance,
                                   int status, fmi2String category, fmi2String message);

/* Whether the format has a %n conversion (which writes through a pointer
 * argument: with no or wrong arguments, a write to a random address). */
static int has_percent_n(const char *f)
{
    while (*f) {
        if (*f++ != '%') continue;
        if (*f == '%') {
            f++;
            continue;
        }
        /* flags, width, precision, length modifiers */
        while (*f && strchr("-+ #0123456789.*'hlLqjzt$", *f)) f++;
        if (*f == 'n') return 1;
        if (*f) f++;
    }
    return 0;
}

void fmu_master_logger(fmi2ComponentEnvironment env, fmi2String instance, int status,
                       fmi2String category, fmi2String format, ...)
{
    char small[1024];
    va_list args;
    int n;

    if (format == NULL) {
        fmu_master_log_message(env, instance, status, category, "");
        return;
    }
    if (has_percent_n(format)) {
        /* Never format it: pass the text as it is. */
        fmu_master_log_message(env, instance, status, category, format);
        return;
    }
    va_start(args, format);
    n = vsnprintf(small, sizeof small, format, args);
    va_end(args);
    if (n < 0) {
        /* An encoding error: pass the format string as it is. */
        fmu_master_log_message(env, instance, status, category, format);
        return;
    }
    if ((size_t)n < sizeof small) {
        fmu_master_log_message(env, instance, status, category, small);
        return;
    }
    {
        char *big = malloc((size_t)n + 1);
        if (big == NULL) {
            /* Out of memory: the truncated text is better than nothing. */
            fmu_master_log_message(env, instance, status, category, small);
            return;
        }
        va_start(args, format);
        vsnprintf(big, (size_t)n + 1, format, args);
        va_end(args);
        fmu_master_log_message(env, instance, status, category, big);
        free(big);
    }
}
