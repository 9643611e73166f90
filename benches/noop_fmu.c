/*
 * A no-op FMI 2.0 co-simulation binary: the floor of what a master pays per call.
 *
 * python -m quadsim.bench compiles it (gcc -O2 -shared) and packages it in place of the
 * real binary inside a copy of each FMU, so the no-op FMU has exactly the description,
 * the variables, the inputs and the outputs of the real one: the same master loop makes
 * the same calls with the same arrays, and only the work behind each call differs.
 *
 * Every function returns fmi2OK; values set are stored by value reference (below
 * MAX_VR) and read back, fmi2DoStep advances the time and computes nothing.
 */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define MAX_VR 4096

typedef struct {
    double real[MAX_VR];
    int integer[MAX_VR];
    int boolean[MAX_VR];
    double time;
} Noop;

typedef void *C;
#define EXPORT __attribute__((visibility("default")))
#define CHECK(c, vr, n) do { if (!(c)) return 3; for (size_t i_ = 0; i_ < (n); i_++) if ((vr)[i_] >= MAX_VR) return 3; } while (0)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT int fmi2SetDebugLogging(C c, int on, size_t n, const char *const cat[]) { (void)c; (void)on; (void)n; (void)cat; return 0; }

EXPORT C fmi2Instantiate(const char *name, int type, const char *guid, const char *res,
                         const void *functions, int visible, int logging) {
    (void)name; (void)type; (void)guid; (void)res; (void)functions; (void)visible; (void)logging;
    return calloc(1, sizeof(Noop));
}
EXPORT void fmi2FreeInstance(C c) { free(c); }
EXPORT int fmi2SetupExperiment(C c, int td, double tol, double start, int sd, double stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Noop *)c)->time = start;
    return 0;
}
EXPORT int fmi2EnterInitializationMode(C c) { (void)c; return 0; }
EXPORT int fmi2ExitInitializationMode(C c) { (void)c; return 0; }
EXPORT int fmi2Terminate(C c) { (void)c; return 0; }
EXPORT int fmi2Reset(C c) { memset(c, 0, sizeof(Noop)); return 0; }

#define GETSET(T, ctype, field) \
    EXPORT int fmi2Get##T(C c, const unsigned vr[], size_t n, ctype v[]) { \
        CHECK(c, vr, n); \
        for (size_t i = 0; i < n; i++) v[i] = ((Noop *)c)->field[vr[i]]; \
        return 0; \
    } \
    EXPORT int fmi2Set##T(C c, const unsigned vr[], size_t n, const ctype v[]) { \
        CHECK(c, vr, n); \
        for (size_t i = 0; i < n; i++) ((Noop *)c)->field[vr[i]] = v[i]; \
        return 0; \
    }
GETSET(Real, double, real)
GETSET(Integer, int, integer)
GETSET(Boolean, int, boolean)

EXPORT int fmi2GetString(C c, const unsigned vr[], size_t n, const char *v[]) {
    CHECK(c, vr, n);
    for (size_t i = 0; i < n; i++) v[i] = "";
    return 0;
}
EXPORT int fmi2SetString(C c, const unsigned vr[], size_t n, const char *const v[]) {
    (void)v;
    CHECK(c, vr, n);
    return 0;
}

EXPORT int fmi2GetFMUstate(C c, void **s) {
    if (!*s) *s = malloc(sizeof(Noop));
    memcpy(*s, c, sizeof(Noop));
    return 0;
}
EXPORT int fmi2SetFMUstate(C c, void *s) { memcpy(c, s, sizeof(Noop)); return 0; }
EXPORT int fmi2FreeFMUstate(C c, void **s) { (void)c; free(*s); *s = NULL; return 0; }
EXPORT int fmi2SerializedFMUstateSize(C c, void *s, size_t *n) { (void)c; (void)s; *n = sizeof(Noop); return 0; }
EXPORT int fmi2SerializeFMUstate(C c, void *s, char *b, size_t n) {
    (void)c;
    if (n < sizeof(Noop)) return 3;
    memcpy(b, s, sizeof(Noop));
    return 0;
}
EXPORT int fmi2DeSerializeFMUstate(C c, const char *b, size_t n, void **s) {
    (void)c;
    if (n != sizeof(Noop)) return 3;
    if (!*s) *s = malloc(sizeof(Noop));
    memcpy(*s, b, sizeof(Noop));
    return 0;
}
EXPORT int fmi2GetDirectionalDerivative(C c, const unsigned u[], size_t nu, const unsigned k[],
                                        size_t nk, const double dk[], double du[]) {
    (void)c; (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return 3;
}
EXPORT int fmi2SetRealInputDerivatives(C c, const unsigned vr[], size_t n, const int o[], const double v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v;
    return 3;
}
EXPORT int fmi2GetRealOutputDerivatives(C c, const unsigned vr[], size_t n, const int o[], double v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v;
    return 3;
}
EXPORT int fmi2DoStep(C c, double t, double h, int no_set_prior) {
    (void)no_set_prior;
    ((Noop *)c)->time = t + h;
    return 0;
}
EXPORT int fmi2CancelStep(C c) { (void)c; return 3; }
EXPORT int fmi2GetStatus(C c, int k, int *v) { (void)c; (void)k; (void)v; return 2; }
EXPORT int fmi2GetRealStatus(C c, int k, double *v) {
    if (k == 2) { *v = ((Noop *)c)->time; return 0; }
    return 2;
}
EXPORT int fmi2GetIntegerStatus(C c, int k, int *v) { (void)c; (void)k; (void)v; return 2; }
EXPORT int fmi2GetBooleanStatus(C c, int k, int *v) {
    (void)c;
    if (k == 3) { *v = 0; return 0; }
    return 2;
}
EXPORT int fmi2GetStringStatus(C c, int k, const char **v) { (void)c; (void)k; (void)v; return 2; }
