/* The board side of crplan's protocol: src/crplan/hardware/protocol.py is the one
 * description of the frame format -- a body (LEN, SEQ, TYPE, PAYLOAD, CRC-16/CCITT-FALSE
 * big-endian over LEN..PAYLOAD) COBS-encoded between two SYNC = 0x00 delimiters, so no
 * delimiter is ever inside a frame. This file mirrors its constants; a test
 * (tests/hardware/test_protocol.py) reads the #defines and enums below and compares them
 * with protocol.py's. */
#ifndef CRPLAN_PROTOCOL_H
#define CRPLAN_PROTOCOL_H

#include <stdint.h>

#define SYNC 0x00
#define MIN_BODY 5
/* Motors on the board: section k's motor m (from 1) is board motor 2 (k - 1) + (m - 1). */
#define MOTORS 8
/* The payload sizes that grow with MOTORS (protocol.py's MESSAGES): STATE carries every
 * motor's commanded position and encoder, DONE and MANUAL every encoder. */
#define STATE_SIZE (10 + 4 * MOTORS)
#define DONE_SIZE (5 + 2 * MOTORS)
#define MANUAL_SIZE (3 + 2 * MOTORS)
#define HELLO_SIZE 8
#define MAX_PAYLOAD STATE_SIZE
#define MAX_BODY (MIN_BODY + MAX_PAYLOAD)
#define MAX_ENCODED (MAX_BODY + 1)
#define MAX_FRAME (MAX_ENCODED + 2)
#define WINDOW 4
#define RESEND_MS 200 /* the host's is 50 ms: a host writing its store may ACK late */
#define PROTOCOL_VERSION 4
/* An encoder may read this many steps from the commanded position before the alarm. */
#define POSITION_TOLERANCE_STEPS 2
/* What an encoder whose AMT22 check bits fail reads: an error, never a position. */
#define UNREADABLE (-32768)
#define HALF_RANGE 350

enum {
    T_ACK = 0x00, T_CONNECT = 0x01, T_HELLO = 0x02, T_NOSESSION = 0x03,
    T_STATUS = 0x10, T_HOME = 0x11, T_MOVE = 0x12, T_STOP = 0x13, T_CLEAR = 0x14,
    T_MANUAL_MODE = 0x15,
    T_REPLY = 0x20, T_STATE = 0x21, T_DONE = 0x22, T_MANUAL = 0x23
};
enum { OK, E_ALARM, E_RANGE, E_BAD, E_QUEUE_FULL, E_NOT_HOMED, E_STOPPED };
enum { DONE_OK, DONE_ALARM, DONE_STOPPED, DONE_CANCELLED, DONE_RANGE };
enum { F_MOVING = 1, F_ALARM = 2, F_HOMED = 4, F_STOPPED = 8, F_MANUAL = 16 };
enum { A_NONE, A_ENCODER_DISAGREES, A_CHECK_BITS };

uint16_t crc16(const uint8_t *data, uint8_t n);

/* The frame parser: feed bytes one by one; returns 1 when a checked frame's body is in
 * *body (body[0] = LEN, body[1] = SEQ, body[2] = TYPE, payload from body[3], LEN - MIN_BODY
 * bytes of it; body must hold MAX_BODY bytes). Only what lies between two SYNC bytes is
 * decoded: bytes before the first SYNC, and stretches longer than MAX_ENCODED, are
 * dropped. */
typedef struct {
    uint8_t buf[MAX_ENCODED];
    uint8_t n;
    uint8_t synced;   /* a SYNC seen: buf starts after a delimiter */
    uint8_t overflow; /* this stretch ran past MAX_ENCODED: drop it at the next SYNC */
} parser_t;
uint8_t parser_feed(parser_t *p, uint8_t byte, uint8_t *body);

/* The reliable link's sender and receiver state. Frames in flight are kept as bodies
 * (body[0] = LEN, body[1] = SEQ), COBS-encoded as they are written. */
typedef struct {
    uint8_t next_seq, expected;
    uint8_t unacked_n;                      /* frames in flight, oldest first */
    uint8_t unacked[WINDOW][MAX_BODY];
    uint8_t pending_n, pending_head;        /* queued, waiting for window room */
    uint8_t pending[12][MAX_PAYLOAD + 2];   /* [0] = type, [1] = payload length */
    uint32_t last_progress, last_resend;
    uint16_t resends;
} link_t;

void link_reset(link_t *l, uint8_t send_seq, uint8_t expected, uint32_t now);
uint8_t link_send(link_t *l, uint8_t type, const uint8_t *payload, uint8_t n, uint32_t now);
void link_control(uint8_t seq, uint8_t type, const uint8_t *payload, uint8_t n);
void link_on_ack(link_t *l, uint8_t ack, uint32_t now);
void link_poll(link_t *l, uint32_t now);

/* Provided by main.c: write bytes to the UART. */
void uart_write(const uint8_t *data, uint8_t n);

#endif
