/* The AMT22 encoders' check bits, shared by the firmware (which verifies them) and the
 * simavr harness (which makes them): bit 15 is odd parity over bits 13, 11, ..., 1 and
 * bit 14 odd parity over bits 12, 10, ..., 0 of the 14-bit position. */
#ifndef CRPLAN_AMT22_H
#define CRPLAN_AMT22_H

#include <stdint.h>

/* XOR of the bits start, start + 2, ... below 14. */
static inline uint8_t amt22_parity(uint16_t w, uint8_t start)
{
    uint8_t p = 0;
    for (uint8_t bit = start; bit < 14; bit += 2)
        p ^= (w >> bit) & 1;
    return p;
}

#endif
