/* Which C library functions give other bits on another platform: the functions our native FMUs
 * call (and sqrt, which IEEE 754 rounds correctly, as the control), each on 20000 arguments in
 * the ranges the models use, printed as the hexadecimal bit patterns of the results, one line per
 * argument set. The arguments come from an integer generator (xorshift64) and one exactly
 * rounded scaling each, so every platform evaluates the functions at the same doubles; a test
 * compares the lines of the platforms (tests/test_native_emulated.py). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static uint64_t state = 88172645463325252ULL;

/* lo + (hi - lo) * u, u uniform on [0, 1) with 53 random bits */
static double uniform(double lo, double hi) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return lo + (hi - lo) * ((double)(state >> 11) * 0x1p-53);
}

static unsigned long long bits(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return (unsigned long long)b;
}

int main(void) {
    /* the column order: exp log1p cbrt sin cos tanh expm1 log sqrt */
    for (int i = 0; i < 20000; i++) {
        double gauss = uniform(-40.0, 0.0), positive = uniform(0.0, 5.0), signed_ = uniform(-5.0, 5.0),
               angle = uniform(-4.0, 4.0);
        printf("%llx %llx %llx %llx %llx %llx %llx %llx %llx\n", bits(exp(gauss)), bits(log1p(positive)),
               bits(cbrt(signed_)), bits(sin(angle)), bits(cos(angle)), bits(tanh(signed_)), bits(expm1(signed_)),
               bits(log(positive + 0.5)), bits(sqrt(positive)));
    }
    return 0;
}
