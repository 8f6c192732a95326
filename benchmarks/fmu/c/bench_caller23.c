/* The benchmark's paired C master: fmi2DoStep against fmi3DoStep in one process.
 *
 *   bench_caller23 LIB.so GUID TOKEN RESOURCE_URI RESOURCE_PATH STEP RUNS
 *
 * Loads the library once and instantiates it twice, as FMI 2.0 Co-Simulation and as FMI 3.0
 * Co-Simulation without Event Mode (the same model: the FMU exported with
 * --fmi-version 2,3). Each run resets both and steps each from 0 to 10 s with step STEP in
 * turn (the order alternating between runs), timing only the DoStep calls, so that both
 * versions see the same load on a shared machine. Prints "median_ratio <r> q1 <r> q3 <r>
 * min_ns fmi2 <ns> fmi3 <ns>": the quartiles over runs of the run's fmi3 / fmi2 time, and the
 * fastest run's ns per call of each. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

static void logger2(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                    fmi2String m, ...) {
    (void)e; (void)s; (void)c;
    fprintf(stderr, "[%s] %s\n", n, m);
}

static void logger3(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m) {
    (void)e; (void)s; (void)c;
    fprintf(stderr, "%s\n", m);
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#define SYM(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: bench_caller23 LIB.so GUID TOKEN RESOURCE_URI RESOURCE_PATH STEP RUNS\n");
        return 1;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    double h = atof(argv[6]);
    int runs = atoi(argv[7]), n = (int)(10.0 / h + 0.5);
    if (runs < 1) return 1;
    SYM(fmi2Instantiate) SYM(fmi2SetupExperiment) SYM(fmi2EnterInitializationMode)
    SYM(fmi2ExitInitializationMode) SYM(fmi2DoStep) SYM(fmi2Reset) SYM(fmi2FreeInstance)
    SYM(fmi3InstantiateCoSimulation) SYM(fmi3EnterInitializationMode)
    SYM(fmi3ExitInitializationMode) SYM(fmi3DoStep) SYM(fmi3Reset) SYM(fmi3FreeInstance)
    fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, NULL};
    fmi2Component c2 = fmi2Instantiate("bench2", fmi2CoSimulation, argv[2], argv[4], &cb, 0, 0);
    fmi3Instance c3 = fmi3InstantiateCoSimulation("bench3", argv[3], argv[5], fmi3False, fmi3False,
                                                  fmi3False, fmi3False, NULL, 0, NULL, logger3,
                                                  NULL);
    if (!c2 || !c3) { fprintf(stderr, "instantiate failed\n"); return 3; }
    double *ratio = malloc(sizeof(double) * runs), best2 = 1e30, best3 = 1e30;
    for (int r = 0; r < runs; r++) {
        double d2 = 0.0, d3 = 0.0;
        for (int turn = 0; turn < 2; turn++) {
            double t = 0.0, t0;
            if ((turn + r) % 2 == 0) {
                if (fmi2Reset(c2) != fmi2OK || fmi2SetupExperiment(c2, 0, 0.0, 0.0, 0, 0.0) != fmi2OK
                    || fmi2EnterInitializationMode(c2) != fmi2OK
                    || fmi2ExitInitializationMode(c2) != fmi2OK) return 3;
                t0 = now();
                for (int k = 1; k <= n; k++) {
                    double tn = k * h;
                    if (fmi2DoStep(c2, t, tn - t, fmi2True) != fmi2OK) break;
                    t = tn;
                }
                d2 = now() - t0;
            } else {
                if (fmi3Reset(c3) != fmi3OK
                    || fmi3EnterInitializationMode(c3, fmi3False, 0.0, 0.0, fmi3False, 0.0) != fmi3OK
                    || fmi3ExitInitializationMode(c3) != fmi3OK) return 3;
                t0 = now();
                for (int k = 1; k <= n; k++) {
                    double tn = k * h;
                    fmi3Boolean ev, term, early;
                    fmi3Float64 last;
                    if (fmi3DoStep(c3, t, tn - t, fmi3True, &ev, &term, &early, &last) != fmi3OK
                        || term) break;
                    t = tn;
                }
                d3 = now() - t0;
            }
        }
        ratio[r] = d3 / d2;
        if (d2 < best2) best2 = d2;
        if (d3 < best3) best3 = d3;
    }
    qsort(ratio, runs, sizeof(double), by_value);
    printf("median_ratio %.3f q1 %.3f q3 %.3f min_ns fmi2 %.1f fmi3 %.1f\n", ratio[runs / 2],
           ratio[runs / 4], ratio[(3 * runs) / 4], 1e9 * best2 / n, 1e9 * best3 / n);
    fmi2FreeInstance(c2);
    fmi3FreeInstance(c3);
    free(ratio);
    return 0;
}
