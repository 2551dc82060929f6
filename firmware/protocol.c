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

/* Every message's payload size (protocol.py's MESSAGES), 0xFF for an unknown TYPE. */
static uint8_t payload_size(uint8_t t)
{
    switch (t) {
    case T_ACK: case T_STATUS: case T_HOME: case T_STOP: case T_CLEAR: return 0;
    case T_CONNECT: case T_NOSESSION: case T_REPLY: return 2;
    case T_HELLO: return HELLO_SIZE;
    case T_MOVE: return 5;
    case T_MANUAL_MODE: return 1;
    case T_STATE: return STATE_SIZE;
    case T_DONE: return DONE_SIZE;
    case T_MANUAL: return MANUAL_SIZE;
    default: return 0xFF;
    }
}

/* COBS-decode in[0..n) into out; its length, or 0 where in is not a whole encoding. */
static uint8_t cobs_decode(const uint8_t *in, uint8_t n, uint8_t *out)
{
    uint8_t i = 0, k = 0;
    while (i < n) {
        uint8_t code = in[i];
        if (code == 0 || (uint16_t)i + code > n)
            return 0;
        for (uint8_t j = 1; j < code; j++) {
            if (k == MAX_BODY)
                return 0;
            out[k++] = in[i + j];
        }
        i += code;
        if (code < 0xFF && i < n) {
            if (k == MAX_BODY)
                return 0;
            out[k++] = 0;
        }
    }
    return k;
}

/* The frame between two delimiters, checked: COBS, LEN, CRC, TYPE, payload size. */
static uint8_t parser_check(const parser_t *p, uint8_t *body)
{
    if (p->n <= MIN_BODY || p->overflow)
        return 0;
    uint8_t len = cobs_decode(p->buf, p->n, body);
    if (len < MIN_BODY || body[0] != len)
        return 0;
    uint16_t crc = ((uint16_t)body[len - 2] << 8) | body[len - 1];
    if (crc16(body, len - 2) != crc)
        return 0;
    return payload_size(body[2]) == len - MIN_BODY;
}

uint8_t parser_feed(parser_t *p, uint8_t byte, uint8_t *body)
{
    if (byte == SYNC) {
        uint8_t ok = p->synced && parser_check(p, body);
        p->n = 0;
        p->synced = 1;
        p->overflow = 0;
        return ok;
    }
    if (!p->synced)
        return 0; /* maybe the tail of a frame: wait for a delimiter */
    if (p->n == MAX_ENCODED)
        p->overflow = 1;
    else
        p->buf[p->n++] = byte;
    return 0;
}

/* Write a body as a frame: SYNC, COBS(body), SYNC (bodies are shorter than 254 bytes,
 * so every block ends at a zero or at the end). */
static void write_body(const uint8_t *body)
{
    uint8_t out[MAX_FRAME], len = body[0], n = 2, code_at = 1, code = 1;
    out[0] = SYNC;
    for (uint8_t i = 0; i < len; i++) {
        if (body[i]) {
            out[n++] = body[i];
            code++;
        } else {
            out[code_at] = code;
            code_at = n++;
            code = 1;
        }
    }
    out[code_at] = code;
    out[n++] = SYNC;
    uart_write(out, n);
}

static void encode(uint8_t *body, uint8_t seq, uint8_t type, const uint8_t *payload,
                   uint8_t n)
{
    body[0] = MIN_BODY + n;
    body[1] = seq;
    body[2] = type;
    memcpy(body + 3, payload, n);
    uint16_t crc = crc16(body, 3 + n);
    body[3 + n] = crc >> 8;
    body[4 + n] = crc & 0xFF;
}

void link_control(uint8_t seq, uint8_t type, const uint8_t *payload, uint8_t n)
{
    uint8_t body[MAX_BODY];
    encode(body, seq, type, payload, n);
    write_body(body);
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
        uint8_t *body = l->unacked[l->unacked_n++];
        encode(body, l->next_seq++, item[0], item + 2, item[1]);
        l->pending_head = (l->pending_head + 1) % 12;
        l->pending_n--;
        if (l->unacked_n == 1)
            l->last_progress = now;
        write_body(body);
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

/* The board's retransmission timer is last_progress (it has no stall detector: a board
 * waits for its host however long it takes). */
static void link_resend(link_t *l, uint32_t now)
{
    l->last_resend = l->last_progress = now;
    for (uint8_t i = 0; i < l->unacked_n; i++) {
        l->resends++;
        write_body(l->unacked[i]);
    }
}

void link_on_ack(link_t *l, uint8_t ack, uint32_t now)
{
    uint8_t dropped = 0;
    while (dropped < l->unacked_n && before(l->unacked[dropped][1], ack))
        dropped++;
    if (dropped) {
        memmove(l->unacked[0], l->unacked[dropped], (l->unacked_n - dropped) * MAX_BODY);
        l->unacked_n -= dropped;
        l->last_progress = now;
        link_fill(l, now);
    } else if (l->unacked_n && ack == l->unacked[0][1] && now - l->last_resend >= RESEND_MS / 4) {
        link_resend(l, now);
    }
}

void link_poll(link_t *l, uint32_t now)
{
    if (l->unacked_n && now - l->last_progress >= RESEND_MS)
        link_resend(l, now);
}
