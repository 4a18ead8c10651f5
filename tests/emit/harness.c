/* A well-mixed environment (docs/semantics.md §4) around the generated firmware runtime, for the
 * differential test: N modules, each running ggc_choose / ggc_partner_fits / ggc_apply, and
 * the random stream of ggc/sim (xoshiro256** seeded by splitmix64).
 *
 *   harness N ATTEMPTS SEED   prints "t rule x y" per applied attempt, then the final states
 *                             and neighbour lists.                                          */
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include "ggc_rules.h"

static uint64_t rng[4];

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t next_u64(void)
{
    uint64_t result = rotl(rng[1] * 5u, 7) * 9u;
    uint64_t t = rng[1] << 17;
    rng[2] ^= rng[0];
    rng[3] ^= rng[1];
    rng[1] ^= rng[2];
    rng[0] ^= rng[3];
    rng[2] ^= t;
    rng[3] = rotl(rng[3], 45);
    return result;
}

static double next_double(void)
{
    return (double)(next_u64() >> 11) * 0x1.0p-53;
}

static void seed_rng(uint64_t seed)
{
    uint64_t x = seed;
    int i;
    for (i = 0; i < 4; i++) {
        uint64_t z;
        x += 0x9E3779B97F4A7C15u;
        z = x;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
        rng[i] = z ^ (z >> 31);
    }
    if (!(rng[0] | rng[1] | rng[2] | rng[3])) {
        rng[0] = 1;
    }
}

static long n;
static ggc_state_t *label;
static long *adj, *deg, *comp, *stack;

static void relabel(long start, long cid)
{
    long top = 0, j;
    stack[top++] = start;
    comp[start] = cid;
    while (top > 0) {
        long v = stack[--top];
        for (j = 0; j < deg[v]; j++) {
            long w = adj[v * n + j];
            if (comp[w] != cid) {
                comp[w] = cid;
                stack[top++] = w;
            }
        }
    }
}

static void unlink_half(long a, long b)
{
    long j;
    for (j = 0; j < deg[a]; j++) {
        if (adj[a * n + j] == b) {
            adj[a * n + j] = adj[a * n + deg[a] - 1];
            break;
        }
    }
    deg[a]--;
}

int main(int argc, char **argv)
{
    long attempts, t, i, j, fresh;
    if (argc != 4) {
        fprintf(stderr, "usage: harness N ATTEMPTS SEED\n");
        return 2;
    }
    n = atol(argv[1]);
    attempts = atol(argv[2]);
    seed_rng((uint64_t)strtoull(argv[3], NULL, 10));
    label = malloc(sizeof *label * (size_t)n);
    adj = malloc(sizeof *adj * (size_t)(n * n));
    deg = calloc((size_t)n, sizeof *deg);
    comp = malloc(sizeof *comp * (size_t)n);
    stack = malloc(sizeof *stack * (size_t)n);
    if (!label || !adj || !deg || !comp || !stack) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        label[i] = (ggc_state_t)GGC_FREE_STATE;
        comp[i] = i;
    }
    fresh = n;
    for (t = 1; t <= attempts; t++) {
        long m = (long)(next_double() * (double)n), o;
        int e;
        ggc_entry_t x;
        e = ggc_choose(label[m], ggc_first_entry(label[m]) == ggc_end_entry(label[m]) ? 0.0 : next_double(), 0);
        if (e < 0) {
            continue;
        }
        x = ggc_entry((unsigned)e);
        if (x.connected) {
            if (deg[m] == 0) {
                continue;
            }
            o = adj[m * n + (long)(next_double() * (double)deg[m])];
            if (!ggc_partner_fits((unsigned)e, label[o])) {
                continue;
            }
        } else {
            long k = (long)(next_double() * (double)(n - 1));
            o = k >= m ? k + 1 : k;
            if (!ggc_partner_fits((unsigned)e, label[o]) || comp[o] == comp[m]) {
                continue;
            }
        }
        switch (ggc_apply((unsigned)e, &label[m], &label[o])) {
        case GGC_ACTION_CONNECT:
            adj[m * n + deg[m]++] = o;
            adj[o * n + deg[o]++] = m;
            relabel(o, comp[m]);
            break;
        case GGC_ACTION_DISCONNECT:
            unlink_half(m, o);
            unlink_half(o, m);
            relabel(o, fresh++);
            break;
        default:
            break;
        }
        printf("%ld %u %ld %ld\n", t, (unsigned)x.rule, x.role == 0 ? m : o, x.role == 0 ? o : m);
    }
    printf("labels");
    for (i = 0; i < n; i++) {
        printf(" %u", (unsigned)label[i]);
    }
    printf("\n");
    for (i = 0; i < n; i++) {
        printf("adj %ld", i);
        for (j = 0; j < deg[i]; j++) {
            printf(" %ld", adj[i * n + j]);
        }
        printf("\n");
    }
    return 0;
}
