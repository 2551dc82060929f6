/* crplan's controller firmware for the prototype's ATmega2560 (Arduino Mega 2560), 16 MHz.
 *
 * The C twin of crplan.hardware.sim_board.Firmware: the protocol's board side, a motion
 * queue run one motor at a time (so never two motors of one section together), the
 * +-350-step range, AMT22 encoders read after every activation with their check bits, a
 * latched alarm cleared only by HOME then CLEAR, an emergency STOP that empties the queue.
 * A MOVE names its motor's absolute target (protocol version 4); the board works out the
 * steps from where that motor's last queued or running move ends or, with none, from pos[], which
 * holds the motor's encoder reading from HOME and from the end of its last activation.
 *
 * Pin map for MOTORS = 8 board motors (4 sections; Arduino Mega pin numbers in brackets):
 * one whole 8-bit port per signal, bit m for board motor m, so every per-motor write is
 * one bit of one port and no port is shared between two signals:
 *   STEP motor 0..7   PA0..PA7 [D22..D29]    DIR motor 0..7    PL0..PL7 [D49..D42]
 *   encoder CS 0..7   PC0..PC7 [D37..D30]    SPI SCK/MOSI/MISO PB1/PB2/PB3 [D52/D51/D50]
 *   SPI SS (output)   PB0 [D53]              moving LED        PB7 [D13]
 *   UART0 115200 8N1  PE0/PE1 [D0/D1] (the USB serial)
 *   joystick axes     ADC0..ADC7 [A0..A7] (PORTF): axis m moves board motor m (manual mode)
 * Board motor m is section m / 2 + 1, motor m % 2 + 1. A robot of n sections uses board
 * motors 0..2n-1; the others are homed with the rest and never driven by the host.
 * (Before protocol version 3 the board had 4 motors: DIR on PA4..PA7, CS on PC0..PC3.)
 */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <string.h>
#include <util/delay.h>

#include "amt22.h"
#include "protocol.h"

#if MOTORS > 8
#error "one 8-bit port per signal (STEP on PORTA, DIR on PORTL, CS on PORTC): at most 8 motors"
#endif
/* The bits of a port that are the motors' (all eight for MOTORS = 8). */
#define MOTOR_BITS ((uint8_t)((1u << MOTORS) - 1))

#define QUEUE 8
#define TIMER1_HZ 2000000UL /* prescaler 8 */
#define MAX_RATE 1000       /* steps/s */
#define ACCEL 5000.0        /* steps/s^2 */
#define RAMP 128
#define DEADBAND 100     /* ADC counts from the centre (512) before an axis moves */
#define MANUAL_CHUNK 10  /* steps per manual activation */
#define MANUAL_POLL_MS 10

/* ------------------------------------------------------------------ UART */
static volatile uint8_t rx_buf[256], tx_buf[256];
static volatile uint8_t rx_head, rx_tail, tx_head, tx_tail;

ISR(USART0_RX_vect) { rx_buf[rx_head++] = UDR0; }

ISR(USART0_UDRE_vect)
{
    if (tx_head == tx_tail)
        UCSR0B &= ~_BV(UDRIE0);
    else
        UDR0 = tx_buf[tx_tail++];
}

void uart_write(const uint8_t *data, uint8_t n)
{
    while (n--) {
        while ((uint8_t)(tx_head + 1) == tx_tail)
            ; /* full: the UDRE interrupt drains it */
        tx_buf[tx_head++] = *data++;
        UCSR0B |= _BV(UDRIE0);
    }
}

static void uart_init(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = 16; /* 115200 baud at 16 MHz with U2X */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
}

/* ------------------------------------------------------------------ time */
static volatile uint32_t ms;
ISR(TIMER0_COMPA_vect) { ms++; }

static uint32_t millis(void)
{
    uint8_t s = SREG;
    cli();
    uint32_t t = ms;
    SREG = s;
    return t;
}

/* ------------------------------------------------------------------ encoders (AMT22) */
static uint8_t spi_transfer(uint8_t b)
{
    SPDR = b;
    while (!(SPSR & _BV(SPIF)))
        ;
    return SPDR;
}

/* Steps from straight up, or UNREADABLE when a check bit fails. */
static int16_t read_encoder(uint8_t m)
{
    PORTC &= ~_BV(m);
    _delay_us(3);
    uint16_t w = (uint16_t)spi_transfer(0) << 8;
    _delay_us(3);
    w |= spi_transfer(0);
    _delay_us(3);
    PORTC |= _BV(m);
    if (((w >> 15) & 1) != (1 ^ amt22_parity(w, 1)) || ((w >> 14) & 1) != (1 ^ amt22_parity(w, 0)))
        return UNREADABLE;
    uint32_t counts = (w & 0x3FFF) >> 2; /* 12-bit model */
    int16_t s = (int16_t)(((counts * 800 + 2048) / 4096) % 800);
    return s >= 400 ? s - 800 : s;
}

/* ------------------------------------------------------------------ motion */
/* A queued activation: its steps, worked out from its target when the MOVE came. */
typedef struct { uint16_t act; uint8_t motor; int16_t steps; } move_t;

static uint16_t ramp[RAMP];
static uint8_t ramp_n;
static volatile uint8_t active, finished, cur_motor;
static volatile int8_t cur_dir;
static volatile uint16_t cur_n, cur_done;
static volatile int16_t pos[MOTORS];
static uint16_t cur_act;

static move_t queue[QUEUE];
static uint8_t q_head, q_n;

static void ramp_init(void)
{
    /* D. Austin's / Atmel AVR446 recurrence: c0 = 0.676 f sqrt(2 / a), then
     * c_i = c_{i-1} - 2 c_{i-1} / (4 i + 1) down to the maximum rate. */
    float c = 0.676f * TIMER1_HZ * 0.02f; /* sqrt(2 / 5000) = 0.02 */
    const float cmin = (float)TIMER1_HZ / MAX_RATE;
    for (ramp_n = 0; ramp_n < RAMP; ramp_n++) {
        ramp[ramp_n] = (uint16_t)(c < cmin ? cmin : c);
        if (c <= cmin)
            break;
        c -= 2.0f * c / (4.0f * (ramp_n + 1) + 1.0f);
    }
    if (ramp_n == RAMP)
        ramp_n = RAMP - 1;
}

ISR(TIMER1_COMPA_vect)
{
    if (!active)
        return;
    PORTA |= _BV(cur_motor);
    _delay_us(2); /* DRV8825 / A4988: >= 1.9 us high */
    PORTA &= ~_BV(cur_motor);
    pos[cur_motor] += cur_dir;
    uint16_t done = ++cur_done;
    if (done >= cur_n) {
        active = 0;
        finished = 1;
        TCCR1B &= ~_BV(CS11);
        PORTB &= ~_BV(PB7);
        return;
    }
    uint16_t k = done < cur_n - done ? done : cur_n - done;
    OCR1A = ramp[k < ramp_n ? k : ramp_n];
}

static void motion_start(const move_t *mv)
{
    cur_act = mv->act;
    cur_motor = mv->motor;
    cur_dir = mv->steps > 0 ? 1 : -1;
    cur_n = mv->steps > 0 ? mv->steps : -mv->steps;
    cur_done = 0;
    if (cur_dir > 0) /* PORTL is no ISR's: this read-modify-write is not interrupted */
        PORTL |= _BV(cur_motor);
    else
        PORTL &= ~_BV(cur_motor);
    PORTB |= _BV(PB7);
    _delay_us(5); /* DIR set-up time */
    TCNT1 = 0;
    OCR1A = ramp[0];
    active = 1;
    TCCR1B |= _BV(CS11);
}

/* ------------------------------------------------------------------ the board */
static link_t link;
static parser_t parser;
static uint16_t boot;
static int32_t session = -1;
static uint8_t homed, alarm, rehomed, stopped, manual;
static int16_t manual_steps[MOTORS];
static uint32_t last_poll;
static uint16_t last_act;
static uint16_t EEMEM boot_count;

static void put16(uint8_t *p, uint16_t v) { p[0] = v & 0xFF; p[1] = v >> 8; }

static void send(uint8_t type, const uint8_t *payload, uint8_t n)
{
    link_send(&link, type, payload, n, millis());
}

static void read_all(int16_t *enc)
{
    for (uint8_t m = 0; m < MOTORS; m++)
        enc[m] = read_encoder(m);
}

static void send_done(uint16_t act, uint8_t result, int16_t steps, const int16_t *enc)
{
    uint8_t p[DONE_SIZE];
    put16(p, act);
    p[2] = result;
    put16(p + 3, (uint16_t)steps);
    for (uint8_t m = 0; m < MOTORS; m++)
        put16(p + 5 + 2 * m, (uint16_t)enc[m]);
    send(T_DONE, p, sizeof p);
}

static void flush_queue(void)
{
    int16_t none[MOTORS]; /* a cancelled activation's encoders: none read */
    for (uint8_t m = 0; m < MOTORS; m++)
        none[m] = UNREADABLE;
    while (q_n) {
        send_done(queue[q_head].act, DONE_CANCELLED, 0, none);
        q_head = (q_head + 1) % QUEUE;
        q_n--;
    }
}

static void finish_manual(uint8_t result);

static void finish(uint8_t result)
{
    if (cur_act == 0) {
        finish_manual(result);
        return;
    }
    int16_t enc[MOTORS];
    last_act = cur_act;
    read_all(enc);
    if (result == DONE_OK) {
        for (uint8_t m = 0; m < MOTORS; m++)
            if (enc[m] == UNREADABLE) {
                result = DONE_ALARM;
                alarm = A_CHECK_BITS;
            }
        int16_t d = enc[cur_motor] - pos[cur_motor];
        if (result == DONE_OK
            && (d > POSITION_TOLERANCE_STEPS || d < -POSITION_TOLERANCE_STEPS)) {
            result = DONE_ALARM;
            alarm = A_ENCODER_DISAGREES;
        }
        if (result == DONE_ALARM)
            rehomed = 0;
    }
    /* Where the motor is, for the next MOVE's steps and the next check: the encoder, so
     * steps lost within the tolerance are made up, never summed (an alarm waits for HOME). */
    if (result != DONE_ALARM && enc[cur_motor] != UNREADABLE)
        pos[cur_motor] = enc[cur_motor];
    int16_t done = cur_dir > 0 ? (int16_t)cur_done : -(int16_t)cur_done;
    send_done(cur_act, result, done, enc);
    if (result == DONE_ALARM)
        flush_queue();
}

static void start_next(void)
{
    while (!active && !finished && q_n && !alarm && !stopped) {
        move_t mv = queue[q_head];
        q_head = (q_head + 1) % QUEUE;
        q_n--;
        if (mv.steps) {
            motion_start(&mv);
            return;
        }
        /* At its target already: an activation of 0 steps, measured and reported now
         * (no pulse, no LED), so every act the host numbered gets its DONE. */
        cur_act = mv.act;
        cur_motor = mv.motor;
        cur_dir = 1;
        cur_n = cur_done = 0;
        finish(DONE_OK);
    }
}

/* An activation whose last pulse the interrupt has sent: measured and reported (a MOVE
 * computed before its motor's activation settles takes that activation's commanded end;
 * the host sends a motor's next MOVE only after its DONE, so it does not). */
static void settle(void)
{
    if (finished) {
        finished = 0;
        finish(DONE_OK);
    }
}

static uint16_t adc_read(uint8_t ch)
{
    ADMUX = _BV(REFS0) | ch; /* AVCC reference */
    ADCSRA = _BV(ADEN) | _BV(ADSC) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
    while (ADCSRA & _BV(ADSC))
        ;
    return ADC;
}

static int8_t deflection(uint8_t m)
{
    int16_t d = (int16_t)adc_read(m) - 512;
    return d > DEADBAND ? 1 : d < -DEADBAND ? -1 : 0;
}

static void report_manual(void)
{
    for (uint8_t m = 0; m < MOTORS; m++) {
        if (!manual_steps[m] || (manual && deflection(m)))
            continue;
        uint8_t p[MANUAL_SIZE];
        int16_t enc[MOTORS];
        read_all(enc);
        p[0] = m;
        put16(p + 1, (uint16_t)manual_steps[m]);
        for (uint8_t i = 0; i < MOTORS; i++)
            put16(p + 3 + 2 * i, (uint16_t)enc[i]);
        send(T_MANUAL, p, sizeof p);
        manual_steps[m] = 0;
    }
}

static void poll_joysticks(void)
{
    last_poll = millis();
    report_manual();
    for (uint8_t m = 0; m < MOTORS; m++) {
        int8_t d = deflection(m);
        int16_t target = pos[m] + d * MANUAL_CHUNK;
        if (d && target <= HALF_RANGE && target >= -HALF_RANGE) {
            move_t mv = {0, m, (int16_t)(d * MANUAL_CHUNK)};
            motion_start(&mv);
            return;
        }
    }
}

/* A manual activation ended: count it, check its encoder, report released axes. */
static void finish_manual(uint8_t result)
{
    int16_t done = cur_dir > 0 ? (int16_t)cur_done : -(int16_t)cur_done;
    manual_steps[cur_motor] += done;
    int16_t e = read_encoder(cur_motor), d = e - pos[cur_motor];
    if (e == UNREADABLE || d > POSITION_TOLERANCE_STEPS || d < -POSITION_TOLERANCE_STEPS) {
        alarm = e == UNREADABLE ? A_CHECK_BITS : A_ENCODER_DISAGREES;
        rehomed = 0;
        manual = 0;
    } else {
        pos[cur_motor] = e; /* as at the end of a queued activation (finish) */
    }
    if (result != DONE_OK)
        manual = 0;
    if (!manual)
        report_manual();
}

/* Why the board refuses to move now, or OK: a latched alarm, a stop, not homed. */
static uint8_t refusal(void)
{
    if (alarm)
        return E_ALARM;
    if (stopped)
        return E_STOPPED;
    if (!homed)
        return E_NOT_HOMED;
    return OK;
}

static uint8_t cmd_manual(uint8_t on)
{
    if (!on) {
        manual = 0;
        if (!active && !finished)
            report_manual();
        return OK;
    }
    uint8_t refused = refusal();
    if (refused)
        return refused;
    if (active || q_n || finished)
        return E_BAD;
    manual = 1;
    last_poll = millis();
    return OK;
}

static uint8_t cmd_home(void)
{
    if (active || q_n)
        return E_BAD;
    int16_t enc[MOTORS];
    read_all(enc);
    for (uint8_t m = 0; m < MOTORS; m++)
        if (enc[m] == UNREADABLE) {
            alarm = A_CHECK_BITS;
            rehomed = 0;
            return E_ALARM;
        }
    cli();
    for (uint8_t m = 0; m < MOTORS; m++)
        pos[m] = enc[m];
    sei();
    homed = 1;
    rehomed = alarm != 0;
    return OK;
}

/* Where motor m will be when the moves given so far are done: pos[m] (its encoder's
 * reading when it last stopped, plus the pulses since), what is left of its activation
 * now running, its queued moves' steps. */
static int16_t projected(uint8_t m)
{
    cli();
    int16_t base = pos[m];
    if (active && cur_motor == m)
        base += cur_dir * (int16_t)(cur_n - cur_done);
    sei();
    for (uint8_t i = 0; i < q_n; i++) {
        const move_t *q = &queue[(q_head + i) % QUEUE];
        if (q->motor == m)
            base += q->steps;
    }
    return base;
}

static uint8_t cmd_move(const uint8_t *p)
{
    uint16_t act = p[0] | (uint16_t)p[1] << 8;
    uint8_t motor = p[2];
    int16_t target = (int16_t)(p[3] | (uint16_t)p[4] << 8);
    if (motor >= MOTORS || manual)
        return E_BAD;
    settle(); /* a motor whose last pulse is out is measured before it is moved again */
    uint8_t refused = refusal();
    if (refused)
        return refused;
    if (q_n >= QUEUE)
        return E_QUEUE_FULL;
    if (target > HALF_RANGE || target < -HALF_RANGE)
        return E_RANGE;
    move_t *slot = &queue[(q_head + q_n) % QUEUE];
    slot->act = act;
    slot->motor = motor;
    slot->steps = target - projected(motor);
    q_n++;
    return OK;
}

static uint8_t cmd_stop(void)
{
    cli();
    uint8_t was = active;
    active = 0;
    TCCR1B &= ~_BV(CS11);
    sei();
    PORTB &= ~_BV(PB7);
    if (was || finished) {
        finished = 0;
        finish(DONE_STOPPED);
    }
    flush_queue();
    stopped = 1;
    return OK;
}

static uint8_t cmd_clear(void)
{
    if (alarm && !rehomed)
        return E_NOT_HOMED;
    alarm = 0;
    stopped = 0;
    rehomed = 0;
    return OK;
}

static void send_state(uint8_t seq)
{
    uint8_t p[STATE_SIZE];
    int16_t enc[MOTORS];
    read_all(enc);
    p[0] = seq;
    p[1] = ((active || q_n || finished) ? F_MOVING : 0) | (alarm ? F_ALARM : 0) |
           (homed ? F_HOMED : 0) | (stopped ? F_STOPPED : 0) | (manual ? F_MANUAL : 0);
    p[2] = alarm;
    p[3] = QUEUE - q_n;
    put16(p + 4, boot);
    put16(p + 6, last_act);
    cli();
    for (uint8_t m = 0; m < MOTORS; m++)
        put16(p + 8 + 2 * m, (uint16_t)pos[m]);
    sei();
    for (uint8_t m = 0; m < MOTORS; m++)
        put16(p + 8 + 2 * MOTORS + 2 * m, (uint16_t)enc[m]);
    put16(p + 8 + 4 * MOTORS, link.resends);
    send(T_STATE, p, sizeof p);
}

static void on_command(uint8_t seq, uint8_t type, const uint8_t *p, uint8_t n)
{
    uint8_t code;
    if (type == T_STATUS) {
        send_state(seq);
        return;
    }
    switch (type) {
    case T_HOME: code = cmd_home(); break;
    case T_MOVE: code = n == 5 ? cmd_move(p) : E_BAD; break;
    case T_STOP: code = cmd_stop(); break;
    case T_CLEAR: code = cmd_clear(); break;
    case T_MANUAL_MODE: code = n == 1 ? cmd_manual(p[0]) : E_BAD; break;
    default: code = E_BAD;
    }
    uint8_t reply[2] = {seq, code};
    send(T_REPLY, reply, 2);
}

static void on_frame(const uint8_t *f)
{
    uint8_t len = f[0], seq = f[1], type = f[2], n = len - MIN_BODY;
    const uint8_t *p = f + 3;
    uint32_t now = millis();
    if (type == T_ACK) {
        if (session >= 0)
            link_on_ack(&link, seq, now);
        return;
    }
    if (type == T_CONNECT && n == 2) {
        uint16_t nonce = p[0] | (uint16_t)p[1] << 8;
        if ((int32_t)nonce != session) {
            session = nonce;
            link_reset(&link, 0, seq, now);
        }
        uint8_t hello[HELLO_SIZE];
        put16(hello, nonce);
        put16(hello + 2, boot);
        hello[4] = PROTOCOL_VERSION;
        hello[5] = WINDOW;
        hello[6] = QUEUE;
        hello[7] = MOTORS;
        link_control(0, T_HELLO, hello, sizeof hello);
        return;
    }
    if (type < T_STATUS)
        return; /* HELLO, NOSESSION: the host's, not ours */
    if (session < 0) {
        uint8_t b[2];
        put16(b, boot);
        link_control(0, T_NOSESSION, b, 2);
        return;
    }
    if (seq != link.expected) {
        link_control(link.expected, T_ACK, 0, 0);
        return;
    }
    link.expected++;
    link_control(link.expected, T_ACK, 0, 0);
    on_command(seq, type, p, n);
}

/* Sleep until the next interrupt (a received byte, a STEP pulse, a byte sent, the
 * millisecond tick) when nothing waits for the loop: no byte received and no activation
 * finished. Everything the loop does on a clock reads millis(), whose tick wakes it, so
 * nothing waits longer than a millisecond; sei() lets the next instruction run first, so
 * an interrupt between the check and the SLEEP still wakes it. */
static void idle(void)
{
    cli();
    if (rx_tail == rx_head && !finished) {
        set_sleep_mode(SLEEP_MODE_IDLE);
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    }
    sei();
}

int main(void)
{
    DDRA = MOTOR_BITS;                             /* STEP */
    DDRL = MOTOR_BITS;                             /* DIR */
    DDRC = MOTOR_BITS;                             /* encoder CS, idle high */
    PORTC = MOTOR_BITS;
    DDRB = _BV(PB0) | _BV(PB1) | _BV(PB2) | _BV(PB7); /* SS, SCK, MOSI out; LED */
    SPCR = _BV(SPE) | _BV(MSTR) | _BV(SPR0);       /* master, f/16 = 1 MHz */
    TCCR0A = _BV(WGM01);                           /* Timer0: 1 kHz tick */
    TCCR0B = _BV(CS01) | _BV(CS00);
    OCR0A = 249;
    TIMSK0 = _BV(OCIE0A);
    TCCR1B = _BV(WGM12);                           /* Timer1: CTC, started per activation */
    TIMSK1 = _BV(OCIE1A);
    ramp_init();
    uart_init();
    boot = eeprom_read_word(&boot_count) + 1;
    if (boot == 0)
        boot = 1;
    eeprom_write_word(&boot_count, boot);
    sei();
    uint8_t b[2];
    put16(b, boot);
    link_control(0, T_NOSESSION, b, 2);

    uint8_t frame[MAX_BODY];
    for (;;) {
        while (rx_tail != rx_head) {
            uint8_t byte = rx_buf[rx_tail++];
            if (parser_feed(&parser, byte, frame))
                on_frame(frame);
        }
        settle();
        start_next();
        if (manual && !active && !finished && millis() - last_poll >= MANUAL_POLL_MS)
            poll_joysticks();
        link_poll(&link, millis());
        idle();
    }
}
