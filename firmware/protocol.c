/* The board side of crplan's protocol (see protocol.h). */
#include <string.h>

#include "protocol.h"

uint16_t crc16(const uint8_t *data, uint8_t n)
{
    uint16_t crc = 0xFFFF;
    while (n--) {
        crc ^= (uint16_t)(*data++) << 8;
        for (uint8_t i = 0; i < 8; i++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
    }
    return crc;
}

static uint8_t known_type(uint8_t t)
{
    return t <= T_NOSESSION || (t >= T_STATUS && t <= T_MANUAL_MODE) ||
           (t >= T_REPLY && t <= T_MANUAL);
}

/* Drop the first byte of the buffer and rescan it for the next SYNC. */
static void parser_skip(parser_t *p)
{
    uint8_t i = 1;
    while (i < p->n && p->buf[i] != SYNC)
        i++;
    memmove(p->buf, p->buf + i, p->n - i);
    p->n -= i;
}

static uint8_t parser_check(parser_t *p, uint8_t *frame)
{
    for (;;) {
        if (p->n < 2)
            return 0;
        uint8_t len = p->buf[1];
        if (len < MIN_FRAME || len > MAX_FRAME) {
            parser_skip(p);
            continue;
        }
        if (p->n < len)
            return 0;
        uint16_t crc = ((uint16_t)p->buf[len - 2] << 8) | p->buf[len - 1];
        if (crc16(p->buf + 1, len - 3) != crc || !known_type(p->buf[3])) {
            parser_skip(p);
            continue;
        }
        memcpy(frame, p->buf, len);
        memmove(p->buf, p->buf + len, p->n - len);
        p->n -= len;
        return 1;
    }
}

uint8_t parser_feed(parser_t *p, uint8_t byte, uint8_t *frame)
{
    if (p->n == 0 && byte != SYNC)
        return 0;
    if (p->n == MAX_FRAME)
        parser_skip(p);
    p->buf[p->n++] = byte;
    return parser_check(p, frame);
}

static uint8_t encode(uint8_t *out, uint8_t seq, uint8_t type, const uint8_t *payload,
                      uint8_t n)
{
    out[0] = SYNC;
    out[1] = MIN_FRAME + n;
    out[2] = seq;
    out[3] = type;
    memcpy(out + 4, payload, n);
    uint16_t crc = crc16(out + 1, 3 + n);
    out[4 + n] = crc >> 8;
    out[5 + n] = crc & 0xFF;
    return MIN_FRAME + n;
}

void link_control(uint8_t seq, uint8_t type, const uint8_t *payload, uint8_t n)
{
    uint8_t frame[MAX_FRAME];
    uart_write(frame, encode(frame, seq, type, payload, n));
}

void link_reset(link_t *l, uint8_t send_seq, uint8_t expected, uint32_t now)
{
    l->next_seq = send_seq;
    l->expected = expected;
    l->unacked_n = l->pending_n = l->pending_head = 0;
    l->last_progress = now;
}

static void link_fill(link_t *l, uint32_t now)
{
    while (l->pending_n && l->unacked_n < WINDOW) {
        uint8_t *item = l->pending[l->pending_head];
        uint8_t *frame = l->unacked[l->unacked_n++];
        uint8_t len = encode(frame, l->next_seq++, item[0], item + 2, item[1]);
        l->pending_head = (l->pending_head + 1) % 12;
        l->pending_n--;
        if (l->unacked_n == 1)
            l->last_progress = now;
        uart_write(frame, len);
    }
}

uint8_t link_send(link_t *l, uint8_t type, const uint8_t *payload, uint8_t n, uint32_t now)
{
    if (l->pending_n == 12)
        return 0; /* the host is not reading: drop (it will ask for the status) */
    uint8_t *item = l->pending[(l->pending_head + l->pending_n) % 12];
    item[0] = type;
    item[1] = n;
    memcpy(item + 2, payload, n);
    l->pending_n++;
    link_fill(l, now);
    return 1;
}

static uint8_t before(uint8_t a, uint8_t b)
{
    uint8_t d = b - a;
    return d > 0 && d < 128;
}

static void link_resend(link_t *l, uint32_t now)
{
    l->last_resend = l->last_progress = now;
    for (uint8_t i = 0; i < l->unacked_n; i++) {
        l->resends++;
        uart_write(l->unacked[i], l->unacked[i][1]);
    }
}

void link_on_ack(link_t *l, uint8_t ack, uint32_t now)
{
    uint8_t dropped = 0;
    while (dropped < l->unacked_n && before(l->unacked[dropped][2], ack))
        dropped++;
    if (dropped) {
        memmove(l->unacked[0], l->unacked[dropped], (l->unacked_n - dropped) * MAX_FRAME);
        l->unacked_n -= dropped;
        l->last_progress = now;
        link_fill(l, now);
    } else if (l->unacked_n && ack == l->unacked[0][2] && now - l->last_resend >= RESEND_MS / 4) {
        link_resend(l, now);
    }
}

void link_poll(link_t *l, uint32_t now)
{
    if (l->unacked_n && now - l->last_progress >= RESEND_MS)
        link_resend(l, now);
}
