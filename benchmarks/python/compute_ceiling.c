/* The machine's own scaling ceiling for sweep_bench.py: ITEMS independent CPU-only work
 * items (a fixed chain of integer multiply-add and xor-shift in registers: no allocation,
 * no memory traffic) on THREADS threads, each thread claiming the next item from one atomic
 * counter (as rayon's workers take runs; one claim per item). Prints the wall time of the
 * items in seconds (thread start to join, the process start excluded).
 *
 *   cc -O2 -pthread compute_ceiling.c -o compute_ceiling
 *   ./compute_ceiling ITEMS ITERS THREADS
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static long items, iters;
static atomic_long next_item;
/* One result slot per thread, a cache line apart (nothing shared while computing). */
static struct {
    volatile uint64_t sink;
    char pad[56];
} slots[64];

static uint64_t work(uint64_t x, long n) {
    for (long k = 0; k < n; k++) {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        x ^= x >> 29;
    }
    return x;
}

static void *worker(void *arg) {
    long t = (long)arg;
    uint64_t acc = 0;
    for (;;) {
        long i = atomic_fetch_add_explicit(&next_item, 1, memory_order_relaxed);
        if (i >= items) break;
        acc += work((uint64_t)i + 1, iters);
    }
    slots[t].sink = acc;
    return NULL;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s ITEMS ITERS THREADS\n", argv[0]);
        return 2;
    }
    items = atol(argv[1]);
    iters = atol(argv[2]);
    long threads = atol(argv[3]);
    if (items < 1 || iters < 1 || threads < 1 || threads > 64) {
        fprintf(stderr, "ITEMS, ITERS >= 1 and 1 <= THREADS <= 64\n");
        return 2;
    }
    pthread_t tid[64];
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long t = 0; t < threads; t++) pthread_create(&tid[t], NULL, worker, (void *)t);
    for (long t = 0; t < threads; t++) pthread_join(tid[t], NULL);
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.9f\n", (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec));
    return 0;
}
