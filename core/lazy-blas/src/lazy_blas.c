/* The BLAS and LAPACK routines that clarabel's SDP cones call, loaded from the system's
 * libraries on the first call instead of at process start.
 *
 * Linking libblas.so and liblapack.so (OpenBLAS on Debian) into the `drake` binary made every
 * process pay about 5 ms to load and initialize OpenBLAS (its constructor sizes buffers and
 * starts threads), although only the sum-of-squares tools use it. These forwarders have the
 * Fortran symbols clarabel references (blas-sys and lapack-sys declare them: every argument a
 * pointer, no return value); the first call (or drake_lazy_blas_load) opens liblapack.so.3
 * and libblas.so.3, or else libopenblas.so.0 (or the libraries named by DRAKE_LAPACK_LIBRARY
 * and DRAKE_BLAS_LIBRARY), and resolves every routine once.
 *
 * drake_lazy_blas_load reports a missing library as a message, so the Rust side refuses an
 * SDP cleanly before calling clarabel; a forwarder reached without it prints the message and
 * aborts (there is no way to return an error through a BLAS call).
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* name (without the trailing underscore), number of pointer arguments, library. */
#define ROUTINES \
    X(dgemm, 13, BLAS) \
    X(dgemv, 11, BLAS) \
    X(dsymv, 10, BLAS) \
    X(dsyrk, 10, BLAS) \
    X(dsyr2k, 12, BLAS) \
    X(dsyevr, 21, LAPACK) \
    X(dpotrf, 5, LAPACK) \
    X(dpotrs, 8, LAPACK) \
    X(dgesdd, 14, LAPACK) \
    X(dgesvd, 14, LAPACK) \
    X(dgesv, 8, LAPACK) \
    X(sgemm, 13, BLAS) \
    X(sgemv, 11, BLAS) \
    X(ssymv, 10, BLAS) \
    X(ssyrk, 10, BLAS) \
    X(ssyr2k, 12, BLAS) \
    X(ssyevr, 21, LAPACK) \
    X(spotrf, 5, LAPACK) \
    X(spotrs, 8, LAPACK) \
    X(sgesdd, 14, LAPACK) \
    X(sgesvd, 14, LAPACK) \
    X(sgesv, 8, LAPACK) \

#define PARAMS_5 void *a0, void *a1, void *a2, void *a3, void *a4
#define ARGS_5 a0, a1, a2, a3, a4
#define PARAMS_8 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7
#define ARGS_8 a0, a1, a2, a3, a4, a5, a6, a7
#define PARAMS_10 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7, void *a8, void *a9
#define ARGS_10 a0, a1, a2, a3, a4, a5, a6, a7, a8, a9
#define PARAMS_11 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7, void *a8, void *a9, void *a10
#define ARGS_11 a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10
#define PARAMS_12 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7, void *a8, void *a9, void *a10, void *a11
#define ARGS_12 a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11
#define PARAMS_13 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7, void *a8, void *a9, void *a10, void *a11, void *a12
#define ARGS_13 a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12
#define PARAMS_14 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7, void *a8, void *a9, void *a10, void *a11, void *a12, void *a13
#define ARGS_14 a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13
#define PARAMS_21 void *a0, void *a1, void *a2, void *a3, void *a4, void *a5, void *a6, void *a7, void *a8, void *a9, void *a10, void *a11, void *a12, void *a13, void *a14, void *a15, void *a16, void *a17, void *a18, void *a19, void *a20
#define ARGS_21 a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15, a16, a17, a18, a19, a20

typedef void (*routine)();

#define X(name, n, lib) static routine p_##name;
ROUTINES
#undef X

static pthread_once_t once = PTHREAD_ONCE_INIT;
static char failure[512];

static void *open_first(const char *const *names, char *tried, size_t len) {
    for (; *names; names++) {
        void *h = dlopen(*names, RTLD_NOW | RTLD_LOCAL);
        if (h) return h;
        size_t used = strlen(tried);
        snprintf(tried + used, len - used, "%s%s (%s)", used ? "; " : "", *names, dlerror());
    }
    return NULL;
}

static void load(void) {
    static const char *lapack_names[] = {"liblapack.so.3", "libopenblas.so.0", NULL};
    static const char *blas_names[] = {"libblas.so.3", "libopenblas.so.0", NULL};
    /* DRAKE_LAPACK_LIBRARY / DRAKE_BLAS_LIBRARY: one library (a name or a path) instead. */
    const char *lapack_env = getenv("DRAKE_LAPACK_LIBRARY");
    const char *blas_env = getenv("DRAKE_BLAS_LIBRARY");
    if (lapack_env && *lapack_env) {
        lapack_names[0] = lapack_env;
        lapack_names[1] = NULL;
    }
    if (blas_env && *blas_env) {
        blas_names[0] = blas_env;
        blas_names[1] = NULL;
    }
    char tried[400] = "";
    void *lapack = open_first(lapack_names, tried, sizeof tried);
    void *blas = open_first(blas_names, tried, sizeof tried);
    if (!lapack || !blas) {
        snprintf(failure, sizeof failure,
                 "BLAS/LAPACK for the SDP solver not found: %s (install Debian's libopenblas0, "
                 "or libblas3 and liblapack3)", tried);
        return;
    }
#define BLAS blas
#define LAPACK lapack
#define X(name, n, lib)                                                                   \
    if (!failure[0]) {                                                                    \
        p_##name = (routine)dlsym(lib, #name "_");                                        \
        if (!p_##name)                                                                    \
            snprintf(failure, sizeof failure, "BLAS/LAPACK for the SDP solver: no %s_ in the " \
                     "system's " #lib " library (%s)", #name, dlerror());                \
    }
    ROUTINES
#undef X
#undef BLAS
#undef LAPACK
}

/* Loads the libraries (once); 0 when every routine is there, else -1 with the message in
 * msg (truncated to len bytes). Thread-safe. */
int drake_lazy_blas_load(char *msg, size_t len) {
    pthread_once(&once, load);
    if (failure[0]) {
        if (msg && len) snprintf(msg, len, "%s", failure);
        return -1;
    }
    return 0;
}

static void ensure(void) {
    if (drake_lazy_blas_load(NULL, 0) != 0) {
        fprintf(stderr, "drake: %s\n", failure);
        abort();
    }
}

#define X(name, n, lib)                                                                   \
    void name##_(PARAMS_##n) {                                                            \
        ensure();                                                                         \
        ((void (*)(PARAMS_##n))p_##name)(ARGS_##n);                                       \
    }
ROUTINES
#undef X
