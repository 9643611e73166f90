/*
 * A/B timing of two builds of one FMU binary in the same process: the ratio is the figure.
 *
 * Loads two shared libraries (two builds of the FMU's binary, e.g. before and after a
 * change), and in each round instantiates and initializes one instance of each and replays
 * the same recorded inputs through fmi2SetReal / fmi2SetBoolean / fmi2DoStep (h = 2 ms), in
 * alternating order. The machine's speed drifts on a shared host, but it drifts for both
 * builds alike within a round: the median over the rounds of the per-round time ratio B/A
 * is repeatable to about 2% here where the absolute times drift by 15% (an A/A run shows
 * the noise floor).
 *
 * Build: gcc -O2 -o target/ab_dostep benches/ab_dostep.c -ldl
 * Run:   target/ab_dostep A.so B.so RESOURCES_URI INPUTS GUID ROUNDS
 *   INPUTS is a recording written by `cargo run --release -p fmu_build --bin bench`
 *   (target/bench/<FMU>.inputs), RESOURCES_URI the unpacked FMU's resources
 *   (file:///.../target/bench/fmu/<FMU>/resources), GUID the one in its modelDescription,
 *   or GUID_A,GUID_B when the two builds come from different descriptions (a variable
 *   added between them changes the GUID; the recorded inputs must keep their references).
 */
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *C;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t);
    void (*release)(void *);
    void *step_finished;
    void *env;
} Callbacks;

typedef C (*InstantiateFn)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef int (*SetupFn)(C, int, double, double, int, double);
typedef int (*ModeFn)(C);
typedef int (*SetRealFn)(C, const uint32_t *, size_t, const double *);
typedef int (*SetBoolFn)(C, const uint32_t *, size_t, const int *);
typedef int (*DoStepFn)(C, double, double, int);
typedef void (*FreeFn)(C);

typedef struct {
    InstantiateFn instantiate;
    SetupFn setup;
    ModeFn enter, exit;
    SetRealFn set_real;
    SetBoolFn set_bool;
    DoStepFn do_step;
    FreeFn free_instance;
} Api;

static void quiet(void *e, const char *n, int s, const char *c, const char *m, ...) {
    (void)e, (void)n, (void)s, (void)c, (void)m;
}

static void *symbol(void *h, const char *lib, const char *name) {
    void *p = dlsym(h, name);
    if (!p) {
        fprintf(stderr, "%s: no %s\n", lib, name);
        exit(2);
    }
    return p;
}

static Api load(const char *lib) {
    void *h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "%s\n", dlerror());
        exit(2);
    }
    Api a;
    a.instantiate = (InstantiateFn)symbol(h, lib, "fmi2Instantiate");
    a.setup = (SetupFn)symbol(h, lib, "fmi2SetupExperiment");
    a.enter = (ModeFn)symbol(h, lib, "fmi2EnterInitializationMode");
    a.exit = (ModeFn)symbol(h, lib, "fmi2ExitInitializationMode");
    a.set_real = (SetRealFn)symbol(h, lib, "fmi2SetReal");
    a.set_bool = (SetBoolFn)symbol(h, lib, "fmi2SetBoolean");
    a.do_step = (DoStepFn)symbol(h, lib, "fmi2DoStep");
    a.free_instance = (FreeFn)symbol(h, lib, "fmi2FreeInstance");
    return a;
}

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void take(void *dst, size_t size, size_t n, FILE *f, const char *path) {
    if (fread(dst, size, n, f) != n) {
        fprintf(stderr, "%s: truncated\n", path);
        exit(2);
    }
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: %s A.so B.so RESOURCES_URI INPUTS GUID ROUNDS\n", argv[0]);
        return 2;
    }
    const char *uri = argv[3], *inputs = argv[4];
    char guid_a[128], guid_b[128];
    const char *comma = strchr(argv[5], ',');
    size_t len_a = comma ? (size_t)(comma - argv[5]) : strlen(argv[5]);
    const char *rest = comma ? comma + 1 : argv[5];
    if (len_a == 0 || len_a >= sizeof guid_a || strlen(rest) == 0 || strlen(rest) >= sizeof guid_b ||
        strchr(rest, ',')) {
        fprintf(stderr, "GUID must be one GUID or GUID_A,GUID_B, got %s\n", argv[5]);
        return 2;
    }
    memcpy(guid_a, argv[5], len_a);
    guid_a[len_a] = 0;
    strcpy(guid_b, rest);
    const char *guid[2] = {guid_a, guid_b};
    int rounds = atoi(argv[6]);
    if (rounds < 1) {
        fprintf(stderr, "ROUNDS must be >= 1, got %s\n", argv[6]);
        return 2;
    }
    FILE *f = fopen(inputs, "rb");
    if (!f) {
        perror(inputs);
        return 2;
    }
    uint64_t nr, nb, steps;
    take(&nr, 8, 1, f, inputs);
    take(&nb, 8, 1, f, inputs);
    take(&steps, 8, 1, f, inputs);
    uint32_t *rvr = malloc(4 * nr + 4), *bvr = malloc(4 * nb + 4);
    double *reals = malloc(8 * nr * steps + 8);
    int *bools = malloc(4 * nb * steps + 4);
    take(rvr, 4, nr, f, inputs);
    take(bvr, 4, nb, f, inputs);
    take(reals, 8, nr * steps, f, inputs);
    take(bools, 4, nb * steps, f, inputs);
    fclose(f);

    Api api[2] = {load(argv[1]), load(argv[2])};
    Callbacks cb = {quiet, calloc, free, NULL, NULL};
    double *t = malloc(sizeof(double) * 2 * rounds), *ratio = malloc(sizeof(double) * rounds);
    for (int r = 0; r < rounds; r++) {
        for (int k = 0; k < 2; k++) {
            int w = (r & 1) ? 1 - k : k;
            Api *a = &api[w];
            C c = a->instantiate("ab", 1, guid[w], uri, &cb, 0, 0);
            if (!c || a->setup(c, 0, 0.0, 0.0, 0, 0.0) || a->enter(c) || a->exit(c)) {
                fprintf(stderr, "%s: instantiate/initialize failed\n", argv[1 + w]);
                return 1;
            }
            double t0 = now_ns();
            for (uint64_t i = 0; i < steps; i++) {
                int s = a->set_real(c, rvr, nr, reals + i * nr);
                if (nb) s |= a->set_bool(c, bvr, nb, bools + i * nb);
                if (s | a->do_step(c, i * 0.002, 0.002, 1)) {
                    fprintf(stderr, "%s: step %llu failed\n", argv[1 + w], (unsigned long long)i);
                    return 1;
                }
            }
            t[2 * r + w] = (now_ns() - t0) / steps;
            a->free_instance(c);
        }
        ratio[r] = t[2 * r + 1] / t[2 * r];
    }
    double *ta = malloc(sizeof(double) * rounds), *tb = malloc(sizeof(double) * rounds);
    for (int r = 0; r < rounds; r++) ta[r] = t[2 * r], tb[r] = t[2 * r + 1];
    qsort(ratio, rounds, sizeof(double), by_value);
    qsort(ta, rounds, sizeof(double), by_value);
    qsort(tb, rounds, sizeof(double), by_value);
    printf("A %.0f ns/step, B %.0f ns/step (set inputs + doStep, medians of %d rounds of %llu steps); "
           "B/A median %.3f, quartiles %.3f-%.3f\n",
           ta[rounds / 2], tb[rounds / 2], rounds, (unsigned long long)steps, ratio[rounds / 2],
           ratio[rounds / 4], ratio[(3 * rounds) / 4]);
    return 0;
}
