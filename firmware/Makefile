# crplan's firmware for the ATmega2560 (Arduino Mega 2560) and its simavr harness.
# Debian: gcc-avr avr-libc (firmware); simavr libsimavr-dev (harness).
MCU := atmega2560
F_CPU := 16000000UL
CC := avr-gcc
OBJCOPY := avr-objcopy
CFLAGS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -std=c11 -Wall -Wextra -Werror -ffunction-sections -fdata-sections
LDFLAGS := -Wl,--gc-sections
BUILD := build

.PHONY: all harness flash clean

all: $(BUILD)/crplan.elf $(BUILD)/crplan.hex

$(BUILD)/crplan.elf: main.c protocol.c protocol.h amt22.h
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ main.c protocol.c
	avr-size $@

$(BUILD)/crplan.hex: $(BUILD)/crplan.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

harness: $(BUILD)/harness

$(BUILD)/harness: sim/harness.c amt22.h protocol.h
	@mkdir -p $(BUILD)
	cc -O2 -Wall -Wextra -o $@ $< -I/usr/include/simavr -lsimavr -lutil -lm

# Flash a real board (Arduino Mega's stk500v2 bootloader); PORT=/dev/ttyACM0 by default.
PORT ?= /dev/ttyACM0
flash: $(BUILD)/crplan.hex
	avrdude -p m2560 -c wiring -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf $(BUILD)
