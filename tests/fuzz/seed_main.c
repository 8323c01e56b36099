/*
 * seed_main.c — writes a harness's seed inputs (fuzz_seed(), built from the project's own
 * encoders) as files seed_000 ... into the directory given as the only argument. Linked with one
 * harness source, without libFuzzer (mk/fuzz.mk); run by the build before the fuzzer.
 */
#include <stdio.h>

#include "fuzz_common.h"

int main(int argc, char **argv)
{
    static uint8_t buf[1u << 16];
    unsigned k;
    if (argc != 2) {
        fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
        return 2;
    }
    for (k = 0u;; ++k) {
        char path[4096];
        FILE *f;
        size_t n = fuzz_seed(k, buf, sizeof buf);
        if (n == 0u) {
            break;
        }
        (void)snprintf(path, sizeof path, "%s/seed_%03u", argv[1], k);
        f = fopen(path, "wb");
        if (f == NULL || fwrite(buf, 1u, n, f) != n || fclose(f) != 0) {
            fprintf(stderr, "%s: cannot write %s\n", argv[0], path);
            return 1;
        }
    }
    printf("%u seeds written to %s\n", k, argv[1]);
    return k > 0u ? 0 : 1;
}
