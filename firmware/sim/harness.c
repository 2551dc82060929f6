/* The simulated board for crplan's firmware: the firmware's own .elf in simavr's
 * ATmega2560, with the machine around it, counted independently of the firmware:
 *
 * - STEP pulses per motor from PORTA's pin changes (PA0..7, direction from PL0..7: the
 *   firmware's pin map, firmware/main.c); shafts turn with them, less the pulses a
 *   lost-steps fault swallows;
 * - activations from the moving LED (PB7) rising, their motor from the next pulse;
 * - the AMT22 encoders' SPI words (with their check bits) for the shaft positions,
 *   selected by PORTC's chip selects (PC0..7);
 * - the UART bridged to a pseudo-terminal, with byte faults (flip, drop) both ways;
 * - a reset of the AVR after 35 pulses of the K-th activation.
 *
 * Usage: harness FIRMWARE.elf [--start P0,P1,...] [--seed S] [--uart-corrupt P]
 *        [--uart-drop P] [--lost-steps MOTOR:K:N] [--reset K]
 *        [--encoder-misread MOTOR:K] [--speed X]      (board motors 0..7; X = 0: flat out
 *                                                       while computing, its sleep at 8x)
 * --start gives the first motors' shaft positions (at most MOTORS); the others start at 0.
 *        [--control PATH [--host-kill K --host-pid PID]]
 * With --control the board outlives its host: commands come from the FIFO PATH.cmd,
 * answers go to PATH.stats (replaced whole, numbered "n"), the pty's name to PATH.pty;
 * --host-kill sends SIGKILL to PID after 35 pulses of the K-th activation.
 * Prints "pty /dev/pts/N" on stdout; then answers "stats" on stdin with one JSON line,
 * holds joystick axis CH at ADC counts V (0..1023) on "adc CH V", and exits on "quit" or
 * end of input.
 */
#define _GNU_SOURCE
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "../amt22.h"
#include "../protocol.h" /* MOTORS: one count for the firmware and its machine */
#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_spi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"

#define FAULT_AFTER_PULSES 35

static avr_t *avr;
static int pty_master;
static unsigned long long rng_state = 88172645463325252ULL;
static double p_corrupt, p_drop, speed = 1.0;
static int lost_motor = -1, lost_k, lost_n, reset_k, misread_motor = -1, misread_k;
static int kill_k, kill_pending;
static long host_pid, stats_n;
static const char *control;

static long pulses[MOTORS], shaft[MOTORS], activations[MOTORS], total_activations, boots = 1;
static int dir[MOTORS], step_level[MOTORS];
static int new_activation, act_pulses, lost_left, reset_pending, fault_armed, misread_next[MOTORS];
static int cs_motor = -1, spi_index;
static unsigned spi_word;

static unsigned char to_avr[4096];
static int to_avr_n, xon = 1;
static avr_irq_t *uart_in, *spi_in;

static double uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* A byte on the wire: dropped (-1), maybe with one bit flipped. */
static int wire(int byte)
{
    if (p_drop == 0 && p_corrupt == 0)
        return byte;
    double r = uniform();
    if (r < p_drop)
        return -1;
    if (r < p_drop + p_corrupt)
        byte ^= 1 << (int)(uniform() * 8);
    return byte;
}

/* ------------------------------------------------------------------ AMT22 */
static unsigned amt22_word(long steps)
{
    long counts = (long)floor(steps * 4096.0 / 800.0 + 0.5);
    counts = ((counts % 4096) + 4096) % 4096;
    unsigned body = (unsigned)counts << 2;
    return ((1u ^ amt22_parity(body, 1)) << 15) | ((1u ^ amt22_parity(body, 0)) << 14) | body;
}

/* ------------------------------------------------------------------ pins */
static void on_step(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    int m = (int)(long)param;
    int rising = value && !step_level[m];
    step_level[m] = value != 0;
    if (!rising)
        return;
    if (new_activation) {
        new_activation = 0;
        activations[m]++;
        total_activations++;
        act_pulses = 0;
        lost_left = (m == lost_motor && activations[m] == lost_k) ? lost_n : 0;
        fault_armed = total_activations == reset_k;
        if (m == misread_motor && activations[m] == misread_k)
            misread_next[m] = 1;
    }
    pulses[m]++;
    act_pulses++;
    if (lost_left > 0)
        lost_left--;
    else
        shaft[m] += dir[m];
    if (fault_armed && act_pulses == FAULT_AFTER_PULSES)
        reset_pending = 1;
    if (kill_k && total_activations == kill_k && act_pulses == FAULT_AFTER_PULSES)
        kill_pending = 1;
}

static void on_dir(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    dir[(int)(long)param] = value ? 1 : -1;
}

static void on_led(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (value)
        new_activation = 1;
    else if (fault_armed && act_pulses < FAULT_AFTER_PULSES)
        reset_pending = 1; /* shorter than 35 pulses: at its last one */
    if (!value)
        fault_armed = fault_armed && !reset_pending ? 0 : fault_armed;
}

static void on_cs(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    int m = (int)(long)param;
    if (!value) {
        cs_motor = m;
        spi_index = 0;
        spi_word = amt22_word(shaft[m]);
        if (misread_next[m]) {
            misread_next[m] = 0;
            spi_word ^= 1 << 7;
        }
    } else if (cs_motor == m) {
        cs_motor = -1;
    }
}

static void on_spi(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    unsigned reply = 0xFF;
    if (cs_motor >= 0)
        reply = spi_index++ == 0 ? spi_word >> 8 : spi_word & 0xFF;
    avr_raise_irq(spi_in, reply);
}

/* ------------------------------------------------------------------ UART */
static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    int b = wire((int)value);
    if (b >= 0) {
        unsigned char c = (unsigned char)b;
        if (write(pty_master, &c, 1) < 0) { /* the host is not there: the byte is lost */ }
    }
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    xon = 1;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    xon = 0;
}

static void feed_avr(void)
{
    int i = 0;
    while (xon && i < to_avr_n)
        avr_raise_irq(uart_in, to_avr[i++]);
    memmove(to_avr, to_avr + i, to_avr_n - i);
    to_avr_n -= i;
}

/* ------------------------------------------------------------------ set-up */
static void connect_pins(void)
{
    for (long m = 0; m < MOTORS; m++) {
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('A'),
                                              IOPORT_IRQ_PIN0 + m), on_step, (void *)m);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('L'),
                                              IOPORT_IRQ_PIN0 + m), on_dir, (void *)m);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('C'),
                                              IOPORT_IRQ_PIN0 + m), on_cs, (void *)m);
    }
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN0 + 7),
                            on_led, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_OUTPUT),
                            on_spi, NULL);
    spi_in = avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_INPUT);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_uart_out, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                            on_xon, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                            on_xoff, NULL);
    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
}

static int open_pty(void)
{
    int fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (fd < 0 || grantpt(fd) || unlockpt(fd))
        return -1;
    struct termios t;
    int slave = open(ptsname(fd), O_RDWR | O_NOCTTY);
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    /* keep the slave open: the master never sees a hang-up between host connections */
    fcntl(fd, F_SETFL, O_NONBLOCK);
    printf("pty %s\n", ptsname(fd));
    fflush(stdout);
    if (control) {
        char path[512];
        snprintf(path, sizeof path, "%s.pty", control);
        FILE *f = fopen(path, "w");
        if (f) {
            fprintf(f, "%s %ld\n", ptsname(fd), (long)getpid());
            fclose(f);
        }
    }
    return fd;
}

/* "P0,P1,...": the first motors' shafts (at most MOTORS values); the others stay at 0. */
static void parse_start(const char *v)
{
    for (int m = 0; m < MOTORS && *v; m++) {
        char *end;
        shaft[m] = strtol(v, &end, 10);
        if (*end != ',')
            break;
        v = end + 1;
    }
}

static void parse_args(int argc, char **argv)
{
    for (int i = 2; i + 1 < argc; i += 2) {
        const char *k = argv[i], *v = argv[i + 1];
        if (!strcmp(k, "--start"))
            parse_start(v);
        else if (!strcmp(k, "--seed"))
            rng_state ^= strtoull(v, NULL, 10) * 0x9E3779B97F4A7C15ULL;
        else if (!strcmp(k, "--uart-corrupt"))
            p_corrupt = atof(v);
        else if (!strcmp(k, "--uart-drop"))
            p_drop = atof(v);
        else if (!strcmp(k, "--lost-steps"))
            sscanf(v, "%d:%d:%d", &lost_motor, &lost_k, &lost_n);
        else if (!strcmp(k, "--reset"))
            reset_k = atoi(v);
        else if (!strcmp(k, "--encoder-misread"))
            sscanf(v, "%d:%d", &misread_motor, &misread_k);
        else if (!strcmp(k, "--speed"))
            speed = atof(v);
        else if (!strcmp(k, "--control"))
            control = v;
        else if (!strcmp(k, "--host-kill"))
            kill_k = atoi(v);
        else if (!strcmp(k, "--host-pid"))
            host_pid = atol(v);
    }
    if (!rng_state)
        rng_state = 1;
}

static void set_adc(int ch, int counts)
{
    /* simavr's ADC inputs are millivolts against AVCC (5 V) */
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch),
                  (uint32_t)(counts * 5000L / 1024 + 2));
}

static FILE *stats_file(char *tmp, size_t n)
{
    if (!control)
        return stdout;
    snprintf(tmp, n, "%s.stats.tmp", control);
    return fopen(tmp, "w");
}

static void stats(void)
{
    char tmp[512];
    FILE *out = stats_file(tmp, sizeof tmp);
    if (!out)
        return;
    fprintf(out, "{\"n\": %ld, ", ++stats_n);
    const char *names[] = {"pulses", "shaft", "activations"};
    const long *counts[] = {pulses, shaft, activations};
    for (int k = 0; k < 3; k++) {
        fprintf(out, "\"%s\": [", names[k]);
        for (int m = 0; m < MOTORS; m++)
            fprintf(out, m ? ", %ld" : "%ld", counts[k][m]);
        fprintf(out, "], ");
    }
    fprintf(out, "\"boots\": %ld, \"seconds\": %.6f}\n", boots,
            (double)avr->cycle / avr->frequency);
    fflush(out);
    if (out != stdout) {
        fclose(out);
        char final[512];
        snprintf(final, sizeof final, "%s.stats", control);
        rename(tmp, final);
    }
}

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The firmware sleeps between interrupts (idle, and between the STEP pulses of a move);
 * simavr then skips the cycles to the next one and asks us to wait them out. With a speed
 * the main loop paces the cycles against the wall already; at speed 0 (flat out while the
 * firmware computes) the skipped cycles pass at IDLE_SPEED_AT_0 times the wall clock, so
 * that an idle board neither spins a core nor lets its timers (the link's resends) race
 * ahead of a host by orders of magnitude; a move then runs at about 8x too. */
#define IDLE_SPEED_AT_0 8.0
static double idle_owed_s;

static void on_sleep(avr_t *a, avr_cycle_count_t how_long)
{
    if (speed > 0)
        return;
    idle_owed_s += (double)how_long / a->frequency / IDLE_SPEED_AT_0;
    if (idle_owed_s >= 0.002) {
        double owed = idle_owed_s < 0.5 ? idle_owed_s : 0.5;
        struct timespec ts = {0, (long)(owed * 1e9)};
        nanosleep(&ts, NULL);
        idle_owed_s = 0;
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: harness FIRMWARE.elf [options]\n");
        return 2;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw)) {
        fprintf(stderr, "harness: cannot read %s\n", argv[1]);
        return 2;
    }
    parse_args(argc, argv);
    avr = avr_make_mcu_by_name("atmega2560");
    if (!avr) {
        fprintf(stderr, "harness: simavr has no atmega2560\n");
        return 2;
    }
    avr_init(avr);
    avr->sleep = on_sleep;
    avr_load_firmware(avr, &fw);
    avr->frequency = 16000000;
    avr->vcc = avr->avcc = avr->aref = 5000;
    connect_pins();
    for (int ch = 0; ch < MOTORS; ch++)
        set_adc(ch, 512);
    pty_master = open_pty();
    if (pty_master < 0)
        return 2;
    int cmd_fd = 0;
    if (control) {
        char path[512];
        snprintf(path, sizeof path, "%s.stats", control);
        unlink(path);
        snprintf(path, sizeof path, "%s.cmd", control);
        unlink(path);
        if (mkfifo(path, 0600))
            return 2;
        cmd_fd = open(path, O_RDONLY | O_NONBLOCK);
        if (open(path, O_WRONLY) < 0) /* our own writer: no end of input between hosts */
            return 2;
    }
    fcntl(cmd_fd, F_SETFL, O_NONBLOCK);
    double t0 = wall();
    char line[64];
    int line_n = 0;
    for (;;) {
        /* A batch of instructions between looks at the pty: at most 2000 runs and 4000
         * cycles (250 us of the board's time), so that a sleeping firmware, whose runs
         * skip to the next interrupt, still reads a command within a fraction of a ms. */
        avr_cycle_count_t batch_start = avr->cycle;
        for (int i = 0; i < 2000 && avr->cycle - batch_start < 4000; i++) {
            int state = avr_run(avr);
            if (state == cpu_Done || state == cpu_Crashed) {
                fprintf(stderr, "harness: the AVR stopped (state %d)\n", state);
                return 1;
            }
            if (kill_pending) {
                kill_pending = kill_k = 0;
                if (host_pid > 0)
                    kill((pid_t)host_pid, SIGKILL);
            }
            if (reset_pending) {
                reset_pending = fault_armed = 0;
                avr_reset(avr);
                boots++;
                to_avr_n = 0;
                xon = 1;
            }
        }
        unsigned char buf[256];
        ssize_t n = read(pty_master, buf, sizeof buf);
        for (ssize_t i = 0; i < n && to_avr_n < (int)sizeof to_avr; i++) {
            int b = wire(buf[i]);
            if (b >= 0)
                to_avr[to_avr_n++] = (unsigned char)b;
        }
        feed_avr();
        char c;
        ssize_t got;
        while ((got = read(cmd_fd, &c, 1)) == 1) {
            if (c != '\n' && line_n < (int)sizeof line - 1) {
                line[line_n++] = c;
                continue;
            }
            line[line_n] = 0;
            line_n = 0;
            if (!strcmp(line, "stats"))
                stats();
            else if (!strcmp(line, "quit")) {
                if (control) {
                    const char *ext[] = {".cmd", ".pty", ".stats"};
                    for (int i = 0; i < 3; i++) {
                        char path[512];
                        snprintf(path, sizeof path, "%s%s", control, ext[i]);
                        unlink(path);
                    }
                }
                return 0;
            }
            else if (!strncmp(line, "adc ", 4)) {
                int ch, counts;
                if (sscanf(line + 4, "%d %d", &ch, &counts) == 2 && ch >= 0 && ch < MOTORS)
                    set_adc(ch, counts);
            }
        }
        if (got == 0 && !control)
            return 0; /* the host closed our stdin: it is gone */
        if (speed > 0) {
            double ahead = (double)avr->cycle / avr->frequency / speed - (wall() - t0);
            if (ahead > 0.002) {
                struct timespec ts = {0, (long)(ahead * 1e9)};
                nanosleep(&ts, NULL);
            }
        }
    }
}
