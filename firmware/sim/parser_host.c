/* The firmware's frame parser (firmware/protocol.c) compiled for the host, for the
 * parser's fuzz test (tests/hardware/test_protocol.py): reads streams from stdin, each a
 * 4-byte little-endian length and that many bytes, feeds each to a fresh parser byte by
 * byte, and prints every frame it accepts as "STREAM SEQ TYPE PAYLOAD-HEX", one a line.
 *
 *     cc -I firmware -o parser_host firmware/sim/parser_host.c firmware/protocol.c
 */
#include <stdio.h>
#include <string.h>

#include "../protocol.h"

void uart_write(const uint8_t *data, uint8_t n)
{
    (void)data;
    (void)n; /* the parser never writes */
}

int main(void)
{
    unsigned char head[4];
    unsigned long stream = 0;
    while (fread(head, 1, 4, stdin) == 4) {
        unsigned long n = head[0] | head[1] << 8 | (unsigned long)head[2] << 16 |
                          (unsigned long)head[3] << 24;
        parser_t parser;
        memset(&parser, 0, sizeof parser);
        uint8_t body[MAX_BODY];
        for (unsigned long i = 0; i < n; i++) {
            int c = getchar();
            if (c == EOF)
                return 1;
            if (parser_feed(&parser, (uint8_t)c, body)) {
                printf("%lu %u %u ", stream, body[1], body[2]);
                for (uint8_t k = 3; k + 2 < body[0]; k++)
                    printf("%02x", body[k]);
                printf("\n");
            }
        }
        stream++;
    }
    return 0;
}
